"""Claims and their verdicts (:mod:`forcelab.report.claims`): the judgement itself, and the
documented verdict of every claim of Papers B and C and of the real-arms targets, under the
exact model, by the function the report page uses. (Papers A and D are judged in their own
test modules, on the runs those modules share.)"""

import pytest

from forcelab.report.claims import (
    FAILS,
    HOLDS,
    IMPROVED,
    Claim,
    above,
    at_most,
    below,
    claims_table,
    increasing,
    judge,
)
from forcelab.report.conditions import RunCache
from forcelab.sim.simulate import SimulationDiverged
from claim_pins import assert_pinned


class _Run:
    """A stand-in result: the measure reads ``value``."""

    def __init__(self, value):
        self.value = value


def _claim(**kw):
    base = dict(id="x", statement="s", paper="< 1", unit="N", runs=("x/a",),
                measure=lambda rs: rs[0].value, holds=below(1.0))
    return Claim(**base | kw)


def _lookup(values: dict):
    def run(name):
        v = values[name if isinstance(name, str) else name[0]]
        if isinstance(v, SimulationDiverged):
            raise v
        return _Run(v)
    return run


def _diverged(t=0.5):
    return SimulationDiverged("boom", t=t, result=None)


@pytest.mark.parametrize("values, improved, verdict, measured", [
    ({"x/a": 0.5}, (), HOLDS, "0.5"),
    ({"x/a": 2.0}, (), FAILS, "2"),
    ({"x/a": 2.0, "x/b": 0.1}, ("x/b",), IMPROVED, "2; improved: 0.1"),
    ({"x/a": 2.0, "x/b": 3.0}, ("x/b",), FAILS, "2; improved: 3"),
    ({"x/a": float("nan")}, (), FAILS, "nan"),
])
def test_judge_gives_each_verdict(values, improved, verdict, measured):
    out = judge(_claim(improved=improved), _lookup(values))
    assert (out.verdict, out.measured) == (verdict, measured)


def test_a_diverged_run_does_not_hold_and_names_the_run():
    out = judge(_claim(improved=("x/b",)), _lookup({"x/a": _diverged(5.13), "x/b": 0.2}))
    assert out.verdict == IMPROVED and out.faithful == "x/a diverged at 5.13 s"


def test_the_common_judgements():
    assert increasing({"a": 1, "b": 2, "c": 3}) and not increasing({"a": 1, "b": 1})
    assert below(1)({"a": 0.5, "b": 0.9}) and not below(1)({"a": 0.5, "b": 1.0})
    assert at_most(1)(1.0) and above(2)(2.5) and not above(2)(2.0)


def test_a_claim_refuses_an_unknown_or_impossible_expected_verdict():
    with pytest.raises(ValueError, match="expected must be one of"):
        _claim(expected="mostly")
    with pytest.raises(ValueError, match="names none"):
        _claim(expected=IMPROVED)


def test_claims_table_judges_each_condition_on_its_twin_and_leaves_missing_ones_empty():
    known = {("x/a", "model"): _Run(0.5), ("x/a-realistic", "model"): _Run(2.0),
             ("x/a-realistic", "mujoco"): _diverged(1.0),
             ("x/a-realistic", "mujoco-native"): _Run(0.7)}
    runs = RunCache({"x/a": None, "x/a-realistic": None}, known=known)
    row = claims_table([_claim()], runs)[0]
    assert row[5:] == ["0.5", HOLDS, "2", FAILS, "x/a-realistic diverged at 1.00 s", FAILS,
                       "0.7", HOLDS]
    no_twin = RunCache({"x/a": None}, known={("x/a", "model"): _Run(0.5)})
    assert claims_table([_claim()], no_twin)[0][5:] == ["0.5", HOLDS, *[""] * 6]
    assert claims_table([_claim()], runs, plant="mujoco")[0][5:] == [
        "", "", "", "", "x/a-realistic diverged at 1.00 s", FAILS, "", ""]
    assert claims_table([_claim()], runs, plant="mujoco-native")[0][5:] == [
        *[""] * 6, "0.7", HOLDS]


# ------------------------------------------------- the studies' claims, exact model
def _study_claims():
    from forcelab.studies.arms import report as arms
    from forcelab.studies.robust_hybrid import report as robust
    from forcelab.studies.zhou import report as zhou

    return [(m, c) for m in (zhou, robust, arms) for c in m.CLAIMS]


_CACHES = {}


@pytest.mark.slow
@pytest.mark.parametrize("study, claim", _study_claims(), ids=lambda x: getattr(x, "id", ""))
def test_claim_has_its_documented_verdict(study, claim):
    """What the page shows (judge, exact model, the report's default runs) is what the doc
    reports; the runs are shared between a study's claims."""
    runs = _CACHES.setdefault(study.__name__, RunCache(study.SCENARIOS))
    out = judge(claim, runs)
    assert out.verdict == claim.expected, out.measured
    assert_pinned(claim, out)     # and its measured values, within ×2 (tests/claim_pins.py)


