"""Where a result was made: forcelab's version and commit, the packages, the CPU and the BLAS.

A number that depends on the machine is only worth as much as the record of the machine; every
output (a run's ``meta.json``, ``summary.md``, the report page, the golden, a stored LMI
design) carries :func:`provenance`. The BLAS library and the kernel OpenBLAS picked for this
CPU (``OPENBLAS_CORETYPE`` overrides it) come from threadpoolctl.
"""

from __future__ import annotations

import functools
import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

#: The packages whose versions a result records.
PACKAGES = ("numpy", "scipy", "pin", "mujoco", "cvxpy", "clarabel", "scs")


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _commit() -> str | None:
    """The git commit of a source checkout (with ``+dirty`` for local changes), else None."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        out = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty=+dirty",
                              "--abbrev=12"], capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else :func:`platform.processor`)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def blas() -> list[dict]:
    """Each BLAS/LAPACK library loaded in this process: name, version, kernel, threads.

    numpy and scipy.linalg are imported first so that their BLAS libraries are loaded
    (threadpoolctl lists loaded ones only, and the two wheels may each bring their own).
    """
    import numpy  # noqa: F401
    try:
        import scipy.linalg  # noqa: F401
    except ImportError:
        pass
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return [{"library": "unknown (threadpoolctl not installed)"}]
    return [{"library": i.get("internal_api"), "version": i.get("version"),
             "kernel": i.get("architecture"), "threads": i.get("num_threads"),
             "file": Path(i.get("filepath", "")).name}
            for i in threadpool_info() if i.get("user_api") == "blas"]


@functools.lru_cache(maxsize=1)
def _static() -> dict:
    import forcelab

    return {"forcelab": forcelab.__version__, "commit": _commit(),
            "python": platform.python_version(),
            "packages": {p: _version(p) for p in PACKAGES},
            "cpu": cpu_model(), "machine": platform.machine(), "system": platform.system()}


def provenance() -> dict:
    """forcelab version and commit, Python, package versions, CPU, and the BLAS in use.

    ``OPENBLAS_CORETYPE`` is recorded when set (it forces OpenBLAS's kernel).
    """
    out = dict(_static())
    out["packages"] = dict(out["packages"])
    out["blas"] = blas()
    out["openblas_coretype"] = os.environ.get("OPENBLAS_CORETYPE") or None
    return out


def kernels(prov: dict | None = None) -> str:
    """``"openblas 0.3.31 SkylakeX"``: the BLAS line of a provenance record, for footers."""
    prov = provenance() if prov is None else prov
    return ", ".join(" ".join(str(b[k]) for k in ("library", "version", "kernel") if b.get(k))
                     for b in prov.get("blas", [])) or "unknown"


def one_line(prov: dict | None = None) -> str:
    """A one-line human summary of :func:`provenance` (for Markdown and HTML footers).

    A record read back from a file may lack fields (an older forcelab wrote it): each
    missing one reads ``unknown``. ``OPENBLAS_CORETYPE`` is named where it was set.
    """
    p = provenance() if prov is None else prov
    pk = ", ".join(f"{k} {v}" for k, v in (p.get("packages") or {}).items() if v)
    commit = f" ({p['commit']})" if p.get("commit") else ""
    core = (f"; OPENBLAS_CORETYPE={p['openblas_coretype']}" if p.get("openblas_coretype")
            else "")
    return (f"forcelab {p.get('forcelab', 'unknown')}{commit}; "
            f"Python {p.get('python', 'unknown')}; {pk or 'packages unknown'}; "
            f"CPU {p.get('cpu', 'unknown')}; BLAS {kernels(p)}{core}")


if __name__ == "__main__":   # python -m forcelab.provenance
    import json

    json.dump(provenance(), sys.stdout, indent=2)
    print()
