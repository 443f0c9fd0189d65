"""The pre-run stability check (issue 28, docs/stability.md): the sampled loop's
linearisation against an independent one, its prediction of the largest stable force
integral gain against the simulated boundary, the warning before the first tick on the
Panda and the UR5, the whole catalog, and that it reads nothing of the plant and changes
nothing of a run."""

import math
import warnings
from dataclasses import replace

import numpy as np
import pytest
from scipy import signal

from forcelab import SafeStop, SimulationDiverged, simulate
from forcelab.controllers.parallel_force import ParallelForceGains, ParallelForcePosition
from forcelab.controllers.task_space import sampled_spectral_radius
from forcelab.scenarios import catalog
from forcelab.scenarios.index import ALIASES
from forcelab.stability import Contact, LinearCore, analyse
from forcelab.stability.check import StabilityWarning, UnstableGains, pre_run
from forcelab.stability.linearise import closed_loop, force_loop
from forcelab.stability.margins import largest_stable_force_ki, spectral_radius

#: Pairs of the comparison whose shipped gains are expected to warn, and why
#: (docs/stability.md, "Expected warnings"): the operational-space law's PI force loop on the
#: planar and 3-DOF tasks' undamped 5 kN/m wall has an integral margin of 1.6–1.8 and a
#: phase margin of 11–19°; measured on wall-slide-2dof/osc, force_ki × 1.55 loses contact.
EXPECTED_TO_WARN = {f"{task}/osc{twin}" for task in (
    "wall-slide-2dof", "free-to-contact-2dof", "stiffness-step-2dof", "surface-circle-3dof")
    for twin in ("", "-realistic")}

#: A hand-picked, lightly damped parallel force/position set on the Panda and the UR5
#: (values beside the 2-DOF example's: K_p 2000/100 N/m, K_F 0.5, a stiffer K_I).
LIGHT = ParallelForceGains(stiffness=(2000.0, 2000.0, 100.0), damping=(20.0, 20.0, 10.0),
                           force_kp=(0.0, 0.0, 0.5), force_ki=(0.0, 0.0, 60.0),
                           rotational_stiffness=20.0, rotational_damping=0.2)


def _core(k_xx=100.0, d_xx=60.0, lam=(1.2, 0.8), kf=0.5, ki=30.0):
    return LinearCore("test", np.diag(lam), np.diag([k_xx, 2000.0]), np.diag([d_xx, 90.0]),
                      np.diag([kf, 0.0]), np.diag([ki, 0.0]))


