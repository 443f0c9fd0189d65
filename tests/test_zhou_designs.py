"""Paper B's stored design: the same on every BLAS kernel, re-verified at load, refused when
corrupted; the disk cache; the from-scratch synthesis on each kernel."""

import copy
import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from forcelab.studies.zhou import designs
from forcelab.synthesis import SynthesisError, store

PARAMS = (1.0, -12.0, 10.0)
KERNELS = (None, "Haswell", "Sandybridge")

_PRINT_DESIGN = """
import hashlib, json
from forcelab.studies.zhou.designs import certified
s = certified(1.0, -12.0, 10.0)
h = hashlib.sha256(b"".join(getattr(s.gains, k).tobytes() for k in ("Ac", "Bc", "Cc", "Dc"))
                   + s.Y.tobytes() + s.N.tobytes()).hexdigest()
print(json.dumps({"gamma": s.gamma, "hash": h, "passed": s.verification.passed}))
"""


def _in_kernel(code: str, kernel: str | None, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    if kernel:
        env["OPENBLAS_CORETYPE"] = kernel
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=timeout)


def _record() -> dict:
    return copy.deepcopy(designs.stored_records()[0])


def test_every_scenario_parameter_set_is_stored():
    from forcelab.studies.zhou.scenarios import SCENARIOS

    stored = {tuple(r["parameters"].values()) for r in designs.stored_records()}
    used = {(s.config.synthesis.leak, s.config.synthesis.disk_centre,
             s.config.synthesis.disk_radius) for s in SCENARIOS.values()}
    assert used <= stored


def test_stored_record_is_readable_and_complete():
    rec = _record()
    assert rec["format"] == store.FORMAT
    assert rec["parameters"] == {"leak": 1.0, "disk_centre": -12.0, "disk_radius": 10.0}
    assert 0.0667 < rec["gamma"] < 0.0815       # stored: γ = 0.07413
    assert np.array(rec["certificate"]["P"]).shape == (8, 8)
    assert len(rec["certificate"]["eps_hinf"]) == 4
    prov = rec["provenance"]
    for k in ("forcelab", "python", "packages", "cpu", "blas", "date"):
        assert prov.get(k), k
    assert rec["synthesis"]["routes"] and rec["synthesis"]["settings"]


@pytest.mark.parametrize("kernel", KERNELS)
def test_design_is_identical_on_every_kernel(kernel):
    """Loaded, not re-solved: γ and the gains are bit-for-bit the file's under each kernel."""
    out = _in_kernel(_PRINT_DESIGN, kernel)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    s = designs.certified(*PARAMS)
    want = hashlib.sha256(b"".join(getattr(s.gains, k).tobytes() for k in ("Ac", "Bc", "Cc",
                                                                          "Dc"))
                          + s.Y.tobytes() + s.N.tobytes()).hexdigest()
    assert got == {"gamma": s.gamma, "hash": want, "passed": True}


def test_loaded_design_passes_every_check_with_margin():
    v = designs.certified(*PARAMS).verification
    assert v.passed and v.n_checked == 1017
    assert v.certificate_margin < -1e-9            # measured: -6.1e-8
    assert v.worst_radius < 0.99                   # measured: 0.9687
    assert v.worst_norm < 0.6 * v.gamma            # measured: 0.0376 against γ = 0.0741


def test_corrupted_gain_is_refused_by_name(tmp_path):
    rec = _record()
    rec["gains"]["Dc"][0][3] *= 1.10                # one gain changed by 10 %
    with pytest.raises(SynthesisError) as exc:
        store.from_record(rec, "designs.json (corrupted)")
    msg = str(exc.value)
    assert "designs.json (corrupted)" in msg and "refused" in msg and "\n" not in msg
    assert "certificate" in msg or "pole region" in msg or "H∞ norm" in msg


@pytest.mark.parametrize("entry, value", [(("certificate", "P"), [[1.0]]),
                                          (("gains", "Ac"), "x"), (("format",), "other")])
def test_malformed_record_is_refused(entry, value):
    rec = _record()
    d = rec
    for k in entry[:-1]:
        d = d[k]
    d[entry[-1]] = value
    with pytest.raises(SynthesisError, match="malformed|not a"):
        store.from_record(rec, "designs.json")


def test_corrupted_file_is_refused_when_a_scenario_loads(tmp_path):
    doc = {"designs": [_record()]}
    doc["designs"][0]["certificate"]["eps_hinf"][0] = 0.0   # Lemma 1 without its ε: no proof
    path = tmp_path / "designs.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(SynthesisError, match="refused on this machine: certificate"):
        designs.certified(*PARAMS, path=path)


