"""The result of one simulation: standard signals, diagnostics and metadata."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from forcelab.files import atomic_write_all, jsonable, load_npz, npz_writer, text_writer
from forcelab.provenance import provenance

STANDARD = ("t", "q", "v", "tau", "tau_joint", "x", "x_des", "f_contact", "f_des", "f_est",
            "q_des")
#: Namespaced signals, ``<namespace>/<name>`` in memory and ``<namespace>_<name>`` in every
#: file (NPZ, CSV, MAT): a MATLAB identifier, and one spelling everywhere.
NAMESPACES = ("diag", "stale", "limit")


def file_key(key: str) -> str:
    """The name signal ``key`` has in a file: ``diag/<name>`` → ``diag_<name>``.

    ``ValueError`` for a name that would not read back as itself (a '/' outside a namespace,
    a plain name that looks namespaced, a namespaced name starting with '_', which the old
    spelling ``diag__<name>`` claims), before anything is written.
    """
    ns, sep, name = key.partition("/")
    if not sep:
        if signal_key(key) != key:
            raise ValueError(f"signal {key!r} would be read back as {signal_key(key)!r}; "
                             f"name it {signal_key(key)!r}")
        return key
    if ns not in NAMESPACES or not name or name.startswith("_"):
        raise ValueError(f"signal {key!r}: a '/' is allowed only after a namespace "
                         f"{list(NAMESPACES)}, followed by a name not starting with '_', "
                         "as in 'diag/<name>'")
    return f"{ns}_{name}"


def signal_key(name: str) -> str:
    """The in-memory name of a file's signal ``name``: ``diag_<name>`` → ``diag/<name>``; the
    old NPZ spelling ``diag__<name>`` is read too."""
    for ns in NAMESPACES:
        for sep in (f"{ns}__", f"{ns}_"):
            if name.startswith(sep) and len(name) > len(sep):
                return f"{ns}/{name[len(sep):]}"
    return name


@dataclass
class SimResult:
    """Signals logged at the control rate, one row per control tick.

    Attributes
    ----------
    signals : dict[str, ndarray]
        ``t`` (T,) [s]; ``q, v`` (T, nq) [rad, rad/s]; ``tau`` (T, nq) [N m] (the command);
        ``tau_joint`` (T, nq) [N m] the *true* torque transmitted to the links (after the
        transmission and friction, as a joint-torque sensor would read it);
        ``x, x_des`` (T, k) task frame [m]; ``f_contact`` (T, m) the *true* force the robot
        exerts on the environment [N]; ``f_des`` and ``f_est`` (T, m) [N] (NaN where absent);
        ``diag/<name>`` (T,) controller-specific signals (:meth:`diag`); under faults
        ``stale/<channel>`` (T,), 1 where the driver held the sample.
    meta : dict
        Scenario name, configuration, seed, wall-clock time, notes; ``motion_axes`` and
        ``force_axes`` where a scenario declares them (else inferred from the reference:
        :func:`forcelab.metrics.axes`); ``warnings``, the loop's checks' messages
        (:mod:`forcelab.sim.checks`); ``provenance`` once saved (:meth:`save`).

    Notes
    -----
    Files spell a namespaced signal with ``_`` for ``/``: ``diag/<name>`` is ``diag_<name>``
    and ``stale/<channel>`` is ``stale_<channel>`` in ``result.npz``, in ``result.csv``'s
    header and in ``result.mat`` (a MATLAB identifier); a matrix signal is ``<key>_<j>``
    per column in CSV and MAT, plus the whole matrix as ``signals_<key>`` in MAT.
    :meth:`load` maps the names back, and reads the older NPZ spelling ``diag__<name>``.
    """

    signals: dict
    meta: dict = field(default_factory=dict)

    def __getattr__(self, name):
        sig = self.__dict__.get("signals", {})
        if name in sig:
            return sig[name]
        raise AttributeError(f"SimResult has no signal {name!r}; signals: {sorted(sig)}")

    def __getitem__(self, name) -> np.ndarray:
        if name not in self.signals:
            raise KeyError(f"no signal {name!r}; signals: {sorted(self.signals)}")
        return self.signals[name]

    def diag(self, name: str) -> np.ndarray:
        """A controller diagnostic signal ``diag/<name>``."""
        return self[f"diag/{name}"]

    @property
    def diag_names(self) -> list[str]:
        return [k[5:] for k in self.signals if k.startswith("diag/")]

    @property
    def duration(self) -> float:
        t = self.signals["t"]
        return float(t[-1] - t[0]) if t.size > 1 else 0.0

    def __len__(self) -> int:
        return int(self.signals["t"].shape[0])

    def truncated(self, n: int) -> "SimResult":
        """The first ``n`` rows (used for the partial result of a diverged run)."""
        return SimResult({k: v[:n] for k, v in self.signals.items()}, dict(self.meta))

    def until(self, t_end: float) -> "SimResult":
        """The rows with ``t ≤ t_end`` [s] (the same run, shorter)."""
        return self.truncated(int(np.searchsorted(self.signals["t"], t_end, side="right")))

    def plot(self, path=None, title: str | None = None):
        """The standard run figure (:func:`forcelab.sim.plot.run_figure`): positions on the
        motion axes, forces (true, desired, estimated) on the force axes, their errors, the
        joint torques, and the orientation drift when the run logs ``quat``. Written to
        ``path`` if given; returns the :class:`~matplotlib.figure.Figure`."""
        from forcelab.sim.plot import run_figure

        fig = run_figure(self, title)
        if path is not None:
            fig.savefig(Path(path), dpi=110)
        return fig

    # ----------------------------------------------------------------- I/O
    def columns(self) -> dict[str, np.ndarray]:
        """Flat 1-D columns ``q_0, q_1, ..., diag_<name>`` for CSV and MATLAB."""
        cols = {}
        for key, arr in self.signals.items():
            base = file_key(key)
            if arr.ndim == 1:
                cols[base] = arr
            else:
                for j in range(arr.shape[1]):
                    cols[f"{base}_{j}"] = arr[:, j]
        return cols

    def save(self, directory) -> Path:
        """Write ``result.csv``, ``result.mat``, ``meta.json`` and ``result.npz`` (signal names
        as in the class notes: ``diag_<name>`` in every file).

        All four are written to temporary names first and renamed only once all are complete
        (:func:`forcelab.files.atomic_write_all`), so a crash or error never leaves half a
        file, and an error in a writer leaves an earlier result untouched. ``result.npz`` is
        renamed last: in a new folder its presence means a complete save.

        ``meta["provenance"]`` records where the result was made
        (:func:`forcelab.provenance.provenance`: versions, CPU, BLAS kernel); a result that
        already has one (loaded from a file) keeps it, so a copy still names its origin.
        """
        from scipy.io import savemat

        self.meta.setdefault("provenance", provenance())
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        cols = self.columns()
        names = list(cols)
        atomic_write_all([
            (out / "result.csv", lambda fh: np.savetxt(
                fh, np.column_stack([cols[n] for n in names]), delimiter=",",
                header=",".join(names), comments="", fmt="%.10g")),
            (out / "result.mat", lambda fh: savemat(
                fh, {n: cols[n] for n in names} |
                {"signals_" + file_key(k): v for k, v in self.signals.items()
                 if v.ndim > 1}, do_compression=True)),
            (out / "meta.json", text_writer(json.dumps(self.meta, indent=2,
                                                       default=jsonable))),
            (out / "result.npz", npz_writer({file_key(k): v
                                             for k, v in self.signals.items()})),
        ])
        return out

    @classmethod
    def load(cls, directory) -> "SimResult":
        """Read a result written by :meth:`save` (from its NPZ and JSON files).

        Raises ``ValueError`` naming the file for a missing, truncated or foreign file: one
        that is not an NPZ archive, holds pickled data, lacks the time base ``t``, has signals
        of another length than ``t``, or a ``meta.json`` that is not a JSON object.
        """
        d = Path(directory)
        npz = d / "result.npz"
        if not npz.is_file():
            raise ValueError(f"no saved result in {d} (expected result.npz)")
        signals = {signal_key(k): v for k, v in load_npz(npz, required=("t",)).items()}
        n = signals["t"].shape[0] if signals["t"].ndim == 1 else None
        bad = sorted(k for k, v in signals.items() if v.ndim == 0 or v.shape[0] != n)
        if n is None or bad:
            raise ValueError(f"{npz}: not a forcelab result (signals {bad or ['t']} do not "
                             "have one row per entry of the 1-D time base t)")
        meta = {}
        if (d / "meta.json").is_file():
            try:
                meta = json.loads((d / "meta.json").read_text(encoding="utf-8"))
            except (ValueError, UnicodeDecodeError) as exc:
                raise ValueError(f"{d / 'meta.json'}: not valid JSON ({exc})") from exc
            if not isinstance(meta, dict):
                raise ValueError(f"{d / 'meta.json'}: expected a JSON object, "
                                 f"got {type(meta).__name__}")
        return cls(signals, meta)
