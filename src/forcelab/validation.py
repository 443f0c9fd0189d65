"""Input checks shared by every component. Each raises ``ValueError`` saying what was expected.

Validation happens at construction time, never on the per-tick hot path.
"""

from __future__ import annotations

import difflib
import math

import numpy as np


def as_array(value, name: str, finite: bool = True) -> np.ndarray:
    """``value`` as a new float array. ``None``, strings and what is not numeric are refused by
    ``name``; so are NaN entries and, with ``finite`` (the default), ±inf entries."""
    if value is None or isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be numeric, got {value!r}")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be numeric, got {_short(value)}") from None
    check_finite(arr, name, allow_inf=not finite)
    return arr


def as_vector(value, size: int | None, name: str, finite: bool = True) -> np.ndarray:
    """``value`` as a float vector of length ``size`` (scalars are broadcast), finite unless
    ``finite=False`` (which still refuses NaN)."""
    arr = as_array(value, name, finite)
    if arr.ndim == 0 and size is not None:
        arr = np.full(size, float(arr))
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        want = f"({size},)" if size is not None else "a vector"
        raise ValueError(f"{name} must have shape {want}, got shape {arr.shape}")
    return arr


def as_matrix(value, shape: tuple[int, int], name: str, finite: bool = True) -> np.ndarray:
    """``value`` as a finite float matrix of ``shape``; a scalar or vector becomes a diagonal
    matrix."""
    arr = as_array(value, name, finite)
    if arr.ndim == 0:
        arr = float(arr) * np.eye(shape[0])
    elif arr.ndim == 1 and shape[0] == shape[1] and arr.shape[0] == shape[0]:
        arr = np.diag(arr)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape} (or be a scalar/diagonal), got {arr.shape}")
    return arr


def check_finite(arr, name: str, allow_inf: bool = False) -> None:
    """``ValueError`` naming ``name`` and the first bad entry if ``arr`` has a NaN (or, unless
    ``allow_inf``, an infinite) entry."""
    arr = np.asarray(arr)
    bad = np.isnan(arr) if allow_inf else ~np.isfinite(arr)
    if np.any(bad):
        where = "" if arr.ndim == 0 else f" (entry {np.argwhere(bad)[0].tolist()})"
        raise ValueError(f"{name} must be {'a number' if allow_inf else 'finite'}, got "
                         f"{arr[bad].flat[0]}{where}")


def all_finite(a: np.ndarray) -> bool:
    """Every entry of ``a`` finite, for the per-tick checks: one sum of its floats (a NaN or
    inf makes it non-finite; cheaper than a numpy call at a state's size), the exact test
    only when it is not (finite entries beyond 1e308 overflow the sum)."""
    return math.isfinite(sum(a.ravel().tolist())) or bool(np.all(np.isfinite(a)))


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _real(value, name: str, expected: str) -> float:
    """``float(value)``, refusing ``None``, booleans, strings and what is not a number with
    ``"<name> must be <expected>, got …"``."""
    if isinstance(value, (str, bytes, bool)) or value is None:
        raise ValueError(f"{name} must be {expected}, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {expected}, got {_short(value)}") from None


def finite(value, name: str, allow_inf: bool = False) -> float:
    """A finite real number (``allow_inf``: +inf too, "never" for a time)."""
    v = _real(value, name, "a number")
    if not (np.isfinite(v) or (allow_inf and v == np.inf)):
        raise ValueError(f"{name} must be {'a number or inf' if allow_inf else 'finite'}, "
                         f"got {value!r}")
    return v


def count(value, name: str, minimum: int = 1) -> int:
    """A whole number ``>= minimum`` (an integral float such as ``5.0`` is accepted)."""
    v = _real(value, name, f"an integer >= {minimum}")
    if not (np.isfinite(v) and v == int(v) and v >= minimum):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(v)


def indices(value, size: int, name: str) -> tuple[int, ...]:
    """Distinct integer indices into ``range(size)`` (a single index is accepted)."""
    if isinstance(value, (str, bytes)) or value is None:
        raise ValueError(f"{name} must be indices in 0..{size - 1}, got {value!r}")
    items = tuple(np.ravel(np.asarray(value, dtype=object)))
    out = tuple(count(i, f"{name} entry", minimum=0) for i in items)
    if any(i >= size for i in out) or len(set(out)) != len(out):
        raise ValueError(f"{name} {list(out)} must be distinct indices in 0..{size - 1}")
    return out


def positive(value, name: str, allow_zero: bool = False) -> float:
    """A positive (or non-negative) finite scalar."""
    if value is None or isinstance(value, bool):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {_short(value)}") from None
    ok = v >= 0 if allow_zero else v > 0
    if not (ok and np.isfinite(v)):
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return v


def positive_fields(obj, names, label: str, allow_zero: bool = False) -> None:
    """Check that each named attribute of ``obj`` (a gains dataclass) is positive."""
    for name in names:
        positive(getattr(obj, name), f"{label} {name}", allow_zero=allow_zero)


def positive_vector(value, size: int | None, name: str, allow_zero: bool = False) -> np.ndarray:
    arr = as_vector(value, size, name)
    bad = arr < 0 if allow_zero else arr <= 0
    if np.any(bad):
        raise ValueError(f"every entry of {name} must be {'>= 0' if allow_zero else '> 0'}, "
                         f"got {arr.tolist()}")
    return arr


def positive_definite(value, size: int, name: str, semi: bool = False) -> np.ndarray:
    """A symmetric positive-(semi)definite ``size``×``size`` matrix (scalar/diagonal accepted)."""
    M = as_matrix(value, (size, size), name)
    if not np.allclose(M, M.T, atol=1e-12):
        raise ValueError(f"{name} must be symmetric, got {M.tolist()}")
    w = np.linalg.eigvalsh(M)
    if (w.min() < 0) if semi else (w.min() <= 0):
        raise ValueError(f"{name} must be positive {'semi-' if semi else ''}definite; "
                         f"its smallest eigenvalue is {w.min():.4g}")
    return M


def selection_matrix(value, size: int, name: str = "S") -> np.ndarray:
    """A diagonal 0/1 selection matrix (a vector of 0/1 is accepted)."""
    M = as_matrix(value, (size, size), name)
    if not (np.allclose(M, np.diag(np.diag(M))) and np.all(np.isin(np.diag(M), (0.0, 1.0)))):
        raise ValueError(f"{name} must be a diagonal matrix of 0s and 1s, got {M.tolist()}")
    return M


def unknown(name: str, value, valid) -> ValueError:
    """``ValueError`` for a name not among ``valid``: all of them when there are at most six,
    else up to five close matches (``difflib``), so the message stays under 300 characters."""
    valid = sorted(valid)
    close = difflib.get_close_matches(str(value), valid, n=5, cutoff=0.5)
    if len(valid) <= 6:
        hint = f"; valid choices: {', '.join(valid)}"
    elif close:
        hint = f"; did you mean {', '.join(close)}?"
    else:
        hint = f" ({len(valid)} are known)"
    return ValueError(f"unknown {name} {value!r}{hint}")


def choice(value: str, valid, name: str) -> str:
    """``value`` if it is one of ``valid``, else :func:`unknown`'s error."""
    if value not in valid:
        raise unknown(name, value, valid)
    return value
