"""Regenerate the regression golden: every scenario, 2 s of simulated time, seed 0.

    python tests/golden/make_golden.py                    # rewrite metrics, tolerances, provenance
    python tests/golden/make_golden.py --check            # compare only (what the test does)
    python tests/golden/make_golden.py --add              # record new scenarios, keep the others
    python tests/golden/make_golden.py --tolerances-only  # re-measure tolerances, keep the metrics
    python tests/golden/make_golden.py --report           # the measured sensitivity, summarised

Options: ``--select baseline/,huang/subject-1`` (name prefixes; the others' entries are kept),
``--variants q0+,q0-`` (a subset of the perturbations: q0+, q0-, Haswell, ...), ``--jobs 2``
(concurrent processes).

The golden pins ``metrics.summary`` of each scenario's true signals, plus the final joint
state and contact force (a cheap, sharper fingerprint), in ``metrics.json``. Each number is
compared within its own tolerance, in ``tolerances.json``: the scenario is rerun under small
perturbations that should not matter (the initial joint angles moved by ±1e-12, and each other
OpenBLAS kernel forced with ``OPENBLAS_CORETYPE``), and the tolerance is :data:`MULTIPLE`
times the largest move, never below the floors (:data:`RTOL_FLOOR` relative,
:data:`ATOL_FLOOR` absolute). The tick count and where a run diverged stay exact.
``provenance.json`` records the machine, the kernels and the method. A refactor or an
optimisation stays within the tolerances; an intended change of numbers reruns this script,
and the commit says why.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).parent
GOLDEN = HERE / "metrics.json"
TOLERANCES = HERE / "tolerances.json"
PROVENANCE = HERE / "provenance.json"
DURATION = 2.0
SEED = 0
#: The tolerance is this multiple of the largest move under the perturbations ...
MULTIPLE = 10.0
#: ... and never below this share of the value ...
RTOL_FLOOR = 1e-9
#: ... nor below this absolute floor, by quantity (rad, rad/s, N, s; summary: its own units).
ATOL_FLOOR = {"summary": 1e-12, "q_final": 1e-12, "v_final": 1e-12, "f_contact_final": 1e-10,
              "diverged_at": 1e-9}
#: The initial joint angles move by ``±Q0_PERTURBATION · max(|q0|, 1 rad)`` (v0 too, if set);
#: both signs, since a start exactly on a contact surface moves one way only.
Q0_PERTURBATION = 1e-12
#: The OpenBLAS kernels forced in turn (the one this machine picks is the golden's own).
KERNELS = ("SkylakeX", "Haswell", "Sandybridge")


# ------------------------------------------------------------------ fingerprints
def _fingerprint(run) -> dict:
    """The golden entry of the run ``run()`` returns (a diverged run records where it stopped)."""
    import forcelab
    import forcelab.metrics

    try:
        res, diverged = run(), None
    except forcelab.SimulationDiverged as exc:
        res, diverged = exc.result, exc.t
    return {"summary": forcelab.metrics.summary(res), "diverged_at": diverged,
            "ticks": len(res), "q_final": res.q[-1].tolist(),
            "v_final": res.v[-1].tolist(), "f_contact_final": res.f_contact[-1].tolist()}


def fingerprint(name: str) -> dict:
    """The golden entry of one scenario, run as ``forcelab.run`` runs it."""
    import forcelab

    return _fingerprint(lambda: forcelab.run(name, {"sim.duration": DURATION}, seed=SEED))


def perturbed_fingerprint(name: str, size: float = Q0_PERTURBATION) -> dict:
    """The golden entry with the initial state moved by ``size`` (relative, at least 1 rad).

    The scenario's :class:`~forcelab.scenario.Setup` is built as ``forcelab.run`` builds it,
    then its ``q0`` (and ``v0`` where the scenario sets one) moved before it is simulated.
    """
    import numpy as np

    import forcelab.scenarios

    setup = forcelab.scenarios.build(name, {"sim.duration": DURATION})
    if setup.q0 is None:
        raise ValueError(f"{name}: the setup has no q0 to perturb")
    for attr in ("q0", "v0"):
        x = getattr(setup, attr)
        if x is not None:
            x = np.asarray(x, dtype=float)
            setattr(setup, attr, x + size * np.maximum(np.abs(x), 1.0))
    return _fingerprint(lambda: setup.simulate(SEED))


def compute(names=None, verbose: bool = False, perturb: float = 0.0) -> dict:
    """``{name: fingerprint}`` of ``names`` (default: every scenario), in this process, with
    the initial state moved by ``perturb`` (0: as ``forcelab.run`` runs it)."""
    import forcelab.scenarios

    out = {}
    for name in names or forcelab.scenarios.names():
        t0 = time.perf_counter()
        out[name] = perturbed_fingerprint(name, perturb) if perturb else fingerprint(name)
        if verbose:
            print(f"{name}: {time.perf_counter() - t0:.2f} s", file=sys.stderr)
    return out


# ------------------------------------------------------------------ comparison
def leaves(entry, path: str = "") -> dict:
    """``{"summary.rms_force": x, "q_final.0": x, ...}``: every float of a golden entry."""
    if isinstance(entry, dict):
        return {k: v for key in entry for k, v in leaves(entry[key], f"{path}{key}.").items()}
    if isinstance(entry, list):
        return {k: v for i, x in enumerate(entry) for k, v in leaves(x, f"{path}{i}.").items()}
    return {path[:-1]: float(entry)} if isinstance(entry, float) else {}


def floor(key: str, value: float) -> float:
    """The smallest tolerance of the number ``key`` whose golden value is ``value``."""
    atol = ATOL_FLOOR[key.split(".")[0]]
    return max(atol, RTOL_FLOOR * abs(value)) if math.isfinite(value) else atol


def differences(expected, actual, tol: dict | None = None, path: str = "") -> list[str]:
    """Human-readable mismatches: a float beyond its tolerance ``tol[key]`` (absolute; where
    ``tol`` has none, its :func:`floor`), anything else (ticks, None, lengths) not equal."""
    tol = {} if tol is None else tol
    if isinstance(expected, dict) and isinstance(actual, dict):
        out = [f"{path}{k}: missing" for k in expected if k not in actual]
        out += [f"{path}{k}: unexpected" for k in actual if k not in expected]
        for k in expected.keys() & actual.keys():
            out += differences(expected[k], actual[k], tol, f"{path}{k}.")
        return out
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{path[:-1]}: length {len(actual)} != {len(expected)}"]
        return [d for i, (e, a) in enumerate(zip(expected, actual))
                for d in differences(e, a, tol, f"{path}{i}.")]
    if isinstance(expected, float) or isinstance(actual, float):
        key = path[:-1]
        if expected is None or actual is None:
            return [f"{key}: {actual!r} != {expected!r}"]
        e, a = float(expected), float(actual)
        if math.isnan(e) and math.isnan(a):
            return []
        t = tol.get(key, {}).get("tol") or floor(key, e)
        if not abs(a - e) <= t:
            return [f"{key}: {a!r} != {e!r} (|diff| {abs(a - e):.2e} > tolerance {t:.2e})"]
        return []
    return [] if expected == actual else [f"{path[:-1]}: {actual!r} != {expected!r}"]


# ------------------------------------------------------------------ measurement
def variants(default_kernel: str) -> dict:
    """``{label: (environment overrides, q0 perturbation)}``: the golden's own run, then each
    perturbation (the initial state both ways; every kernel but the one this machine picks)."""
    out = {"golden": ({}, 0.0), "q0+": ({}, Q0_PERTURBATION), "q0-": ({}, -Q0_PERTURBATION)}
    out |= {k: ({"OPENBLAS_CORETYPE": k}, 0.0) for k in KERNELS
            if k.lower() != default_kernel.lower() and runnable(k)}
    return out


def runnable(coretype: str) -> bool:
    """Whether this CPU can run OpenBLAS's ``coretype`` kernel: SkylakeX needs AVX-512, and
    forcing it on a CPU without it kills the process (SIGILL), so such a kernel is left out
    (with a line on stderr) rather than failing the whole measurement."""
    probe = "import numpy as np; a = np.ones((64, 64)); print(float((a @ a).sum()))"
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          env={**os.environ, "OPENBLAS_CORETYPE": coretype}, check=False)
    if proc.returncode != 0:
        print(f"kernel {coretype} left out: this CPU cannot run it (exit {proc.returncode})",
              file=sys.stderr)
    return proc.returncode == 0


def kernel(prov: dict | None = None) -> str:
    """The BLAS kernel a provenance record names (default: the one this process runs on)."""
    import forcelab.provenance

    prov = forcelab.provenance.provenance() if prov is None else prov
    return next((b["kernel"] for b in prov.get("blas", []) if b.get("kernel")), "unknown")


def _worker(label: str, env: dict, perturb: float, names: list[str]) -> dict:
    """Fingerprint ``names`` in a fresh process (a kernel is chosen when OpenBLAS loads)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", str(out),
               repr(perturb), *names]
        proc = subprocess.run(cmd, env={**os.environ, **env}, capture_output=True, text=True,
                              check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"{label} worker exited with {proc.returncode}:\n"
                               f"{proc.stderr[-2000:]}")
        return json.loads(out.read_text())


