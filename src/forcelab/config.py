"""Scenario configuration: frozen dataclasses with units, overridable by dotted keys.

Every field is declared with :func:`param`, which records its unit, a one-line description
for ``forcelab describe`` and its legal range (a :class:`Range`; by default a float or a
tuple of floats must be finite and an integer must be at least 1). ``apply_overrides(cfg,
{"environment.stiffness": "2000"})`` returns a new configuration, coercing strings to the
field's type and refusing a value out of range, or a tuple of another length, by name.
:func:`validate` checks a whole configuration the same way.
"""

from __future__ import annotations

import ast
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from forcelab.validation import unknown


@dataclass(frozen=True)
class Range:
    """The legal values of a numeric field (each entry, for a tuple).

    ``low``/``high`` bound it (``None``: unbounded), ``*_open`` makes a bound strict;
    ``integer`` asks for a whole number; ``finite=False`` also admits +inf (a time that
    never comes, say). NaN is never legal.
    """

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    finite: bool = True

    def admits(self, v: float) -> bool:
        if math.isnan(v) or (self.finite and math.isinf(v)):
            return False
        if self.integer and not (math.isfinite(v) and v == int(v)):
            return False
        if self.low is not None and (v <= self.low if self.low_open else v < self.low):
            return False
        return self.high is None or (v < self.high if self.high_open else v <= self.high)

    def __str__(self) -> str:
        kind = "an integer" if self.integer else "a finite number" if self.finite else "a number"
        lo = "" if self.low is None else f"{'>' if self.low_open else '>='} {self.low:g}"
        hi = "" if self.high is None else f"{'<' if self.high_open else '<='} {self.high:g}"
        if lo and hi:
            return f"{kind} in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}" \
                   f"{')' if self.high_open else ']'}"
        return " ".join(x for x in (kind, lo, hi) if x)


FINITE = Range()
POSITIVE = Range(0.0, low_open=True)
NONNEG = Range(0.0)
NEGATIVE = Range(None, 0.0, high_open=True)
PROBABILITY = Range(0.0, 1.0)
UNIT_OPEN = Range(0.0, 1.0, high_open=True)
COUNT = Range(1.0, integer=True)
NATURAL = Range(0.0, integer=True)
#: a time that may be +inf ("never")
TIME_OR_NEVER = Range(0.0, finite=False)


def param(default, unit: str = "", doc: str = "", check: Range | None = None):
    """A configuration field with a unit, a description and its legal range ``check``
    (default: :data:`FINITE` for floats and tuples of floats, :data:`COUNT` for integers)."""
    if isinstance(default, (list, dict)):
        raise TypeError("use tuples for sequence defaults (configs are frozen)")
    if check is None:
        check = _default_range(default)
    if check is not None:
        _check_value(default, check, f"default of {doc or unit or 'a parameter'}")
    return field(default=default, metadata={"unit": unit, "doc": doc, "check": check})


def _default_range(default) -> Range | None:
    if isinstance(default, bool) or isinstance(default, str) or default is None:
        return None
    if isinstance(default, int):
        return COUNT
    return FINITE


def _numbers(value) -> tuple:
    return value if isinstance(value, tuple) else (value,)


def _check_value(value, check: Range, key: str, unit: str = "") -> None:
    for v in _numbers(value):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not check.admits(float(v)):
            unit = f" [{unit}]" if unit else ""
            raise ValueError(f"{key} = {value!r}: expected {check}{unit}")


def validate(cfg, prefix: str = ""):
    """``cfg`` if every numeric field is in its declared :class:`Range`, else ``ValueError``
    naming the key, the value and the range."""
    for f in dataclasses.fields(cfg):
        val = getattr(cfg, f.name)
        if dataclasses.is_dataclass(val):
            validate(val, f"{prefix}{f.name}.")
        elif f.metadata.get("check") is not None:
            _check_value(val, f.metadata["check"], prefix + f.name, f.metadata.get("unit", ""))
    return cfg