def test_a_record_for_other_problem_data_is_refused(tmp_path):
    doc = {"designs": [_record()]}
    doc["designs"][0]["parameters"]["leak"] = 2.0           # says leak 2, holds leak 1's plant
    path = tmp_path / "designs.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(SynthesisError, match="not §5's"):
        designs.certified(2.0, -12.0, 10.0, path=path)


def test_disk_cache_stores_and_reloads(tmp_path, monkeypatch):
    """A parameter set with no stored design is synthesised once, then loaded (verified)."""
    monkeypatch.setenv("FORCELAB_CACHE_DIR", str(tmp_path))
    calls = []
    real = store.nonfragile_hinf_dof
    monkeypatch.setattr(store, "nonfragile_hinf_dof",
                        lambda *a, **k: calls.append(1) or real(*a, **k))
    problem = designs.section5_problem(2.0, -12.0, 10.0)
    first = store.cached_synthesis(*problem, iterations=2)
    files = list((tmp_path / "synthesis").glob("*.json"))
    assert len(files) == 1 and len(calls) == 1
    again = store.cached_synthesis(*problem, iterations=2)
    assert len(calls) == 1                          # loaded, not solved again
    assert again.gamma == first.gamma and np.array_equal(again.gains.Dc, first.gains.Dc)
    assert again.verification.passed
    other = store.key(store.problem(*problem, iterations=3))
    assert files[0].stem != other                   # the settings are part of the key


_FROM_SCRATCH = """
import json
from forcelab.studies.zhou.designs import synthesise
from forcelab.synthesis import SynthesisError
try:
    s = synthesise(1.0, -12.0, 10.0)
    print(json.dumps({"gamma": s.gamma, "passed": s.verification.passed,
                      "margin": s.verification.certificate_margin, "routes": list(s.routes)}))
except SynthesisError as exc:
    print(json.dumps({"error": str(exc)}))
"""


@pytest.mark.slow
@pytest.mark.parametrize("kernel", KERNELS)
def test_synthesis_from_scratch_on_every_kernel(kernel):
    """Succeeds with a verified result, or fails with one clear line (measured: succeeds on
    all three, γ 0.0727 SkylakeX, 0.0738 Haswell, 0.0735 Sandybridge)."""
    out = _in_kernel(_FROM_SCRATCH, kernel)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    if "error" in got:
        assert "\n" not in got["error"] and "synthesis" in got["error"]
        pytest.fail(f"from-scratch synthesis failed under {kernel}: {got['error']}")
    assert got["passed"] and got["margin"] < 0
    assert 0.06 < got["gamma"] < 0.09


def _cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "forcelab", *args], capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.slow
def test_cli_synthesize_writes_verified_records(tmp_path):
    out = tmp_path / "fresh.json"
    done = _cli("synthesize", "zhou", "--out", str(out))
    assert done.returncode == 0, done.stderr[-2000:]
    assert "fresh γ" in done.stdout and "stored γ = 0.0741274" in done.stdout
    rec = json.loads(out.read_text())["designs"][0]
    syn = store.from_record(rec, "fresh.json")        # the written record passes its check
    assert syn.verification.passed and rec["parameters"]["leak"] == 1.0


def test_cli_synthesize_unknown_study_is_one_line_exit_2():
    done = _cli("synthesize", "no-such-paper")
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "unknown study" in done.stderr


_RUN_ALL = """
import json
import forcelab, forcelab.scenarios
out = {}
for name in forcelab.scenarios.names():
    if name.startswith("zhou/"):
        try:
            r = forcelab.run(name, {"sim.duration": 0.05})
            out[name] = [len(r), r.meta["synthesis_gamma"]]
        except forcelab.SimulationDiverged as exc:
            out[name] = ["diverged", exc.t]
print(json.dumps(out))
"""


@pytest.mark.parametrize("kernel", KERNELS)
def test_every_zhou_scenario_builds_and_runs_on_every_kernel(kernel):
    out = _in_kernel(_RUN_ALL, kernel)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    gamma = designs.certified(*PARAMS).gamma
    assert len(got) >= 9
    for name, (ticks, g) in got.items():
        if ticks == "diverged":           # the printed gains diverge at once (golden: 0.02 s)
            assert name.startswith("zhou/config-a-printed-gains"), name
        else:
            assert ticks > 20 and g == gamma, name
