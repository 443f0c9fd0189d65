"""Input checks shared by every component. Each raises ``ValueError`` saying what was expected.

Validation happens at construction time, never on the per-tick hot path.
"""

from __future__ import annotations

import difflib

import numpy as np


def as_vector(value, size: int | None, name: str) -> np.ndarray:
    """``value`` as a float vector of length ``size`` (scalars are broadcast)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numeric, got {value!r}") from None
    if arr.ndim == 0 and size is not None:
        arr = np.full(size, float(arr))
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        want = f"({size},)" if size is not None else "a vector"
        raise ValueError(f"{name} must have shape {want}, got shape {arr.shape}")
    return arr.copy()


def as_matrix(value, shape: tuple[int, int], name: str) -> np.ndarray:
    """``value`` as a float matrix of ``shape``; a scalar or vector becomes a diagonal matrix."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = float(arr) * np.eye(shape[0])
    elif arr.ndim == 1 and shape[0] == shape[1] and arr.shape[0] == shape[0]:
        arr = np.diag(arr)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape} (or be a scalar/diagonal), got {arr.shape}")
    return arr.copy()


def check_finite(arr, name: str) -> None:
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")


def positive(value, name: str, allow_zero: bool = False) -> float:
    """A positive (or non-negative) finite scalar."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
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
    if np.any(bad) or not np.all(np.isfinite(arr)):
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
