"""``forcelab identify``: a scenario's arm identified on its own true plant (issue 26).

The scenario is built as it runs (its true plant, its sensors: the ``-realistic`` twin's are
a real cell's), and its plant moved into free space (:func:`~forcelab.identification.procedure.free_space`); the excitation (:mod:`forcelab.identification.excitation`) is designed on
the controller's told model and run on that plant (:mod:`~forcelab.identification.experiment`,
the recorder's view only); Eq. (1) is fitted on every period but the last
(:func:`~forcelab.identification.inertial.fit`: base columns, the others told), and the last
period validates it: the torques the identified model and the told one predict there
against the measured ones. Written: ``identified.json`` (the parameters, their standard
errors, which were identified, the told values, the validation errors) and
``torques.png``. The identified values are never read from the plant's objects.
"""

from __future__ import annotations

import json
from pathlib import Path

from forcelab.files import atomic_write_text
from forcelab.identification.procedure import Identified, identify_arm, record_of, told_robot
from forcelab.scenarios import catalog


def identify(name: str, overrides: dict | None = None, periods: int = 3,
             period: float = 8.0, iterations: int = 10, cutoff: float = 5.0,
             torque_noise_std: float = 0.02, seed: int = 0, plant: str = "model") -> Identified:
    """Identify scenario ``name``'s arm on its ``plant`` (see the module); ``periods`` ≥ 2."""
    entry = catalog.get(name)
    setup = entry.setup(entry.configure(overrides or {}), plant)
    return identify_arm(setup.plant, told_robot(setup.controller), setup.sensors, setup.q0,
                        periods=periods, period=period, iterations=iterations,
                        cutoff=cutoff, torque_noise_std=torque_noise_std, seed=seed,
                        label=name)


def write(found: Identified, out_dir) -> list[Path]:
    """``identified.json`` and ``torques.png`` in ``out_dir``; their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    record_ = record_of(found)
    js = out / "identified.json"
    atomic_write_text(js, json.dumps(record_, indent=2) + "\n")
    return [js, _plot(found, out / "torques.png")]


def _plot(found: Identified, path: Path) -> Path:
    from forcelab.sim.plot import new_figure

    t, tau, pred, told = found.validation
    n = tau.shape[1]
    fig, axes = new_figure(n, 1, figsize=(8, 1.6 * n + 1), sharex=True, squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        ax.plot(t, tau[:, j], ".", ms=2, color="0.4", label="measured")
        ax.plot(t, pred[:, j], ".", ms=2, color="C0", label="identified")
        ax.plot(t, told[:, j], ".", ms=2, color="C3", label="told", alpha=0.6)
        ax.set_ylabel(f"τ{j + 1} [N m]")
    axes[0, 0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("t [s] (the validation period)")
    fig.suptitle(f"{found.label}: torques of the validation period (RMS error identified "
                 f"{found.rms_identified:.3g}, told {found.rms_told:.3g} N m)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
