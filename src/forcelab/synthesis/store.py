"""Certified DOF designs as data: a readable record, re-verified wherever it is loaded, and a
disk cache keyed by the problem, so that no process repeats a synthesis it has done.

A record holds the problem (plant, perturbation set, pole region, required γ), the gains, the
LMI certificate ``(P, ε, δ)`` at the certified γ, the route and settings that produced it and
their provenance. Floats are written by ``repr`` (JSON), so a loaded design is bit-for-bit the
stored one: the science does not depend on the machine that loads it. What may depend on the
machine, the check, is redone at every load by :func:`from_record` (:func:`verify_dof` with the
certificate); a record that fails it is refused with one line naming the check and margin.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from forcelab.synthesis.nonfragile_hinf import (
    DiskRegion,
    DOFGains,
    DOFSynthesis,
    GainPerturbation,
    PlantMatrices,
    SynthesisError,
    nonfragile_hinf_dof,
    verify_dof,
)

FORMAT = "forcelab non-fragile H-infinity DOF design, v1"
#: The independent check a loaded design must pass (that of the synthesis itself).
VERIFY = {"n_samples": 1000, "seed": 0, "tol": 1e-6}
_GAINS = ("Ac", "Bc", "Cc", "Dc")
_PLANT = ("A", "B", "Bw", "Cy", "Cz", "Dzw")
_PERT = ("La", "Ma", "Lb", "Mb", "Lc", "Mc", "Ld", "Md")


def problem(plant: PlantMatrices, perturbation: GainPerturbation, region: DiskRegion,
            gamma: float | None = None, **settings) -> dict:
    """The synthesis problem as plain data (what a record stores and the cache key hashes)."""
    return {"plant": {"name": plant.name, **{k: getattr(plant, k).tolist() for k in _PLANT}},
            "perturbation": {k: getattr(perturbation, k).tolist() for k in _PERT},
            "region": {"centre": region.centre, "radius": region.radius},
            "gamma_required": gamma, "settings": settings}


def key(prob: dict) -> str:
    """SHA-256 of the problem data and forcelab's version (a new version never reuses)."""
    import forcelab

    text = json.dumps({"problem": prob, "forcelab": forcelab.__version__}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def to_record(syn: DOFSynthesis, prob: dict, provenance: dict | None = None) -> dict:
    """A JSON-able record of a verified synthesis of ``prob`` (see :func:`problem`)."""
    if syn.P is None:
        raise ValueError("the synthesis carries no certificate P; it cannot be stored")
    from forcelab.provenance import provenance as current

    return {"format": FORMAT, "problem": prob, "gamma": syn.gamma,
            "gains": {k: getattr(syn.gains, k).tolist() for k in _GAINS},
            "certificate": {"P": syn.P.tolist(), "eps_hinf": list(map(float, syn.eps_hinf)),
                            "eps_disk": list(map(float, syn.eps_disk))},
            "synthesis": {"status": syn.status, "routes": list(syn.routes),
                          "settings": syn.settings,
                          "gamma_history": list(map(float, syn.gamma_history))},
            "verification": {**VERIFY, "at_creation": syn.verification.summary()
                             if syn.verification is not None else None},
            "provenance": current() if provenance is None else provenance}


def _problem_objects(prob: dict):
    p = prob["plant"]
    plant = PlantMatrices(*(p[k] for k in _PLANT), name=p.get("name", ""))
    pert = GainPerturbation(*(prob["perturbation"][k] for k in _PERT))
    return plant, pert, DiskRegion(prob["region"]["centre"], prob["region"]["radius"])


def from_record(rec: dict, where: str = "design record") -> DOFSynthesis:
    """The synthesis a record holds, re-verified here (``.verification``); refused with one
    line naming the failed check and its margin. ``where`` names the record in messages."""
    if not isinstance(rec, dict) or rec.get("format") != FORMAT:
        raise SynthesisError(f"{where}: not a {FORMAT!r} record")
    try:
        plant, pert, region = _problem_objects(rec["problem"])
        gains = DOFGains(*(rec["gains"][k] for k in _GAINS))
        c, s = rec["certificate"], rec["synthesis"]
        n2 = plant.n + gains.Ac.shape[0]
        if np.shape(c["P"]) != (n2, n2) or len(c["eps_hinf"]) != 4 or len(c["eps_disk"]) != 4:
            raise ValueError(f"the certificate needs P {n2}x{n2} and four ε and δ")
        syn = DOFSynthesis.from_certificate(
            gains, c["P"], rec["gamma"], c["eps_hinf"], c["eps_disk"], region,
            status=s["status"], gamma_history=s["gamma_history"], routes=tuple(s["routes"]),
            settings=s["settings"])
    except (KeyError, TypeError, ValueError, np.linalg.LinAlgError) as exc:
        raise SynthesisError(f"{where}: malformed ({type(exc).__name__}: {exc})") from None
    ver = verify_dof(plant, gains, pert, syn.gamma, region, n_samples=VERIFY["n_samples"],
                     seed=VERIFY["seed"], tol=VERIFY["tol"], certificate=syn.certificate)
    if not ver.passed:
        raise SynthesisError(f"{where}: stored design refused on this machine: "
                             f"{_failed_check(ver)}")
    object.__setattr__(syn, "verification", ver)
    return syn


def _failed_check(v) -> str:
    """The first failed check of a :class:`Verification` and its margin, in one line."""
    if v.certificate_margin is not None and v.certificate_margin >= 0:
        return (f"certificate LMIs not negative definite (largest scaled eigenvalue "
                f"{v.certificate_margin:.3g} >= 0)")
    if v.n_failed_eig:
        return (f"pole region: {v.n_failed_eig}/{v.n_checked} loops with a pole outside the "
                f"disk (worst |λ−q|/r = {v.worst_radius:.4f} > 1)")
    return (f"H∞ norm: {v.n_failed_norm}/{v.n_checked} loops above γ = {v.gamma:.5g} "
            f"(worst ‖T‖∞ = {v.worst_norm:.5g}, max Re λ = {v.max_spectral_abscissa:.3g})")


# ------------------------------------------------------------------ disk cache
def cache_dir() -> Path:
    """``$FORCELAB_CACHE_DIR`` or ``$XDG_CACHE_HOME/forcelab`` (``~/.cache/forcelab``)."""
    env = os.environ.get("FORCELAB_CACHE_DIR")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "forcelab"


def cached_synthesis(plant: PlantMatrices, perturbation: GainPerturbation, region: DiskRegion,
                     gamma: float | None = None, **settings) -> DOFSynthesis:
    """:func:`nonfragile_hinf_dof` through the disk cache: a record of the same problem (and
    forcelab version) is loaded and re-verified; otherwise the synthesis runs and its record is
    written (atomically). A cached record that fails its check is synthesised again."""
    from forcelab.files import atomic_write_text

    prob = problem(plant, perturbation, region, gamma, **settings)
    path = cache_dir() / "synthesis" / f"{key(prob)}.json"
    if path.is_file():
        try:
            return from_record(json.loads(path.read_text()), str(path))
        except (SynthesisError, json.JSONDecodeError, OSError):
            pass                              # a stale or damaged entry: solve again
    syn = nonfragile_hinf_dof(plant, perturbation, gamma, region, **settings)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, json.dumps(to_record(syn, prob), indent=1) + "\n")
    except OSError:
        pass                                  # a read-only home: the result still stands
    return syn
