"""The regression golden: every scenario's true-signal metrics, 2 s at seed 0, each number
within its own measured tolerance (``tests/golden/tolerances.json``).

A refactor or an optimisation keeps this green unchanged; so does another machine's BLAS
kernel. An intended change of numbers regenerates ``tests/golden/`` with
``python tests/golden/make_golden.py`` and says why in the commit message.
"""

import importlib.util
import json
import os
from pathlib import Path

import pytest

import forcelab.provenance
import forcelab.scenarios

_spec = importlib.util.spec_from_file_location(
    "make_golden", Path(__file__).parent / "golden" / "make_golden.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)
EXPECTED = json.loads(golden.GOLDEN.read_text())
TOLERANCES = json.loads(golden.TOLERANCES.read_text())
PROVENANCE = json.loads(golden.PROVENANCE.read_text())


def test_golden_covers_every_scenario():
    assert sorted(EXPECTED) == forcelab.scenarios.names()


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_number_has_a_measured_tolerance(name):
    tol = TOLERANCES[name]
    assert sorted(tol) == sorted(golden.leaves(EXPECTED[name]))
    for key, t in tol.items():          # the rule the provenance states, and the moves kept
        moves = [v for k, v in t.items() if k != "tol"]
        assert len(moves) >= 3, f"{key}: measured under {len(moves)} perturbations"
        assert t["tol"] >= golden.floor(key, golden.leaves(EXPECTED[name])[key]) * (1 - 1e-9)
        assert t["tol"] >= golden.MULTIPLE * max(moves) * (1 - 1e-9)


def test_provenance_states_the_method():
    method = PROVENANCE["method"]
    assert (method["multiple"], method["rtol_floor"], method["atol_floor"]) == (
        golden.MULTIPLE, golden.RTOL_FLOOR, golden.ATOL_FLOOR)
    assert method["q0_perturbation"] == golden.Q0_PERTURBATION
    assert PROVENANCE["golden"]["blas"] and len(PROVENANCE["variants"]) >= 3


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_scenario_matches_golden(name):
    diffs = golden.differences(EXPECTED[name], golden.fingerprint(name), TOLERANCES[name])
    assert not diffs, f"{name} differs from tests/golden/metrics.json:\n" + "\n".join(diffs)


def test_differences_catches_a_change():
    name = "baseline/impedance-wall"
    entry, tol = EXPECTED[name], TOLERANCES[name]
    t = tol["summary.rms_force"]["tol"]

    def moved(by):
        out = json.loads(json.dumps(entry))
        out["summary"]["rms_force"] += by
        return out

    assert golden.differences(entry, moved(2 * t), tol)
    assert not golden.differences(entry, moved(0.5 * t), tol)
    assert not golden.differences(entry, json.loads(json.dumps(entry)), tol)
    ticks = {**entry, "ticks": entry["ticks"] + 1}           # ticks stay exact
    assert golden.differences(entry, ticks, tol)
    diverged = {**entry, "diverged_at": 1.0}                 # so does diverging or not
    assert golden.differences(entry, diverged, tol)


def test_a_forced_kernel_is_the_one_in_use():
    """CI reruns this file under ``OPENBLAS_CORETYPE``; a name OpenBLAS ignored would make
    that rerun a second run of the default kernel."""
    want = os.environ.get("OPENBLAS_CORETYPE")
    if not want:
        pytest.skip("OPENBLAS_CORETYPE not set")
    assert golden.kernel(forcelab.provenance.provenance()).lower() == want.lower()
