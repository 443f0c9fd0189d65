"""Scenario configuration: frozen dataclasses with units, overridable by dotted keys.

Every field is declared with :func:`param`, which records its unit and a one-line
description for ``forcelab describe``. ``apply_overrides(cfg, {"environment.stiffness":
"2000"})`` returns a new configuration, coercing strings to the field's type.
"""

from __future__ import annotations

import ast
import dataclasses
from dataclasses import dataclass, field
from typing import Any

from forcelab.validation import unknown


def param(default, unit: str = "", doc: str = ""):
    """A configuration field with a unit and a description."""
    if isinstance(default, (list, dict)):
        raise TypeError("use tuples for sequence defaults (configs are frozen)")
    return field(default=default, metadata={"unit": unit, "doc": doc})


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
    if isinstance(new, str) and not isinstance(old, str):
        try:
            new = ast.literal_eval(new) if not isinstance(old, bool) else new
        except (ValueError, SyntaxError):
            raise ValueError(f"{key}: cannot read {new!r} as a {type(old).__name__}") from None
    try:
        if isinstance(old, bool):
            if isinstance(new, str):
                low = new.strip().lower()
                if low not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError
                return low in ("true", "1", "yes")
            return bool(new)
        if isinstance(old, int):
            if float(new) != int(float(new)):
                raise ValueError
            return int(new)
        if isinstance(old, float):
            return float(new)
        if isinstance(old, tuple):
            seq = tuple(new) if isinstance(new, (list, tuple)) else (new,)
            if old and all(isinstance(v, (int, float)) for v in old):
                seq = tuple(float(v) for v in seq)
            return seq
        if isinstance(old, str):
            return str(new)
        if old is None:
            return new
    except (TypeError, ValueError):
        raise ValueError(f"{key}: expected a {type(old).__name__}, got {new!r}") from None
    return new


def apply_overrides(cfg, overrides: dict | None):
    """A copy of ``cfg`` with dotted-key overrides applied (values may be strings)."""
    if not overrides:
        return cfg
    valid = [p.key for p in flatten(cfg)]
    for key, value in overrides.items():
        if key not in valid:
            raise unknown("parameter", key, valid)
        cfg = _replace(cfg, key.split("."), value, key)
    return cfg


def _replace(cfg, path, value, key):
    head = path[0]
    old = getattr(cfg, head)
    new = _replace(old, path[1:], value, key) if len(path) > 1 else _coerce(old, value, key)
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
