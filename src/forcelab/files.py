"""Files that are either whole or absent: atomic writes, and an NPZ reader that refuses bad files.

A file is written to a temporary name in its own folder and then moved into place with
:func:`os.replace`, which is atomic on POSIX and Windows when both names are on one file
system (hence the same folder). A crash or an exception mid-write leaves the old file, or no
file, never half of one. Depends on numpy only, so any part of forcelab may use it.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path
from typing import Callable, Iterable

import numpy as np


def jsonable(obj):
    """``json.dumps``'s ``default``: numpy arrays and scalars as lists and numbers, anything
    else as its text."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return str(obj)


def atomic_write(path, writer: Callable, *, binary: bool = True) -> Path:
    """Write ``path`` by calling ``writer(fh)`` on a temporary file, then rename it into place.

    The temporary file is flushed and fsynced before the rename, so the rename never exposes
    unwritten data; if ``writer`` raises, the temporary file is removed and ``path`` is left
    as it was. The new file gets the usual permissions (``0o666`` less the umask).
    """
    path = Path(path)
    tmp = _stage(path, writer, binary)
    _commit([(tmp, path)])
    return path


def atomic_write_all(items: Iterable[tuple]) -> list[Path]:
    """Write several files ``(path, writer)`` together: all are staged before any is renamed.

    A writer that fails leaves every target as it was (not some new, some old); only a crash
    during the renames themselves, in the order given, can mix them. Put the file whose
    presence marks a complete set last. Writers get binary handles.
    """
    staged = []
    try:
        for path, writer in items:
            staged.append((_stage(Path(path), writer, True), Path(path)))
    except BaseException:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
        raise
    _commit(staged)
    return [path for _, path in staged]


def atomic_write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda fh: fh.write(text), binary=False)


def atomic_save_npz(path, arrays: dict, *, compressed: bool = True) -> Path:
    """Write ``arrays`` as an NPZ archive at ``path`` atomically."""
    return atomic_write(path, npz_writer(arrays, compressed=compressed))


def npz_writer(arrays: dict, *, compressed: bool = True) -> Callable:
    """A writer of ``arrays`` as NPZ, for :func:`atomic_write` or :func:`atomic_write_all`.

    It writes through the handle, which also keeps numpy from appending ``.npz`` to a name.
    """
    return lambda fh: (np.savez_compressed if compressed else np.savez)(fh, **arrays)


def text_writer(text: str) -> Callable:
    """A writer of ``text`` as UTF-8, for :func:`atomic_write_all`."""
    return lambda fh: fh.write(text.encode("utf-8"))


def _stage(path: Path, writer: Callable, binary: bool) -> Path:
    """``writer``'s output, complete and on disk, under a temporary name beside ``path``."""
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    try:
        with (os.fdopen(fd, "wb") if binary
              else os.fdopen(fd, "w", encoding="utf-8", newline="")) as fh:
            writer(fh)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def _commit(staged: list[tuple[Path, Path]]) -> None:
    try:
        for k, (tmp, path) in enumerate(staged):
            os.replace(tmp, path)
    except BaseException:
        for tmp, _ in staged[k:]:
            tmp.unlink(missing_ok=True)
        raise
    for folder in {path.parent for _, path in staged}:
        _fsync_dir(folder)


def load_npz(path, required: Iterable[str] = ()) -> dict[str, np.ndarray]:
    """Every array of the NPZ archive ``path``, read eagerly and without pickle.

    Raises
    ------
    ValueError
        Naming the file and the fault, for a missing, truncated or corrupt archive, a file
        that is not an NPZ archive at all, one holding object (pickled) arrays, or one lacking
        a key of ``required``. Pickle stays off because loading it runs arbitrary code.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head[:2] != b"PK":
        raise ValueError(f"{path}: not an NPZ archive (it starts with {head!r}, "
                         "not a zip header)")
    arrays, key = {}, None
    try:
        with np.load(path, allow_pickle=False) as z:
            for key in z.files:
                arrays[key] = z[key]
    except ValueError as exc:
        if "pickle" in str(exc) or "Object arrays" in str(exc):
            raise ValueError(f"{path}: array {key!r} holds pickled (object) data, "
                             "refused") from exc
        raise ValueError(f"{path}: corrupt NPZ archive ({exc})") from exc
    except Exception as exc:  # BadZipFile, EOFError, zlib.error, ... from a damaged archive
        raise ValueError(f"{path}: truncated or corrupt NPZ archive "
                         f"({type(exc).__name__}: {exc})") from exc
    missing = [k for k in required if k not in arrays]
    if missing:
        raise ValueError(f"{path}: not the expected archive, lacks {missing}; "
                         f"it holds {sorted(arrays)}")
    return arrays


def _fsync_dir(folder: Path) -> None:
    """Make the rename itself durable (POSIX); a no-op where folders cannot be opened."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