def section(cls):
    """A nested configuration section (a default-constructed dataclass)."""
    return field(default_factory=cls)


@dataclass(frozen=True)
class Parameter:
    key: str
    value: Any
    unit: str
    doc: str


def flatten(cfg, prefix: str = "") -> list[Parameter]:
    """Every leaf parameter of ``cfg`` with its dotted key."""
    out = []
    for f in dataclasses.fields(cfg):
        val = getattr(cfg, f.name)
        key = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(val):
            out.extend(flatten(val, key + "."))
        else:
            out.append(Parameter(key, val, f.metadata.get("unit", ""), f.metadata.get("doc", "")))
    return out


def to_dict(cfg) -> dict:
    return dataclasses.asdict(cfg)


def _coerce(old, new, key: str):
    """``new`` as the type of ``old`` (strings are read as Python literals); ``ValueError``
    for what cannot be, and for a tuple of another length than ``old``."""
    if isinstance(new, str) and not isinstance(old, (str, bool)):
        try:
            new = ast.literal_eval(new)
        except (ValueError, SyntaxError, MemoryError, RecursionError):
            raise ValueError(f"{key}: cannot read {new!r} as {_a(old)}") from None
    try:
        if isinstance(old, bool):
            return _boolean(new)
        if isinstance(old, (int, float)):
            if isinstance(new, (bool, str)) or not isinstance(new, (int, float)):
                raise TypeError
            whole = isinstance(old, int) and math.isfinite(new) and float(new) == int(new)
            return int(new) if whole else float(new)   # a non-integer fails the range
        if isinstance(old, tuple):
            seq = tuple(new) if isinstance(new, (list, tuple)) else (new,)
            if old and all(isinstance(v, (int, float)) for v in old):
                seq = tuple(_coerce(float(old[0]), v, key) for v in seq)
            if old and len(seq) != len(old):
                raise ValueError(f"{key}: expected {len(old)} values, got {len(seq)} ({new!r})")
            return seq
        if isinstance(old, str):
            if not isinstance(new, str):
                raise TypeError
            return new
    except (TypeError, OverflowError):
        raise ValueError(f"{key}: expected {_a(old)}, got {new!r}") from None
    return new


def _a(old) -> str:
    return {bool: "true or false", int: "an integer", float: "a number", tuple: "a tuple",
            str: "a string"}.get(type(old), type(old).__name__)


def _boolean(new) -> bool:
    if isinstance(new, str):
        low = new.strip().lower()
        if low in ("true", "1", "yes", "false", "0", "no"):
            return low in ("true", "1", "yes")
    elif isinstance(new, (bool, int)) and new in (0, 1):
        return bool(new)
    raise TypeError


def apply_overrides(cfg, overrides: dict | None):
    """A copy of ``cfg`` with dotted-key overrides applied (values may be strings)."""
    if not overrides:
        return cfg
    valid = [p.key for p in flatten(cfg)]
    for key, value in overrides.items():
        if key not in valid:
            raise unknown("parameter", key, valid)
        cfg = _replace(cfg, key.split("."), value, key)
    return validate(cfg)


def _replace(cfg, path, value, key):
    head = path[0]
    old = getattr(cfg, head)
    if len(path) > 1:
        return dataclasses.replace(cfg, **{head: _replace(old, path[1:], value, key)})
    new = _coerce(old, value, key)
    f = next(f for f in dataclasses.fields(cfg) if f.name == head)
    if f.metadata.get("check") is not None:
        _check_value(new, f.metadata["check"], key, f.metadata.get("unit", ""))
    return dataclasses.replace(cfg, **{head: new})


def parse_assignments(items) -> dict:
    """``["a.b=1", "c=2"]`` → ``{"a.b": "1", "c": "2"}``."""
    out = {}
    for item in items or ():
        if "=" not in item:
            raise ValueError(f"expected key=value, got {item!r}")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out
