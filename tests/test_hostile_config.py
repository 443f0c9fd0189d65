"""The hostile-config corpus: every scenario × every numeric key × hostile values.

Each case must be refused with a ``ValueError`` that names the key (when the value is out of
the field's declared range) or be built without error; nothing else may escape, no warning
may be printed, and no build may simulate. Legal ordinary values (0, −1, 1 inside the range)
are accepted unless the builder refuses a combination by a clear ``ValueError``.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

import forcelab
from forcelab.config import Range, apply_overrides, flatten, validate
from forcelab.scenarios import catalog
from forcelab.studies.zhou import scenarios as zhou_scenarios

HOSTILE = (math.nan, math.inf, -math.inf, -1.0, 0.0, 1e300, "abc", None, "wrong length")
BASE = [n for n in catalog.names() if not n.endswith("-realistic")]


_CERTIFIED: dict = {}


@pytest.fixture(scope="module", autouse=True)
def one_synthesis_per_problem():
    """Paper B's §5 design of one ``(leak, centre, radius)`` is computed once per process.

    The corpus builds every ``zhou/*`` entry with the same legal-ordinary synthesis values
    (``synthesis.disk_radius = 1`` and the like), so each entry asked
    :func:`~forcelab.studies.zhou.designs.certified` for the same problem; a problem whose
    synthesis fails verification is not cached by its ``lru_cache`` (an exception), so the
    ≈15–25 s LMI solve ran again for each of the 9 entries. Here its outcome — the design
    or the very ``SynthesisError`` — is kept and given back for the identical problem: the
    first entry runs the synthesis, the others see its result, and every key of every entry
    is still built and judged by the same assertions (issue 25)."""
    real = zhou_scenarios.certified

    def memo(leak, centre, radius):
        k = (float(leak), float(centre), float(radius))
        if k not in _CERTIFIED:
            try:
                _CERTIFIED[k] = real(leak, centre, radius)
            except ValueError as exc:
                _CERTIFIED[k] = exc
        out = _CERTIFIED[k]
        if isinstance(out, ValueError):
            raise out.with_traceback(None)
        return out

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(zhou_scenarios, "certified", memo)
        yield


def checks(cfg, prefix=""):
    """``{key: Range or None}`` of every leaf field of ``cfg``."""
    out = {}
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        if dataclasses.is_dataclass(v):
            out |= checks(v, f"{prefix}{f.name}.")
        else:
            out[prefix + f.name] = f.metadata.get("check")
    return out


def hostile(value, h):
    if h == "wrong length":
        return [1.0] * (len(value) + 1 if isinstance(value, tuple) else 2)
    return h


def in_range(value, check: Range) -> bool:
    items = value if isinstance(value, (tuple, list)) else (value,)
    return all(isinstance(v, (int, float)) and not isinstance(v, bool)
               and check.admits(float(v)) for v in items)


@pytest.mark.parametrize("name", BASE)
def test_every_numeric_key_refuses_hostile_values_by_name(name, monkeypatch):
    sc = catalog.get(name)
    ranges = checks(sc.config)
    calls = []
    monkeypatch.setattr("forcelab.plants.model_plant.ModelPlant.step",
                        lambda self, *a, **k: calls.append(a))
    refused = accepted = 0
    for p in flatten(sc.config):
        if isinstance(p.value, (bool, str)):
            continue
        assert ranges[p.key] is not None, f"{name}: {p.key} declares no range"
        for h in HOSTILE:
            value = hostile(p.value, h)
            with warnings.catch_warnings():
                warnings.simplefilter("error")          # a raw warning is a defect too
                try:
                    sc.setup(sc.configure({p.key: value}))
                    accepted += 1
                except ValueError as exc:
                    refused += 1
                    assert len(str(exc)) < 400, f"{p.key}={value!r}: {exc}"
                    if isinstance(h, str) or h is None or not in_range(value, ranges[p.key]):
                        assert p.key in str(exc), f"{p.key}={value!r}: {exc}"
                        continue
                if not isinstance(h, str) and h is not None:
                    assert in_range(value, ranges[p.key]) or value == p.value, \
                        f"{name}: {p.key} = {value!r} accepted outside {ranges[p.key]}"
    assert not calls, f"{name}: a build simulated"
    assert refused > 0 and accepted > 0


@pytest.mark.parametrize("name", BASE)
def test_legal_ordinary_values_build_or_are_refused_clearly(name):
    """0, −1 and 1, where the declared range admits them, build, or the builder names why."""
    sc = catalog.get(name)
    ranges = checks(sc.config)
    built = 0
    for p in flatten(sc.config):
        check = ranges[p.key]
        if check is None:
            continue
        for h in (0.0, -1.0, 1.0):
            if check.admits(h):
                value = tuple(h for _ in p.value) if isinstance(p.value, tuple) else h
                try:
                    sc.setup(sc.configure({p.key: value}))
                    built += 1
                except ValueError as exc:
                    assert str(exc), p.key
    assert built > 0


def test_realistic_twins_and_defaults_validate():
    for name in catalog.names():
        validate(catalog.get(name).config)


def test_a_tuple_of_another_length_is_refused():
    with pytest.raises(ValueError, match=r"robot.lengths: expected 2 values, got 3"):
        catalog.config("baseline/impedance-wall", {"robot.lengths": "1,1,1"})


def test_messages_name_key_value_and_range():
    with pytest.raises(ValueError, match=r"sim.dt_control = nan: expected a finite number > 0"):
        forcelab.run("baseline/impedance-wall", {"sim.dt_control": math.nan})
    with pytest.raises(ValueError, match=r"sensors.dropout = 1.0: expected a finite number "
                                         r"in \[0, 1\)"):
        catalog.config("baseline/impedance-wall", {"sensors.dropout": 1.0})
    with pytest.raises(ValueError, match=r"controller.soft_sensor.n_hidden: expected an "
                                         r"integer, got inf|n_hidden = inf"):
        catalog.config("du-zhu/method1-2dof", {"controller.soft_sensor.n_hidden": math.inf})


def test_a_directly_built_config_is_validated_at_setup():
    sc = catalog.get("baseline/impedance-wall")
    bad = dataclasses.replace(sc.config, sim=dataclasses.replace(sc.config.sim, duration=-1.0))
    with pytest.raises(ValueError, match="sim.duration = -1.0"):
        sc.setup(bad)


def test_coercion_is_strict():
    base = catalog.get("huang/subject-1").config
    for key, value in (("controller.use_dob", None), ("controller.use_dob", [1]),
                       ("controller.use_dob", 2), ("controller.variant", 3)):
        if key in {p.key for p in flatten(base)}:
            with pytest.raises(ValueError, match=key):
                apply_overrides(base, {key: value})


def test_simulate_refuses_a_reference_of_the_wrong_shape():
    from forcelab.signals import Reference

    setup = catalog.build("baseline/impedance-wall", {"sim.duration": "0.01"})
    good = setup.reference
    wrong = lambda t: good(t)._replace(f=np.array([1.0, 2.0, 3.0]))   # noqa: E731
    with pytest.raises(ValueError, match=r"reference's f has shape \(3,\); this task needs"):
        forcelab.simulate(setup.plant, setup.controller, wrong, 0.01)
    nan = lambda t: Reference(x=np.array([np.nan, 0.0]))               # noqa: E731
    with pytest.raises(ValueError, match="reference's x is not finite"):
        forcelab.simulate(setup.plant, setup.controller, nan, 0.01)


def test_simulate_refuses_an_impossible_number_of_ticks():
    setup = catalog.build("baseline/impedance-wall")
    with pytest.raises(ValueError, match="control ticks"):
        forcelab.simulate(setup.plant, setup.controller, setup.reference, 1e300)
