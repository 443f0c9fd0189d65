"""Every claim's measured values pinned in a band, so that a claim that "does not hold" (or that
holds only for the improved variant) still catches a regression of what it measures.

    python tests/claim_pins.py                # rewrite tests/golden/claims.json (exact model)
    python tests/claim_pins.py --select B-    # only the claims whose id starts so

``tests/golden/claims.json`` records, per claim, the verdict and each value
:func:`forcelab.report.claims.judge` measured under the exact model (the faithful runs always,
the improved variant's where it was judged). A test passes when every value keeps its sign and
lies within a factor :data:`FACTOR` of the recorded one (a 0/1 flag: exactly), with the same
keys. An intended change regenerates the file and the commit says why, with before and after.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

PINS = Path(__file__).parent / "golden" / "claims.json"
FACTOR = 2.0
#: Below this a value counts as zero (it is then pinned below it, not by ratio).
ZERO = 1e-12


def problems(recorded: dict, values: dict, factor: float = FACTOR) -> list[str]:
    """What differs between a claim's recorded and measured values (empty: pinned)."""
    out = [f"{k}: missing" for k in recorded if k not in values]
    out += [f"{k}: not recorded" for k in values if k not in recorded]
    for k in recorded.keys() & values.keys():
        want, got = float(recorded[k]), float(values[k])
        if want in (0.0, 1.0) and got in (0.0, 1.0):          # a flag or an exact zero
            ok = got == want or (want == 0.0 and abs(got) <= ZERO)
        elif abs(want) <= ZERO:
            ok = abs(got) <= ZERO
        else:
            ok = (not math.isnan(got) and math.copysign(1, got) == math.copysign(1, want)
                  and abs(want) / factor <= abs(got) <= abs(want) * factor)
        if not ok:
            out.append(f"{k}: {got:.4g}, pinned {want:.4g} (within ×{factor:g})")
    return out


def assert_pinned(claim, outcome) -> None:
    """The claim's verdict and every measured value as recorded in ``claims.json``."""
    rec = json.loads(PINS.read_text())[claim.id]
    assert outcome.verdict == rec["verdict"], (claim.id, outcome.verdict, rec["verdict"])
    diffs = problems(rec["values"], outcome.values)
    assert not diffs, f"{claim.id} moved beyond its pins: " + "; ".join(diffs)


def studies():
    from forcelab.studies.arms import report as arms
    from forcelab.studies.du_zhu import report as du_zhu
    from forcelab.studies.huang import report as huang
    from forcelab.studies.robust_hybrid import report as robust
    from forcelab.studies.zhou import report as zhou

    return (du_zhu, zhou, robust, huang, arms)


def measure(prefixes: tuple = ()) -> dict:
    """Judge every study's claims under the exact model (the report's default runs); with
    ``prefixes``, only the claims whose id starts with one of them."""
    from forcelab.report.claims import judge
    from forcelab.report.conditions import RunCache

    out = {}
    for study in studies():
        claims = [c for c in study.CLAIMS if not prefixes or c.id.startswith(prefixes)]
        runs = RunCache(study.SCENARIOS)
        for claim in claims:
            o = judge(claim, runs)
            out[claim.id] = {"verdict": o.verdict, "values": o.values}
            print(f"{claim.id}: {o.verdict}; {o.measured}", file=sys.stderr)
    return out


if __name__ == "__main__":
    # python tests/claim_pins.py [--select B-,C-sat]: only those claims re-measured, the others kept
    args = sys.argv[1:]
    if args and (args[0] != "--select" or len(args) != 2):
        sys.exit("usage: python tests/claim_pins.py [--select ID_PREFIX,...]")
    prefixes = tuple(args[1].split(",")) if args else ()
    pins = json.loads(PINS.read_text()) if prefixes else {}
    pins.update(measure(prefixes))
    PINS.write_text(json.dumps(pins, indent=1, sort_keys=True, ensure_ascii=False) + "\n")
    print(f"wrote {PINS}")
