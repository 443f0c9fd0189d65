"""The real-arms reproduce group (Panda, UR5, FR3): every press scenario on one plant, 20 s,
its success measures (force held, orientation drift, joint margins, null-space rest) and
figures. The claims stay the Panda's and the UR5's (``PRESS``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from forcelab import robots
from forcelab.report.claims import Claim, at_most, write_claims
from forcelab.report.conditions import Key, RunCache, write_conditions
from forcelab.report.figures import draw_bound, method_colour, new_figure, save_figure
from forcelab.report.identification import HEADER as ID_HEADER, Entry, identification_row
from forcelab.report.tables import markdown_table, write_table
from forcelab.scenario import Group
from forcelab.sim.simulate import SimulationDiverged
from forcelab.studies.arms.scenarios import SCENARIOS
from forcelab.tasks.press import ARMS, press_metrics

DURATION = 20.0
HEADER = ["scenario", "plant", "force held, last 1 s [N]", "worst force error [%]",
          "orientation drift over 20 s [deg]", "smallest joint margin [rad] (joint)",
          "null-space speed, last 1 s [rad/s]", "RMS slide error [m]", "wall [s]",
          "predicted margin [dB] (docs/stability.md)"]


def _metric(name: str):
    """One of :func:`press_metrics`'s measures of a run, on the run's own (true) arm."""
    return lambda r, cfg: press_metrics(r, robots.get(r.meta["arm"]))[name]


#: Headline runs for the three-condition table (10 s, the scenarios' default).
KEYS = tuple(Key(name, {"worst force error, last 1 s": (_metric("force_error_pct"), "%",
                                                        "≤ 10 % (our target)"),
                        "orientation drift": (_metric("orientation_drift_deg"), "deg",
                                              "≤ 2° (our target)")})
             for name in ("panda-press/impedance", "panda-press/parallel", "ur5-press/osc"))


#: The identification table's rows (``docs/identification.md``): the realistic condition,
#: and the exact model beside it (the realistic twin with the model's errors removed).
EXACT_MODEL = {"nominal.mass_scale": 1.0, "nominal.mass_spread": 0.0, "nominal.com_offset": 0.0}
IDENTIFIED = tuple(f"{arm}-press/{c}-realistic" for arm in ARMS for c in ("impedance", "osc"))

DOC = "docs/real-arms.md"
PRESS = ("panda-press/impedance", "panda-press/parallel", "ur5-press/osc")


def _per_run(name: str):
    return lambda results: {r.meta["scenario"].split("-realistic")[0]: _metric(name)(r, None)
                            for r in results}


#: forcelab's own targets for the real arms (not a paper's): judged like the papers' claims.
CLAIMS = (
    Claim("arms-force", "Panda and UR5 hold 10 N on the table while sliding (forcelab target: "
          "worst force error over the last 1 s within 10 %)", "≤ 10 % (our target)", "%",
          PRESS, _per_run("force_error_pct"), at_most(10.0), doc=DOC),
    Claim("arms-orientation", "The tool keeps its orientation (forcelab target: drift within "
          "2°)", "≤ 2° (our target)", "deg", PRESS, _per_run("orientation_drift_deg"),
          at_most(2.0), doc=DOC),
)


def _row(name, result, plant, finding) -> list:
    arm = result.meta["arm"]
    m = press_metrics(result, robots.get(arm))
    return [name, plant, f"{m['force_mean']:.3f} ({m['force_min']:.2f}..{m['force_max']:.2f})",
            m["force_error_pct"], m["orientation_drift_deg"],
            f"{m['joint_margin']:.3f} (q{m['joint_margin_joint'] + 1})", m["null_space_speed"],
            m["rms_slide"], result.meta["wall_time_s"], _margin(finding)]


def _margin(finding) -> str:
    """The pre-run check's margin and verdict (``Finding.margin_db``, ``.verdict``)."""
    return f"{finding.margin_db:.1f} ({finding.verdict})"


def _figure(arm, runs, out_dir: Path, plant: str) -> None:
    fig, (af, ao) = new_figure(2, 1, figsize=(7, 5.5), sharex=True)
    for name, r in runs:
        method = name.split("/")[1]
        af.plot(r.t, -r.f_contact[:, 2], lw=0.9, label=method, color=method_colour(method))
        quat = r.signals.get("quat")
        if quat is not None:
            from forcelab.rotations import quaternion_angles
            ao.plot(r.t, np.degrees(quaternion_angles(quat)), lw=0.9, label=method,
                    color=method_colour(method))
    af.axhline(10.0, color="k", ls=":", lw=0.8, label="f_d")
    draw_bound(af, 11.0, "target f_d ± 10 % (last 1 s)")
    draw_bound(af, 9.0, None)
    draw_bound(ao, 2.0, "target 2°")
    af.set_ylabel("normal force on the table [N]")
    ao.set_ylabel("tool orientation drift [deg]")
    ao.set_xlabel("t [s]")
    save_figure(fig, out_dir / f"{arm}_press_{plant}.png", f"{arm}: table press ({plant} plant)")


def reproduce(out_dir, progress=None, plant: str = "model") -> str:
    out_dir = Path(out_dir)
    rows = []
    for arm in ARMS:
        runs = []
        for name, sc in SCENARIOS.items():
            if not name.startswith(f"{arm}-press/") or name.endswith("-realistic"):
                continue
            # the prediction from the same closed loop as built for the run
            finding = sc.setup(sc.configure({"sim.duration": DURATION}),
                               plant).check_stability()
            try:
                result = sc.run({"sim.duration": DURATION}, plant, progress=progress)
            except SimulationDiverged as exc:
                rows.append([name, plant, f"diverged at {exc.t:.2f} s", *[""] * 7,
                             _margin(finding)])
                continue
            result.save(out_dir / name.replace("/", "_"))
            runs.append((name, result))
            rows.append(_row(name, result, plant, finding))
        _figure(arm, runs, out_dir, plant)
    write_table(out_dir / "arms_press", HEADER, rows)
    runs = RunCache(SCENARIOS, progress)
    cond_md = write_conditions(out_dir, KEYS, runs, plant)
    claims_md = write_claims(out_dir, CLAIMS, runs, plant)
    error = _metric("force_error_pct")
    id_rows = [identification_row(Entry(SCENARIOS[n], {}, EXACT_MODEL, lambda r: error(r, None),
                                        "worst force error, last 1 s [%]"), plant, progress)
               for n in IDENTIFIED]
    write_table(out_dir / "identification", ID_HEADER, id_rows)
    return (markdown_table(HEADER, rows) + "\n### Four conditions (true signals)\n\n"
            + cond_md
            + "\n### Targets (true signals)\n\n" + claims_md
            + "\n### Told, identified and exact model, realistic condition (true signals)\n\n"
            + markdown_table(ID_HEADER, id_rows))


GROUP = Group("arms", "Panda, UR5 and FR3 press a table at 10 N while sliding: impedance, "
              "parallel force/position and operational-space control", reproduce, CLAIMS,
              cost=0.96)