def worker_main(out: str, perturb: float, names: list[str]) -> int:
    """``--worker OUT PERTURBATION NAME...``: fingerprints and provenance written to OUT; a
    scenario that fails is recorded with its error (a kernel may break it)."""
    import forcelab.provenance

    fps = {}
    for name in names:
        try:
            fps[name] = compute([name], perturb=perturb)[name]
        except Exception as exc:               # noqa: BLE001 - recorded, judged by the caller
            fps[name] = {"error": f"{type(exc).__name__}: {(str(exc).splitlines() or [''])[0]}"}
    Path(out).write_text(json.dumps({"provenance": forcelab.provenance.provenance(),
                                     "q0_perturbation": perturb, "fingerprints": fps}))
    return 0


def measure(names: list[str], labels: list[str] | None, jobs: int) -> tuple[dict, dict]:
    """Every variant's fingerprints ``{label: {name: entry}}`` and provenance ``{label: prov}``,
    ``jobs`` processes at a time, each variant split into ``2 jobs`` chunks (load balance)."""
    todo = {k: v for k, v in variants(kernel()).items()
            if k == "golden" or labels is None or k in labels}
    chunks = [names[i::2 * jobs] for i in range(2 * jobs) if names[i::2 * jobs]]
    tasks = [(label, env, perturb, chunk) for label, (env, perturb) in todo.items()
             for chunk in chunks]
    runs: dict = {label: {} for label in todo}
    provs: dict = {}
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        for (label, *_), res in zip(tasks, pool.map(lambda t: _worker(*t), tasks)):
            runs[label].update(res["fingerprints"])
            provs[label] = {**res["provenance"], "q0_perturbation": res["q0_perturbation"]}
            print(f"{label}: {len(runs[label])}/{len(names)}", file=sys.stderr)
    for label, (env, _) in todo.items():       # OpenBLAS ignores a kernel name it lacks
        want, got = env.get("OPENBLAS_CORETYPE"), kernel(provs[label])
        if want and got.lower() != want.lower():
            raise RuntimeError(f"OPENBLAS_CORETYPE={want} ran on the {got} kernel")
    return runs, provs


