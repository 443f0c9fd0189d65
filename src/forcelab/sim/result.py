"""The result of one simulation: standard signals, diagnostics and metadata."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from forcelab.files import atomic_write_all, jsonable, load_npz, npz_writer, text_writer

STANDARD = ("t", "q", "v", "tau", "tau_joint", "x", "x_des", "f_contact", "f_des", "f_est",
            "q_des")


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
        ``diag/<name>`` (T,) controller-specific signals.
    meta : dict
        Scenario name, configuration, seed, wall-clock time, notes.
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

    # ----------------------------------------------------------------- I/O
    def columns(self) -> dict[str, np.ndarray]:
        """Flat 1-D columns ``q_0, q_1, ..., diag_name`` for CSV and MATLAB."""
        cols = {}
        for key, arr in self.signals.items():
            base = key.replace("/", "_")
            if arr.ndim == 1:
                cols[base] = arr
            else:
                for j in range(arr.shape[1]):
                    cols[f"{base}_{j}"] = arr[:, j]
        return cols

    def save(self, directory) -> Path:
        """Write ``result.csv``, ``result.mat``, ``meta.json`` and ``result.npz``.

        All four are written to temporary names first and renamed only once all are complete
        (:func:`forcelab.files.atomic_write_all`), so a crash or error never leaves half a
        file, and an error in a writer leaves an earlier result untouched. ``result.npz`` is
        renamed last: in a new folder its presence means a complete save.
        """
        from scipy.io import savemat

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
                {"signals_" + k.replace("/", "_"): v for k, v in self.signals.items()
                 if v.ndim > 1}, do_compression=True)),
            (out / "meta.json", text_writer(json.dumps(self.meta, indent=2,
                                                       default=jsonable))),
            (out / "result.npz", npz_writer({k.replace("/", "__"): v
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
        signals = {k.replace("__", "/"): v for k, v in load_npz(npz, required=("t",)).items()}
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