def test_the_free_space_loop_is_the_task_space_check_it_replaces():
    """Free space, no force loop: the same spectral radius as task_space's independent
    sampled check (Λ full, gains full), at a period far from and near the limit."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3))
    lam = A @ A.T + 0.5 * np.eye(3)
    K, D = np.diag([300.0, 800.0, 50.0]), np.diag([20.0, 5.0, 12.0])
    core = LinearCore("t", lam, K, D)
    for dt in (1e-3, 2e-2):
        assert spectral_radius(closed_loop(core, None, dt)) == pytest.approx(
            sampled_spectral_radius(lam, K, D, dt), rel=1e-9)
    # a contact on x adds K_e there: task_space's check with the environment stiffness
    c = Contact(5000.0, 0.0, (1.0, 0.0, 0.0))
    Ke = np.zeros((3, 3))
    Ke[0, 0] = 5000.0
    assert spectral_radius(closed_loop(core, c, 1e-3)) == pytest.approx(
        sampled_spectral_radius(lam, K, D, 1e-3, Ke), rel=1e-9)


def test_the_gain_margin_is_where_the_scaled_force_gains_lose_stability():
    c = Contact(5000.0, 0.0, (1.0, 0.0))
    core = _core()
    m = analyse(core, c, 1e-3)
    assert m.stable and 2 < m.gain_margin < 1e3

    def rho(g):
        return spectral_radius(closed_loop(replace(core, force_kp=g * core.force_kp,
                                                   force_ki=g * core.force_ki), c, 1e-3))

    assert rho(0.99 * m.gain_margin) < 1 <= rho(1.01 * m.gain_margin)
    # the largest K_I alone is where K_I alone loses stability
    ki = largest_stable_force_ki(core, c, 1e-3, 0)
    for f, stable in ((0.99, True), (1.01, False)):
        Ki = core.force_ki.copy()
        Ki[0, 0] = f * ki
        assert (spectral_radius(closed_loop(replace(core, force_ki=Ki), c, 1e-3)) < 1) \
            == stable
    # the phase margin: |L| = 1 at the crossover and 180° + ∠L there, by scipy's own
    # frequency response of the broken loop
    loop = force_loop(core, c, 1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")              # scipy: badly conditioned numerator
        _, H = signal.dfreqresp(signal.dlti(loop.A, loop.B, loop.C, np.zeros((1, 1)),
                                            dt=1e-3), w=np.array([m.crossover * 1e-3]))
    L = -H[0]
    assert abs(L) == pytest.approx(1.0, abs=1e-4)
    assert 180.0 + np.degrees(np.angle(L)) == pytest.approx(m.phase_margin, abs=0.01)
    # a force filter adds a state and costs phase
    assert analyse(replace(core, force_lag=5e-3), c, 1e-3).phase_margin < m.phase_margin
    # 12 ticks of command delay make the position loop itself unstable: no force gain
    # stabilises it (gain margin 0), and no phase margin is given
    late = analyse(core, c, 1e-3, 12)
    assert not late.stable and late.gain_margin == 0.0 and late.phase_margin is None


def test_the_broken_loop_closes_to_the_closed_loop():
    c = Contact(2e4, 30.0, (0.6, 0.8))
    loop = force_loop(_core(), c, 1e-3, 2)
    assert loop.A.shape[0] == 4 + 1 + 2 + 2 * 2      # s, one integral, φ, two ticks of u
    np.testing.assert_allclose(loop.closed, loop.A + loop.B @ loop.C)


def _stable_in_simulation(ke: float, ki: float) -> bool:
    """The 2-DOF parallel law on the wall, a constant 1 N asked for 3 s: stable when the
    force error's envelope shrinks from [0.5, 1] s to [2.5, 3] s and contact never opens."""
    sc = catalog.get("baseline/parallel-force-wall")
    cfg = sc.configure({"environment.stiffness": ke, "controller.force_ki": (ki, 0.0),
                        "task.force_amplitude": 0.0, "task.y_amplitude": 0.0,
                        "sim.duration": 3.0})
    s = sc.setup(cfg)
    s.stability = False
    try:
        r = s.simulate()
    except (SimulationDiverged, SafeStop):
        return False
    t, f = r.t, r.f_contact[:, 0]
    e = np.abs(f - r.f_des[:, 0])
    if np.any(f[t > 0.3] <= 0.0):
        return False
    return e[t >= 2.5].max() < e[(t >= 0.5) & (t < 1.0)].max()


@pytest.mark.parametrize("ke", [1e3, 5e3, 2e4])
def test_the_predicted_largest_force_ki_is_the_simulated_boundary(ke):
    """Issue 28: predicted within 20 % of the bisected simulation; measured 0.5 % (145.4
    predicted against 144.6 simulated at 1 kN/m, 218.1/216.9 at 5, 260.1/261.6 at 20)."""
    sc = catalog.get("baseline/parallel-force-wall")
    s = sc.setup(sc.configure({"environment.stiffness": ke}))
    core = s.controller.linear_core(s.q0)
    contact = Contact(ke, 0.0, (1.0, 0.0))
    predicted = largest_stable_force_ki(core, contact, s.dt_control, 0)
    lo, hi = predicted / 2, predicted * 2
    assert _stable_in_simulation(ke, lo) and not _stable_in_simulation(ke, hi)
    while hi / lo > 1.02:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if _stable_in_simulation(ke, mid) else (lo, mid)
    simulated = math.sqrt(lo * hi)
    assert predicted / simulated == pytest.approx(1.0, abs=0.04)