def portability(runs: dict) -> list[str]:
    """What no tolerance can cover: a variant that failed, or ticks / divergence / lengths
    that differ from the golden's run."""
    out = []
    for label, fps in runs.items():
        for name, fp in fps.items():
            golden = runs["golden"][name]
            if "error" in fp:
                out.append(f"{name} [{label}]: {fp['error']}")
            elif label != "golden":
                far = {k: {"tol": math.inf} for k in leaves(golden)}
                out += [f"{name} [{label}]: {d}" for d in differences(golden, fp, far)]
    return out


def tolerances(runs: dict) -> dict:
    """``{name: {key: {"tol": t, label: |move|, ...}}}`` from the variants' moves."""
    out = {}
    for name, golden in runs["golden"].items():
        ref = leaves(golden)
        moved = {label: leaves(fps[name]) for label, fps in runs.items() if label != "golden"}
        out[name] = {}
        for key, e in ref.items():
            spread = {label: _move(e, m[key]) for label, m in moved.items()}
            tol = max(MULTIPLE * max(spread.values(), default=0.0), floor(key, e))
            out[name][key] = {"tol": _round_up(tol), **{k: _3g(s) for k, s in spread.items()}}
    return out


def _move(e: float, a: float) -> float:
    return 0.0 if (math.isnan(e) and math.isnan(a)) else abs(a - e)


def _3g(x: float) -> float:
    return float(f"{x:.3g}")


def _round_up(x: float) -> float:
    """``x > 0`` to 3 significant digits, upwards (a tolerance never below its rule)."""
    if not (x > 0 and math.isfinite(x)):
        return x
    scale = 10.0 ** (math.floor(math.log10(x)) - 2)
    return _3g(math.ceil(x / scale * (1 - 1e-12)) * scale)


