"""Regenerate the regression golden: every scenario, 2 s of simulated time, seed 0.

    python tests/golden/make_golden.py            # rewrite tests/golden/metrics.json
    python tests/golden/make_golden.py --check    # compare only (what the test does)
    python tests/golden/make_golden.py --add      # record new scenarios, keep the others

The golden pins ``metrics.summary`` of each scenario's true signals, plus the final joint
state and contact force (a cheap, sharper fingerprint). A refactor or an optimisation keeps
it unchanged; an intended change of numbers reruns this script, and the commit says why.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

GOLDEN = Path(__file__).with_name("metrics.json")
DURATION = 2.0
SEED = 0
RTOL = 1e-9
ATOL = 1e-12


def fingerprint(name: str) -> dict:
    """The golden entry of one scenario (a diverged run records where it stopped)."""
    import forcelab
    import forcelab.metrics

    try:
        res, diverged = forcelab.run(name, {"sim.duration": DURATION}, seed=SEED), None
    except forcelab.SimulationDiverged as exc:
        res, diverged = exc.result, exc.t
    return {"summary": forcelab.metrics.summary(res), "diverged_at": diverged,
            "ticks": len(res), "q_final": res.q[-1].tolist(),
            "v_final": res.v[-1].tolist(), "f_contact_final": res.f_contact[-1].tolist()}


def compute(names=None, verbose: bool = False) -> dict:
    import forcelab.scenarios

    out = {}
    for name in names or forcelab.scenarios.names():
        t0 = time.perf_counter()
        out[name] = fingerprint(name)
        if verbose:
            print(f"{name}: {time.perf_counter() - t0:.2f} s", file=sys.stderr)
    return out


def differences(expected, actual, path: str = "") -> list[str]:
    """Human-readable mismatches beyond ``RTOL`` (relative) / ``ATOL`` (absolute)."""
    if isinstance(expected, dict) and isinstance(actual, dict):
        out = [f"{path}{k}: missing" for k in expected if k not in actual]
        out += [f"{path}{k}: unexpected" for k in actual if k not in expected]
        for k in expected.keys() & actual.keys():
            out += differences(expected[k], actual[k], f"{path}{k}.")
        return out
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{path[:-1]}: length {len(actual)} != {len(expected)}"]
        return [d for i, (e, a) in enumerate(zip(expected, actual))
                for d in differences(e, a, f"{path}{i}.")]
    if isinstance(expected, float) or isinstance(actual, float):
        if expected is None or actual is None:
            return [f"{path[:-1]}: {actual!r} != {expected!r}"]
        e, a = float(expected), float(actual)
        if math.isnan(e) and math.isnan(a):
            return []
        if not abs(a - e) <= ATOL + RTOL * abs(e):
            return [f"{path[:-1]}: {a!r} != {e!r} (rel {abs(a - e) / max(abs(e), 1e-300):.2e})"]
        return []
    return [] if expected == actual else [f"{path[:-1]}: {actual!r} != {expected!r}"]


def main(argv) -> int:
    if "--add" in argv:
        import forcelab.scenarios

        golden = json.loads(GOLDEN.read_text())
        new = [n for n in forcelab.scenarios.names() if n not in golden]
        golden.update(compute(new, verbose=True))
        GOLDEN.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
        print(f"added {len(new)} scenarios to {GOLDEN}")
        return 0
    actual = compute(verbose=True)
    if "--check" in argv:
        diffs = differences(json.loads(GOLDEN.read_text()), actual)
        print("\n".join(diffs) or "golden unchanged")
        return 1 if diffs else 0
    GOLDEN.write_text(json.dumps(actual, indent=1, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN} ({len(actual)} scenarios)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