def _press(arm, gains=LIGHT):
    s = catalog.get(f"{arm}-press/parallel").setup()
    s.controller = ParallelForcePosition(s.controller.robot, gains)
    s.duration = 3.0
    return s


@pytest.mark.parametrize("arm", ["panda", "ur5"])
def test_lightly_damped_gains_that_diverge_are_caught_before_the_first_tick(arm):
    s = _press(arm)
    ticks = []
    step = s.controller.step
    s.controller.step = lambda *a: ticks.append(1) or step(*a)
    s.stability = "strict"
    with pytest.raises(UnstableGains, match=r"force loop along z makes the linearised loop "
                       r"unstable.*Suggested: force_ki <= \d"):
        s.simulate()
    assert not ticks                                    # before the first tick
    # warned (and kept in the meta), the same run leaves the table and breaks the limits
    s.stability, s.safety = "warn", False
    with pytest.warns(StabilityWarning, match="spectral radius 1.00"):
        r = s.simulate()
    assert any("force loop along z" in w for w in r.meta["warnings"])
    fz = -r.f_contact[:, 2]
    assert fz[r.t > 0.5].min() == 0.0                    # contact lost
    assert r.meta["limit_violations"] and np.abs(r.v).max() > 5.0   # several rad/s
    # the suggestion holds: half the largest stable K_I is stable, with margin
    ki = float(str(pre_run(s.controller, s.q0, s.dt_control, s.contact,
                           s.reference(0.0).f).message).split("force_ki <= ")[1].split()[0])
    good = _press(arm, replace(LIGHT, force_ki=(0.0, 0.0, ki)))
    f = pre_run(good.controller, good.q0, good.dt_control, good.contact,
                good.reference(0.0).f)
    assert f.margins.stable and f.integral_margin == pytest.approx(2.0, rel=0.02)


def _all_names():
    return sorted(set(catalog.names()) | set(catalog.pair_names()) |
                  set(catalog.twin_names()) | set(ALIASES))


def test_every_shipped_scenario_passes_the_check_or_its_doc_says_why():
    """The whole catalog (papers' scenarios, pairs, aliases, twins) through the check
    simulate makes (Setup.check_stability): only the documented pairs (EXPECTED_TO_WARN)
    warn, and each of them does; and through simulate itself (stability="strict", one
    tick) the same for one expected pair and two that pass."""
    warned, checked = set(), 0
    for name in _all_names():
        f = catalog.get(name).setup().check_stability()
        checked += f.margins is not None
        if f.message is not None:
            warned.add(name)
    assert warned == EXPECTED_TO_WARN
    assert checked >= 40                               # the task-space laws' entries
    for name in ("wall-slide-2dof/osc", "panda-press/parallel", "ur5-press/osc"):
        s = catalog.get(name).setup()
        s.duration, s.stability = s.dt_control, "strict"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                s.simulate()
                refused = False
            except UnstableGains:
                refused = True
        assert refused == (name in EXPECTED_TO_WARN), name


def test_the_check_changes_nothing_of_a_run_bitwise():
    for s in (_press("panda"), catalog.get("baseline/parallel-force-wall").setup()):
        s.duration, s.safety = 0.3, False
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s.stability = "warn"
            a = s.simulate()
            s.stability = False
            b = s.simulate()
        for key in a.signals:
            np.testing.assert_array_equal(a.signals[key], b.signals[key], err_msg=key)


class Recorder:
    """A plant that records every attribute read of it."""

    def __init__(self, plant):
        object.__setattr__(self, "_plant", plant)
        object.__setattr__(self, "reads", [])

    def __getattr__(self, name):
        self.reads.append(name)
        return getattr(self._plant, name)