# ------------------------------------------------------------------ files
def write_tolerances(tol: dict) -> None:
    """One line per number: ``"key": {"tol": t, "q0": ..., "Haswell": ...}``."""
    lines = []
    for name in sorted(tol):
        body = ",\n".join(f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in tol[name].items())
        lines.append(f" {json.dumps(name)}: {{\n{body}\n }}")
    TOLERANCES.write_text("{\n" + ",\n".join(lines) + "\n}\n")


def _stable(prov: dict) -> dict:
    """A provenance record with its BLAS libraries in a fixed order (threadpoolctl's varies)."""
    return {**prov, "blas": sorted(prov.get("blas", []), key=lambda b: str(b.get("file")))}


def provenance_record(provs: dict, names: list[str], seconds: float, jobs: int) -> dict:
    """Where and how the tolerances were measured."""
    provs = {label: _stable(p) for label, p in provs.items()}
    return {
        "measured": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "method": {"duration_s": DURATION, "seed": SEED, "multiple": MULTIPLE,
                   "rtol_floor": RTOL_FLOOR, "atol_floor": ATOL_FLOOR,
                   "q0_perturbation": Q0_PERTURBATION, "kernels": list(KERNELS),
                   "rule": "tol = max(multiple * max |variant - golden|, rtol_floor * |golden|,"
                           " atol_floor[quantity]); ticks and diverged-or-not exact",
                   "q0": "q0 ± q0_perturbation * max(|q0|, 1 rad) (v0 likewise where set)"},
        "golden": {k: v for k, v in provs["golden"].items() if k != "q0_perturbation"},
        "variants": {label: {"openblas_coretype": p.get("openblas_coretype"),
                             "blas": p.get("blas"), "q0_perturbation": p["q0_perturbation"]}
                     for label, p in provs.items() if label != "golden"},
        "scenarios": len(names), "jobs": jobs, "seconds": round(seconds, 1)}


def partial(record: dict, names: list[str]) -> dict:
    """The stored provenance with a measurement of only ``names`` appended to its ``partial``
    list (the full measurement's record stays)."""
    out = _load(PROVENANCE) or record
    out.setdefault("partial", []).append(
        {"measured": record["measured"], "scenarios": names, "seconds": record["seconds"],
         "commit": record["golden"]["commit"],
         "kernels": {label: kernel(p) for label, p in [("golden", record["golden"]),
                                                       *record["variants"].items()]}})
    return out


def _load(path: Path) -> dict:
    return json.loads(path.read_text()) if path.exists() else {}


