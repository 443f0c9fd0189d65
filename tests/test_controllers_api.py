"""One constructor convention for every controller (issue 24, item 5): ``Method(model, gains,
*, keyword...)``: the nominal model first (``robot``, or ``regressor`` where the method's
nominal model is a regressor), one gains dataclass second, everything else keyword-only, so
that a call in another order fails with Python's own ``TypeError`` instead of binding a
value to the wrong argument. ``docs/architecture.md`` holds the table of every signature."""

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

import forcelab.controllers
from forcelab import robots
from forcelab.controllers import (CartesianImpedance, DecentralizedHybridRBF,
                                  ImpedanceFuzzyForce, ImpedanceFuzzyGains, ImpedanceGains,
                                  RobustHybridMotionForce)
from forcelab.controllers.base import Controller
from forcelab.controllers.robust_hybrid import (ComplianceFrame, PointMass2LinkRegressor,
                                                RobustHybridGains)

P = inspect.Parameter
DOCS = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"


def controller_classes() -> list[type]:
    """Every subclass of :class:`Controller` defined in a module of ``forcelab.controllers``
    (the interface itself excluded)."""
    found = {}
    for info in pkgutil.iter_modules(forcelab.controllers.__path__):
        mod = importlib.import_module(f"forcelab.controllers.{info.name}")
        for obj in vars(mod).values():
            if (inspect.isclass(obj) and issubclass(obj, Controller) and obj is not Controller
                    and obj.__module__ == mod.__name__):
                found[obj.__qualname__] = obj
    return [found[k] for k in sorted(found)]


CLASSES = controller_classes()


def test_the_walk_finds_every_controller():
    names = {c.__name__ for c in CLASSES}
    assert len(CLASSES) >= 15
    assert {"DecentralizedTaskController", "NonFragileHinfHybrid", "RobustHybridMotionForce",
            "CartesianImpedance", "AdaptiveAdmittance"} <= names


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_constructor_follows_the_convention(cls):
    params = list(inspect.signature(cls).parameters.values())
    assert len(params) >= 2, f"{cls.__name__}{inspect.signature(cls)}"
    model, gains, rest = params[0], params[1], params[2:]
    assert model.name in ("robot", "regressor") and model.kind is P.POSITIONAL_OR_KEYWORD, \
        f"{cls.__name__}: first argument {model} is not the nominal model"
    assert gains.name == "gains" and gains.kind is P.POSITIONAL_OR_KEYWORD, \
        f"{cls.__name__}: second argument {gains} is not the gains"
    bad = [p.name for p in rest if p.kind is not P.KEYWORD_ONLY]
    assert not bad, f"{cls.__name__}: {bad} must be keyword-only (after '*')"


def test_the_old_positional_orders_fail_with_a_type_error():
    r = robots.get("planar-2dof")
    with pytest.raises(TypeError, match="force_axes"):   # was (robot, force_axes, gains=…)
        DecentralizedHybridRBF(r, [0])
    with pytest.raises(TypeError, match="positional"):
        ImpedanceFuzzyForce(r, [0], ImpedanceFuzzyGains())
    with pytest.raises(TypeError, match="positional"):   # was (regressor, gains, frame, S)
        RobustHybridMotionForce(PointMass2LinkRegressor(), RobustHybridGains(),
                                ComplianceFrame(0.0), [0.0, 1.0])
    with pytest.raises(TypeError, match="positional"):   # posture was positional
        CartesianImpedance(r, ImpedanceGains(), [0.0, 0.0])
    # the new order builds them
    DecentralizedHybridRBF(r, force_axes=[0])
    RobustHybridMotionForce(PointMass2LinkRegressor(), RobustHybridGains(),
                            frame=ComplianceFrame(0.0), selection=[0.0, 1.0])


def _table() -> str:
    text = DOCS.read_text()
    start = text.index("## Controller constructors")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_the_docs_table_lists_every_controller_with_its_signature(cls):
    """Each row: module, class, the arguments as ``inspect.signature`` gives them with
    defaults shortened to ``=…`` (the convention's reading of every name)."""
    parts = []
    for p in inspect.signature(cls).parameters.values():
        if p.kind is P.KEYWORD_ONLY and "*" not in parts:
            parts.append("*")
        parts.append(p.name if p.default is P.empty else f"{p.name}=…")
    row = re.search(rf"^\| `{cls.__module__.rsplit('.', 1)[1]}` \| `{cls.__name__}`[^|]*\| "
                    rf"`([^`]*)`", _table(), re.MULTILINE)
    assert row, f"docs/architecture.md has no row for {cls.__name__}"
    assert row.group(1) == ", ".join(parts), cls.__name__