def test_the_check_never_reads_the_plant_and_uses_the_nominal_model():
    s = catalog.get("panda-press/parallel").setup()
    reads = {}
    for mode in ("strict", False):
        p = Recorder(s.plant)
        simulate(p, s.controller, s.reference, 0.01, s.dt_control, q0=s.q0, safety=False,
                 stability=mode, contact=s.contact)
        reads[mode] = p.reads
    assert reads["strict"] == reads[False]
    # Λ is the controller's told arm's: half the masses, half the inertia (but for the
    # singularity damping μ² of PoseTask.inertia)
    half = catalog.get("panda-press/parallel").setup(
        catalog.get("panda-press/parallel").configure({"nominal.mass_scale": 0.5}))
    np.testing.assert_allclose(half.controller.linear_core(s.q0).inertia,
                               0.5 * s.controller.linear_core(s.q0).inertia, rtol=1e-3,
                               atol=1e-6)


def test_bad_inputs_are_refused_by_name():
    s = catalog.get("baseline/parallel-force-wall").setup()
    with pytest.raises(ValueError, match="stability = 'loud': expected 'warn', 'strict' or "
                       "False"):
        simulate(s.plant, s.controller, s.reference, 0.01, stability="loud")
    with pytest.raises(ValueError, match=r"contact stiffness \[N/m\] must be > 0"):
        Contact(-1.0)
    with pytest.raises(ValueError, match="contact damping"):
        Contact(1.0, math.nan)
    with pytest.raises(ValueError, match="LinearCore.stiffness: expected a finite"):
        LinearCore("x", np.eye(2), np.eye(3), np.eye(2))
    with pytest.raises(ValueError, match="delay_ticks"):
        force_loop(_core(), None, 1e-3, 1.5)
    with pytest.raises(ValueError, match="contact normal"):
        force_loop(_core(), Contact(1.0, 0.0, (1.0, 0.0, 0.0)), 1e-3)


def test_a_law_without_a_linear_core_is_skipped_and_says_so():
    s = catalog.get("du-zhu/method1-2dof").setup()
    f = pre_run(s.controller, s.q0, s.dt_control, s.contact, s.reference(0.0).f)
    assert f.margins is None and f.message is None and "has no linear core" in f.skipped


def test_cli_run_strict_refuses_and_plain_run_warns_in_one_line(tmp_path):
    from typer.testing import CliRunner

    from forcelab.cli import app

    args = ["run", "baseline/parallel-force-wall", "--set", "controller.force_ki=(400,0)",
            "--set", "sim.duration=0.2", "--out", str(tmp_path)]
    res = CliRunner().invoke(app, [*args, "--strict"])
    assert res.exit_code == 2
    assert "force loop along x makes the linearised loop unstable" in res.output
    assert "force_ki <= 109 1/s" in res.output and not any(tmp_path.iterdir())
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0
    lines = [ln for ln in res.output.splitlines() if "warning:" in ln]
    assert len(lines) == 1 and "spectral radius 1.0163" in lines[0]


def test_the_stability_map_predicts_and_simulates_each_cell_serially_and_on_dask(tmp_path):
    from forcelab.app.stability_map import HEADER, stability_map, write_map
    from forcelab.scenarios.sweeps import open_client

    grid = {"controller.force_ki": [(30.0, 0.0), (300.0, 0.0)]}
    fixed = {"sim.duration": 1.0}
    cells = stability_map("baseline/parallel-force-wall", grid, fixed)
    assert [(c.predicted, c.outcome) for c in cells] == [("stable", "settled"),
                                                         ("unstable", "lost contact")]
    assert cells[0].margin_db == pytest.approx(20 * math.log10(7.27), abs=0.05)
    assert cells[1].margin_db < 0
    with open_client(None, 2) as client:
        remote = stability_map("baseline/parallel-force-wall", grid, fixed, client)
    assert [(c.overrides, c.margin_db, c.outcome) for c in remote] == \
        [(c.overrides, c.margin_db, c.outcome) for c in cells]
    paths = write_map(tmp_path / "map", cells, grid, fixed, title="t")
    assert [p.suffix for p in paths] == [".csv", ".md", ".png"]
    header = paths[0].read_text().splitlines()[0].split(",")
    assert header == ["controller.force_ki", *HEADER]
    with pytest.raises(ValueError, match="one or two --grid keys"):
        stability_map("baseline/parallel-force-wall", {"a": [1], "b": [2], "c": [3]})


