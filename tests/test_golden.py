"""The regression golden: every scenario's true-signal metrics, 2 s at seed 0, to 1e-9.

A refactor or an optimisation keeps this green unchanged. An intended change of numbers
regenerates ``tests/golden/metrics.json`` with ``python tests/golden/make_golden.py`` and says
why in the commit message.
"""

import importlib.util
import json
from pathlib import Path

import pytest

import forcelab.scenarios

_spec = importlib.util.spec_from_file_location(
    "make_golden", Path(__file__).parent / "golden" / "make_golden.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)
EXPECTED = json.loads(golden.GOLDEN.read_text())


def test_golden_covers_every_scenario():
    assert sorted(EXPECTED) == forcelab.scenarios.names()


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_scenario_matches_golden(name):
    diffs = golden.differences(EXPECTED[name], golden.fingerprint(name))
    assert not diffs, f"{name} differs from tests/golden/metrics.json:\n" + "\n".join(diffs)


def test_differences_catches_a_change():
    entry = EXPECTED["baseline/impedance-wall"]
    moved = json.loads(json.dumps(entry))
    moved["summary"]["rms_force"] *= 1 + 1e-8
    assert golden.differences(entry, moved)
    assert not golden.differences(entry, json.loads(json.dumps(entry)))