def _dump(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")


# ------------------------------------------------------------------ report
def sensitivity(entry: dict, tol: dict, labels) -> dict:
    """``{key: relative move}`` under the variants ``labels``: each move over its quantity's
    scale (a vector's largest component, so a near-zero component does not blow it up)."""
    ref = leaves(entry)
    scale = {}
    for key, x in ref.items():
        q = key.rsplit(".", 1)[0] if key.split(".")[0] != "summary" else key
        scale[q] = max(scale.get(q, 0.0), abs(x) if math.isfinite(x) else 0.0)
    out = {}
    for key, t in tol.items():
        q = key.rsplit(".", 1)[0] if key.split(".")[0] != "summary" else key
        moves = [t[k] for k in labels if k in t]
        if scale[q] > 0 and moves:
            out[key] = max(moves) / scale[q]
    return out


def report() -> str:
    """Per scenario class, the largest and the median of the scenarios' largest relative
    move, under the initial-state and under the kernel perturbations; the most sensitive."""
    golden, tol = _load(GOLDEN), _load(TOLERANCES)
    sources = {"initial state": ("q0+", "q0-"), "kernel": KERNELS}
    lines = []
    for title, labels in sources.items():
        per = {}
        for name, entry in tol.items():
            rel = sensitivity(golden[name], entry, labels)
            per[name] = max(((v, k) for k, v in rel.items()), default=(0.0, "-"))
        lines.append(f"{title}: class: largest (scenario, number), median")
        for cls in sorted({n.split("/")[0] for n in per}):
            mine = sorted((v, n) for n, v in per.items() if n.split("/")[0] == cls)
            (top, key), name = mine[-1]
            lines.append(f"  {cls}: {top:.1e} ({name}, {key}), {mine[len(mine) // 2][0][0]:.1e}")
        worst = sorted(per.items(), key=lambda x: -x[1][0])[:8]
        lines.append("  most sensitive: " + ", ".join(f"{n} {v:.1e}" for n, (v, _) in worst))
    return "\n".join(lines)


# ------------------------------------------------------------------ main
def _option(argv: list[str], flag: str) -> str | None:
    return argv[argv.index(flag) + 1] if flag in argv else None


def _selected(argv: list[str], names: list[str]) -> list[str]:
    prefixes = (_option(argv, "--select") or "").split(",")
    return [n for n in names if any(n.startswith(p) for p in prefixes)]


def regenerate(names: list[str], argv: list[str], keep_metrics: bool) -> int:
    """Measure ``names`` under every variant; write the tolerances and the provenance, and
    the metrics unless ``keep_metrics`` (then the stored ones must be within the new
    tolerances)."""
    jobs = int(_option(argv, "--jobs") or 2)
    labels = _option(argv, "--variants")
    t0 = time.perf_counter()
    runs, provs = measure(names, labels.split(",") if labels else None, jobs)
    seconds = time.perf_counter() - t0
    broken = portability(runs)
    if broken:
        print("not portable (no tolerance covers this):\n" + "\n".join(broken))
        return 1
    golden, tol = _load(GOLDEN), _load(TOLERANCES)
    new_tol = tolerances(runs)
    if keep_metrics:
        diffs = [f"{n}: {d}" for n in names
                 for d in differences(golden.get(n), runs["golden"][n], new_tol[n])]
        same = sum(golden.get(n) == runs["golden"][n] for n in names)
        print(f"metrics.json: {same}/{len(names)} entries bitwise the same")
        if diffs:
            print("metrics.json differs beyond the new tolerances:\n" + "\n".join(diffs))
            return 1
    else:
        golden.update(runs["golden"])
        _dump(GOLDEN, golden)
    tol.update(new_tol)
    write_tolerances(tol)
    record = provenance_record(provs, names, seconds, jobs)
    _dump(PROVENANCE, record if len(names) == len(tol) else partial(record, names))
    print(f"measured {len(names)} scenarios x {len(runs)} runs in {seconds:.0f} s "
          f"({jobs} jobs); wrote {'' if keep_metrics else 'metrics, '}tolerances, provenance")
    return 0


#: The options :func:`main` takes (``--select``, ``--variants``, ``--jobs`` take a value).
OPTIONS = ("--check", "--add", "--tolerances-only", "--report", "--select", "--variants",
           "--jobs")


def _refuse_unknown(argv) -> str | None:
    """The first argument that is neither an option nor an option's value, if any."""
    takes_value = {"--select", "--variants", "--jobs"}
    for i, a in enumerate(argv):
        if a.startswith("--") and a not in OPTIONS:
            return a
        if a in takes_value and (i + 1 == len(argv) or argv[i + 1].startswith("--")):
            return f"{a} (needs a value)"
        if not a.startswith("--") and (i == 0 or argv[i - 1] not in takes_value):
            return a
    return None


def main(argv) -> int:
    if argv[:1] == ["--worker"]:
        return worker_main(argv[1], float(argv[2]), argv[3:])
    if "--help" in argv or "-h" in argv:
        print(__doc__)
        return 0
    bad = _refuse_unknown(argv)
    if bad is not None:
        print(f"make_golden.py: unknown argument {bad!r}; options: {', '.join(OPTIONS)} "
              "(--help)", file=sys.stderr)
        return 2
    if "--report" in argv:
        print(report())
        return 0
    import forcelab.scenarios

    names = forcelab.scenarios.names()
    if "--check" in argv:
        actual = compute(_selected(argv, names), verbose=True)
        golden, tol = _load(GOLDEN), _load(TOLERANCES)
        diffs = [f"{n}: {d}" for n in actual
                 for d in differences(golden.get(n), actual[n], tol.get(n))]
        print("\n".join(diffs) or "golden unchanged")
        return 1 if diffs else 0
    if "--add" in argv:
        new = [n for n in names if n not in _load(GOLDEN)]
        if not new:
            print("no new scenarios")
            return 0
        return regenerate(new, argv, keep_metrics=False)
    return regenerate(_selected(argv, names), argv, "--tolerances-only" in argv)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