def test_cli_stability_writes_the_map_and_refuses_bad_grids_in_one_line(tmp_path):
    from typer.testing import CliRunner

    from forcelab.cli import app

    res = CliRunner().invoke(app, ["stability", "baseline/parallel-force-wall", "--grid",
                                   "environment.stiffness=1000,20000", "--set",
                                   "sim.duration=0.5", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    folder = tmp_path / "baseline_parallel-force-wall"
    assert sorted(p.name for p in folder.iterdir()) == ["stability.csv", "stability.md",
                                                        "stability.png"]
    assert "Fixed: sim.duration = 0.5" in (folder / "stability.md").read_text()
    for args, msg in ((["--grid", "nosuch.key=1,2"], "nosuch.key"),
                      ([], "give --grid"),
                      (["--grid", "environment.stiffness=-1,2"], "environment.stiffness")):
        res = CliRunner().invoke(app, ["stability", "baseline/parallel-force-wall", *args,
                                       "--out", str(tmp_path)])
        assert res.exit_code == 2 and msg in res.output, res.output


def test_the_position_margin_is_where_the_scaled_position_gains_lose_stability():
    c = Contact(2e4, 50.0, (1.0, 0.0))
    core = _core(k_xx=400.0, d_xx=5.0)
    m = analyse(core, c, 1e-3)
    assert m.stable and 1 < m.position_margin < 1e3

    def rho(g):
        return spectral_radius(closed_loop(replace(core, stiffness=g * core.stiffness,
                                                   damping=g * core.damping), c, 1e-3))

    assert rho(0.99 * m.position_margin) < 1 <= rho(1.01 * m.position_margin)


def test_a_stiff_lightly_damped_impedance_is_warned_with_the_modal_setting():
    from forcelab.controllers.impedance import CartesianImpedance, ImpedanceGains

    s = catalog.get("panda-press/impedance").setup()
    s.controller = CartesianImpedance(s.controller.robot, ImpedanceGains(
        stiffness=(2000.0,) * 3, damping=(0.5,) * 3, rotational_stiffness=50.0,
        rotational_damping=0.01))
    f = s.check_stability()
    assert f.verdict == "unstable" and f.margin_db < 0
    assert "ModalGains(natural_frequency=(" in f.message and "damping_ratio=1" in f.message
    # the suggested damping, given, is stable with its position margin
    damping = [float(v) for v in f.message.split("damping = (")[1].split(")")[0].split(",")]
    rot = float(f.message.split("rotational damping ")[1].split()[0])
    s.controller = CartesianImpedance(s.controller.robot, ImpedanceGains(
        stiffness=(2000.0,) * 3, damping=tuple(damping), rotational_stiffness=50.0,
        rotational_damping=rot))
    good = s.check_stability()
    assert good.verdict == "stable" and good.margins.position_margin >= 2.0


def test_the_comparison_rows_carry_the_prediction_and_strict_fails_a_refused_pair():
    from forcelab.app.compare import compare

    rows = compare(["wall-slide-2dof/osc", "wall-slide-2dof/parallel-force"], duration=0.2)
    got = {r.controller: (r.stability, round(r.margin, 1)) for r in rows}
    assert got == {"osc": ("short of margin", 4.2), "parallel-force": ("stable", 17.2)}
    assert "StabilityWarning" in next(r for r in rows if r.controller == "osc").warnings
    strict = compare(["wall-slide-2dof/osc"], duration=0.2, stability="strict")
    assert strict[0].verdict == "failed" and "phase margin of 11.2 deg" in strict[0].status


def test_a_loop_stable_in_contact_but_not_in_free_space_is_warned_before_contact():
    class Stub:
        def linear_core(self, q):
            # negative damping the wall's 50 N s/m outweighs in contact, not in free space
            return LinearCore("Stub", np.diag([1.0, 1.0]), np.diag([100.0, 100.0]),
                              np.diag([-5.0, 20.0]))

    f = pre_run(Stub(), None, 1e-3, Contact(5000.0, 50.0), f_desired=(1.0, 0.0))
    assert f.margins.stable and f.verdict == "short of margin"
    assert f.message.startswith("Stub: the linearised loop is unstable on axis x")
    assert "in free space" in f.message and "against the told contact" not in f.message
    assert pre_run(Stub(), None, 1e-3, None).margins.spectral_radius > 1


def test_the_maps_outcome_reads_the_true_force():
    from types import SimpleNamespace

    from forcelab.app.stability_map import outcome

    t = np.linspace(0.0, 2.0, 2001)
    fd = np.full((t.size, 1), 10.0)

    def run(f):
        return SimpleNamespace(t=t, f_contact=f.reshape(-1, 1), f_des=fd,
                               x=np.zeros((t.size, 1)), x_des=np.zeros((t.size, 1)))

    decay = 10.0 + 5.0 * np.exp(-5 * t) * np.cos(60 * t)
    assert outcome(run(decay)) == "settled"
    ring = 10.0 + 2.5 * np.cos(60 * t)                     # 25 % of f_d to the end
    assert outcome(run(ring)) == "oscillating"
    assert outcome(run(10.0 + 1.5 * np.cos(60 * t))) == "settled"    # 15 %: below 20 %
    bounce = np.maximum(0.0, 10.0 + 12.0 * np.cos(60 * t))
    assert outcome(run(bounce)) == "lost contact"
    early = decay.copy()
    early[:100] = 0.0                                      # reaching the wall at 0.1 s
    assert outcome(run(early)) == "settled"


def test_the_expected_osc_warning_is_borne_out_in_simulation():
    """docs/stability.md, "Expected warnings": wall-slide-2dof/osc's integral margin is 1.63;
    its shipped K_I holds contact, 1.8× it loses contact (measured: lost at 1.55×)."""
    sc = catalog.get("wall-slide-2dof/osc")
    f = sc.setup().check_stability()
    assert f.integral_margin == pytest.approx(1.63, abs=0.05)
    ki = np.array(sc.config.controller.force_ki)
    for factor, lost in ((1.0, False), (1.8, True)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = sc.run({"controller.force_ki": tuple(factor * ki), "sim.duration": 3.0},
                       stability=False)
        fx = r.f_contact[:, 0]
        assert bool(np.any(fx[r.t > 0.5] <= 0.0)) == lost, factor


def test_a_strict_sweep_runs_no_point_the_check_refuses(tmp_path):
    from typer.testing import CliRunner

    from forcelab.cli import app
    from forcelab.scenarios.sweeps import sweep

    grid = {"controller.force_ki": [(30.0, 0.0), (400.0, 0.0)]}
    points = sweep("baseline/parallel-force-wall", grid, fixed={"sim.duration": 0.2},
                   stability="strict")
    assert points[0].error is None and points[0].metrics
    assert points[1].metrics is None and points[1].error.startswith(
        "refused: ParallelForcePosition: the force loop along x makes")
    res = CliRunner().invoke(app, ["sweep", "baseline/parallel-force-wall", "--grid",
                                   "controller.force_ki=(30,0)", "--strict", "--set",
                                   "sim.duration=0.2", "--out", str(tmp_path), "--no-plot"])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(app, ["sweep", "wall-slide-2dof", "--samples", "2", "--strict"])
    assert res.exit_code == 2 and "--strict applies to grid sweeps" in res.output
