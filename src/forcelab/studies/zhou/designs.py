"""Paper B's certified designs, stored beside the study and re-verified wherever they load.

`zhou-dong-li-nonfragile-hinf-torque-sensorless.txt`, §5: the non-fragile H∞ DOF controller
of each parameter set the scenarios build (the ``synthesis`` section: the ``σ2`` leak and the
pole disk; the plant of :func:`~forcelab.studies.zhou.problem.zhou_augmented_plant`, §5's perturbation
set) is a record in ``designs.json`` (:mod:`forcelab.synthesis.store`). Loading it costs a
verification (≈0.5 s), not a synthesis (≈4 s), and gives the same gains on every machine: the
LMI solve's last bits follow the BLAS kernel, and on some kernels it used to fail outright.

A parameter set with no stored design (a sweep over the leak, say) is synthesised through the
disk cache. ``forcelab synthesize zhou --write`` regenerates the file from scratch
(:func:`synthesise`, :func:`record`, :func:`write_designs`); the commit that does so says why.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

from forcelab.studies.zhou.problem import section5_perturbation, zhou_augmented_plant
from forcelab.synthesis import (
    DiskRegion,
    DOFSynthesis,
    SynthesisError,
    nonfragile_hinf_dof,
    store,
)

DESIGN_FILE = Path(__file__).with_name("designs.json")


def section5_problem(leak: float, centre: float, radius: float):
    """``(plant, perturbation, region)`` of §5 for one parameter set."""
    return (zhou_augmented_plant(leak), section5_perturbation(),
            DiskRegion(centre, radius))


def _parameters(leak, centre, radius) -> dict:
    return {"leak": float(leak), "disk_centre": float(centre), "disk_radius": float(radius)}


def stored_records(path: Path = DESIGN_FILE) -> list[dict]:
    """The records of ``path`` (none when it does not exist)."""
    if not path.is_file():
        return []
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return list(data["designs"])
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise SynthesisError(f"{path}: not a design file ({exc})") from None


def _find(leak, centre, radius, path: Path) -> dict | None:
    want = _parameters(leak, centre, radius)
    for rec in stored_records(path):
        if rec.get("parameters") == want:
            expected = store.problem(*section5_problem(leak, centre, radius))
            if any(rec["problem"].get(k) != expected[k] for k in ("plant", "perturbation",
                                                                 "region")):
                raise SynthesisError(f"{path.name} {want}: its problem data are not §5's for "
                                     "these parameters")
            return rec
    return None


@lru_cache(maxsize=8)
def certified(leak: float, centre: float, radius: float,
              path: Path = DESIGN_FILE) -> DOFSynthesis:
    """The verified §5 design for one parameter set: stored and re-verified here, or (a set
    with no stored design) synthesised through the disk cache. Cached within the process."""
    rec = _find(leak, centre, radius, path)
    if rec is not None:
        return store.from_record(rec, f"{path.name} {_parameters(leak, centre, radius)}")
    return store.cached_synthesis(*section5_problem(leak, centre, radius))


def synthesise(leak: float, centre: float, radius: float) -> DOFSynthesis:
    """The §5 synthesis from scratch (no file, no cache), verified."""
    plant, perturbation, region = section5_problem(leak, centre, radius)
    return nonfragile_hinf_dof(plant, perturbation, None, region)


def record(leak: float, centre: float, radius: float, syn: DOFSynthesis) -> dict:
    """The stored record of a §5 synthesis (its parameters first, for the reader)."""
    prob = store.problem(*section5_problem(leak, centre, radius), None, **syn.settings)
    return {"parameters": _parameters(leak, centre, radius), **store.to_record(syn, prob)}


def write_designs(records: list[dict], path: Path = DESIGN_FILE) -> Path:
    """Write ``records`` (of :func:`record`) as the design file ``path``, atomically."""
    from forcelab.files import atomic_write_text

    doc = {"about": "Paper B §5 non-fragile H∞ DOF designs (forcelab.studies.zhou.designs); "
                    "regenerate with `forcelab synthesize zhou --write`",
           "designs": list(records)}
    atomic_write_text(path, json.dumps(doc, indent=1, ensure_ascii=False) + "\n")
    certified.cache_clear()
    return path