def test_pins_catch_a_change_of_any_measured_value():
    from claim_pins import problems

    rec = {"faithful: a": 0.5, "faithful: ok": 1.0, "improved": -2.0}
    assert not problems(rec, {"faithful: a": 0.9, "faithful: ok": 1.0, "improved": -1.1})
    for moved in ({"faithful: a": 1.05}, {"faithful: a": 0.24}, {"faithful: ok": 0.0},
                  {"improved": 2.0}, {"faithful: a": float("nan")}):
        assert problems(rec, rec | moved), moved
    assert problems(rec, {"faithful: a": 0.5, "faithful: ok": 1.0})          # a key lost
    assert problems(rec, rec | {"faithful: diverged at [s]": 5.1})            # a key gained


def test_every_claim_is_pinned():
    import json

    from claim_pins import PINS, studies

    pinned = json.loads(PINS.read_text())
    ids = [c.id for s in studies() for c in s.CLAIMS]
    assert sorted(pinned) == sorted(ids)
    for cid, rec in pinned.items():
        assert rec["values"] and any(k.startswith("faithful") for k in rec["values"]), cid


@pytest.mark.slow
def test_zeroing_the_robust_gain_turns_a_pinned_claim_red():
    """Mutation check: Paper C with its robust gain K ≈ 0 (no robust term) must move at least
    one of its sat claims beyond its pins, whatever their verdicts."""
    import json

    import forcelab
    from claim_pins import PINS, problems
    from forcelab.report.conditions import spec
    from forcelab.studies.robust_hybrid import report as robust

    pinned = json.loads(PINS.read_text())
    broken = {"controller.K": (0.0, 0.0, 0.0, 0.0)}
    done = {}     # the three C-sat claims judge the same run: it is simulated once, not thrice

    def run(name):
        key = repr(spec(name))
        if key not in done:
            done[key] = forcelab.run(spec(name)[0], broken | spec(name)[1])
        return done[key]

    red = []
    for claim in robust.CLAIMS:
        if claim.id.startswith("C-sat"):
            out = judge(claim, run)
            rec = pinned[claim.id]
            if out.verdict != rec["verdict"] or problems(rec["values"], out.values):
                red.append(claim.id)
    assert red


@pytest.mark.slow
def test_breaking_the_soft_sensor_update_turns_a_pinned_claim_red():
    """Mutation check: Paper A's RBF soft sensors with their learning rates at 1e-12 (Eq. 6
    frozen). The verdict of A-force-tracking stays "holds for the improved variant", so only
    the pins catch it: the faithful Method 1's RMS force error goes from 28 to ≈3,500 N
    (measured; the improved variant moves by < 1 %, its force comes from the momentum-residual
    teacher, not from what Eq. 6 learns)."""
    import json

    import forcelab
    from claim_pins import PINS, problems
    from forcelab.report.conditions import spec
    from forcelab.studies.du_zhu import report as du_zhu

    frozen = {f"controller.soft_sensor.{k}": 1e-12 for k in ("eta_w", "eta_c", "eta_b")}

    def run(name):
        name, over = spec(name)
        keys = {p.key for p in forcelab.scenarios.describe(name)}
        return forcelab.run(name, over | {k: v for k, v in frozen.items() if k in keys})

    claim = next(c for c in du_zhu.CLAIMS if c.id == "A-force-tracking")
    out = judge(claim, run)
    moved = problems(json.loads(PINS.read_text())[claim.id]["values"], out.values)
    assert any(m.startswith("faithful: M1") for m in moved), moved


def test_the_tally_counts_every_state_and_refuses_an_unknown_one():
    from forcelab.report.claims import NOT_MEASURED, tally, tally_line

    counts = tally([HOLDS, FAILS, NOT_MEASURED, NOT_MEASURED, ""])
    assert tally_line(counts) == ("4 claims: 1 hold, 0 hold for the improved variant, "
                                  "1 do not hold, 2 not measured")
    assert tally_line(tally([HOLDS])).startswith("1 claim: 1 hold")
    with pytest.raises(ValueError, match="not a claim verdict: 'maybe'"):
        tally([HOLDS, "maybe"])


def test_unmeasured_rows_fill_the_columns_a_judgement_would():
    from forcelab.report.claims import NOT_MEASURED, unmeasured_table

    c = _claim()
    every = unmeasured_table([c], lambda r: True)[0]
    assert every[:5] == [c.id, c.statement, c.paper, c.unit, c.doc]
    assert every[5:] == ["", NOT_MEASURED] * 4
    assert unmeasured_table([c], lambda r: "-realistic" not in r)[0][5:] == [
        "", NOT_MEASURED, *[""] * 6]
    assert unmeasured_table([c], lambda r: True, plant="mujoco")[0][5:] == [
        "", "", "", "", "", NOT_MEASURED, "", ""]
