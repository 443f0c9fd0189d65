"""Environments and results that are hard to get wrong: a wall from a point and its outward
normal, the contact checks that catch a mis-signed or unreachable wall, axes inferred from
the reference, the standard figure of a hand-built run, and one spelling of diagnostic names
in every file."""

import json
import warnings

import numpy as np
import pytest
from scipy.io import loadmat

import forcelab
from forcelab import SimResult, metrics, robots
from forcelab.controllers import ParallelForceGains, ParallelForcePosition
from forcelab.environments import FreeSpace, SpringWall
from forcelab.plants import ModelPlant
from forcelab.references import Constant, Sine, TrajectoryReference
from forcelab.signals import Reference
from forcelab.sim import checks
from forcelab.sim.plot import PANELS

OFFSET = 1.2   # the planar wall task's wall, x = 1.2 m, normal +x


def hand_built(wall, duration=1.0):
    """The planar wall task built by hand and run with ``forcelab.simulate``: no meta."""
    robot = robots.get("planar-2dof")
    ref = TrajectoryReference(position=[Constant(OFFSET), Sine(0.0, 0.5, 1.0)],
                              force=[Sine(1.0, 1.0, 1.0), 0.0])
    q0 = robot.inverse_kinematics(np.array([OFFSET, 0.0]), np.array([-0.5, 1.5]))
    controller = ParallelForcePosition(robot.copy(), ParallelForceGains())
    return forcelab.simulate(ModelPlant(robot, wall), controller, ref, duration, q0=q0), ref


@pytest.fixture(scope="module")
def run():
    result, ref = hand_built(SpringWall((1.0, 0.0), OFFSET, 5000.0))
    return result, ref


@pytest.fixture(scope="module")
def baseline():
    return forcelab.run("baseline/impedance-wall", {"sim.duration": 1.0})


# ---------------------------------------------------------------- SpringWall.from_point_normal
def test_a_table_touches_only_below_its_surface_and_is_pushed_down():
    table = SpringWall.from_point_normal((0.3, -0.1, 0.2), (0.0, 0.0, 1.0), 1000.0)
    np.testing.assert_array_equal(table.normal, [0.0, 0.0, -1.0])
    np.testing.assert_array_equal(table.outward_normal, [0.0, 0.0, 1.0])
    assert table.offset == pytest.approx(-0.2)
    zero = np.zeros(3)
    for above in ((0.0, 0.0, 0.2), (0.5, 0.5, 0.21), (-1.0, 2.0, 3.0)):
        np.testing.assert_array_equal(table.force(0.0, np.array(above), zero), zero)
    f = table.force(0.0, np.array([1.0, -2.0, 0.19]), zero)    # 1 cm below, anywhere in x, y
    np.testing.assert_allclose(f, [0.0, 0.0, -10.0])            # the robot pushes down on it
    assert table.penetration(np.array([0.0, 0.0, 0.19])) == pytest.approx(0.01)


def test_from_point_normal_normalises_and_matches_the_inward_description():
    a = SpringWall.from_point_normal((OFFSET, 0.3), (-4.0, 0.0), 5000.0, damping=2.0)
    b = SpringWall((1.0, 0.0), OFFSET, 5000.0, 2.0)
    np.testing.assert_array_equal(a.normal, b.normal)
    assert (a.offset, a.stiffness, a.damping) == (b.offset, b.stiffness, b.damping)
    tilted = SpringWall.from_point_normal((1.0, 1.0), (-1.0, -1.0), 10.0)
    np.testing.assert_allclose(tilted.normal, [2 ** -0.5, 2 ** -0.5])
    assert tilted.offset == pytest.approx(2 ** 0.5)            # the plane x + y = 2
    tiny = SpringWall.from_point_normal((0.0, 0.0, 0.1), (0.0, 0.0, 1e-300), 10.0)
    np.testing.assert_array_equal(tiny.normal, [0.0, 0.0, -1.0])


@pytest.mark.parametrize("point, normal, match", [
    ((0, 0, 0.2), (0, 0, 0), "non-zero"),
    ((0, 0, 0.2), (0, np.nan, 1), "outward normal must be finite"),
    ((0, 0, 0.2), (0, np.inf, 1), "outward normal must be finite"),
    ((0, np.nan, 0.2), (0, 0, 1), "point must be finite"),
    ((0, 0.2), (0, 0, 1), "shape"),
    (0.2, (0, 0, 1), "shape"),
    ((0, 0, 0.2), [[0, 0, 1]], "shape"),
    ((0, 0, 0.2), "up", "numeric"),
    ((1.7e308, 1.7e308, 0), (1, 1, 0), "offset"),
])
def test_from_point_normal_refuses_bad_geometry_by_name(point, normal, match):
    with pytest.raises(ValueError, match=match):
        SpringWall.from_point_normal(point, normal, 1000.0)


def test_from_point_normal_checks_the_material_too():
    with pytest.raises(ValueError, match="stiffness"):
        SpringWall.from_point_normal((0, 0, 0.2), (0, 0, 1), -1.0)
    with pytest.raises(ValueError, match="damping"):
        SpringWall.from_point_normal((0, 0, 0.2), (0, 0, 1), 1.0, damping=-1.0)


# ---------------------------------------------------------------- contact checks
WALL = SpringWall((1.0, 0.0), OFFSET, 5000.0)


def test_force_direction_accepts_a_push_along_the_normal():
    assert checks.force_direction(WALL, Reference(f=np.array([2.0, 0.0]))) is None
    assert checks.force_direction(WALL, Reference(f=np.array([2.0, 0.5]))) is None
    assert checks.force_direction(WALL, Reference(f=np.zeros(2))) is None      # no force asked
    assert checks.force_direction(WALL, Reference(x=np.zeros(2))) is None      # no f at all
    assert checks.force_direction(FreeSpace(2), Reference(f=np.array([-1.0, 0.0]))) is None


def test_force_direction_names_a_force_away_from_or_along_the_surface():
    away = checks.force_direction(WALL, Reference(f=np.array([-1.0, 0.0])))
    assert "pushes away from the surface" in away and "n = (1, 0)" in away
    assert "check the sign of f_d or of the wall normal" in away
    along = checks.force_direction(WALL, Reference(f=np.array([0.0, 1.0])))
    assert "along the surface" in along and "n = (1, 0)" in along
    # the classic slip: a table's outward normal given as SpringWall's (inward) normal
    table = SpringWall((0.0, 0.0, 1.0), 0.2, 1000.0)
    assert "pushes away" in checks.force_direction(table, Reference(f=np.array([0, 0, -5.0])))
    table = SpringWall.from_point_normal((0, 0, 0.2), (0, 0, 1), 1000.0)
    assert checks.force_direction(table, Reference(f=np.array([0, 0, -5.0]))) is None


def test_a_mis_signed_wall_warns_that_f_d_pushes_away(run):
    _, ref = run
    flipped = SpringWall((-1.0, 0.0), -OFFSET, 5000.0)     # the same plane, the wrong side
    message = checks.force_direction(flipped, ref(0.0))
    assert "pushes away" in message and "n = (-1, 0)" in message


def test_a_wall_out_of_reach_warns_no_contact_with_the_closest_approach():
    far = SpringWall((1.0, 0.0), 2.5, 5000.0)              # the arm reaches 2 m
    with warnings.catch_warnings(record=True) as issued:
        warnings.simplefilter("always", checks.ContactWarning)
        result, ref = hand_built(far, duration=0.5)
    assert np.all(result.f_contact == 0.0)
    assert checks.force_direction(far, ref(0.0)) is None   # the sign is right, only too far
    message = checks.no_contact(result, far)
    assert message.startswith("no contact in the whole run: the wall at offset 2.5 m")
    assert "n = (1, 0)" in message
    gap = float(message.split("closest approach ")[1].split(" m")[0])
    assert gap == pytest.approx(2.5 - result.x[:, 0].max(), rel=1e-3) and 0 < gap < 2.5
    # where simulate runs the checks, it says the same, once, and records it, after the
    # safety layer's reach check has said before the run that the wall is out of reach
    said = [str(w.message) for w in issued]
    reach = [m for m in said if m.startswith("safety: the wall at offset 2.5 m")]
    assert len(reach) == 1 and "0.5 m beyond the reach 2 m" in reach[0]
    assert [m for m in said if m not in reach] in ([], [message])
    assert result.meta["warnings"] == [reach[0], message]


def test_no_warning_on_the_correct_runs(run, baseline):
    result, ref = run
    assert np.any(result.f_contact[:, 0] > 0)
    assert checks.force_direction(WALL, ref(0.0)) is None
    assert checks.no_contact(result, WALL) is None
    setup = forcelab.scenarios.get("baseline/impedance-wall").setup()
    wall = setup.plant.environment
    assert checks.force_direction(wall, setup.reference(0.0)) is None
    assert checks.no_contact(baseline, wall) is None
    assert not baseline.meta.get("warnings")


def test_a_short_run_that_starts_on_the_wall_and_has_not_pressed_yet_does_not_warn(baseline):
    short = baseline.until(0.05)                    # the arm starts on the surface
    assert np.all(short.f_contact == 0.0)
    wall = forcelab.scenarios.get("baseline/impedance-wall").setup().plant.environment
    assert checks.no_contact(short, wall) is None
    assert checks.no_contact(short, wall, reach=0.0) is not None


def test_no_contact_needs_a_force_reference_and_a_compliant_wall(run):
    result, _ = run
    quiet = result.truncated(len(result))
    quiet.signals["f_contact"] = np.zeros_like(result.f_contact)
    quiet.signals["x"] = np.full_like(result.x, 1.19)       # 1 cm short of the wall
    assert "closest approach 0.01 m" in checks.no_contact(quiet, WALL)
    quiet.signals["f_des"] = np.full_like(result.f_des, np.nan)      # no force asked
    assert checks.no_contact(quiet, WALL) is None
    assert checks.no_contact(result, FreeSpace(2)) is None


def test_warn_issues_a_contact_warning_and_record_keeps_each_message_once(run):
    result, _ = run
    with pytest.warns(checks.ContactWarning, match="no contact"):
        assert checks.warn("no contact in the whole run") == "no contact in the whole run"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert checks.warn(None) is None                 # nothing to say: nothing issued
    assert issubclass(checks.ContactWarning, UserWarning)
    copy = result.truncated(len(result))
    assert checks.record(copy, ["a", None, "b", "a"]) == ["a", "b"]
    assert checks.record(copy, ["c"]) == ["a", "b", "c"] == copy.meta["warnings"]
    shared = ["x"]
    meta = {"warnings": shared}
    assert checks.record(meta, ["y"]) == ["x", "y"] and shared == ["x"]   # not aliased
    meta = {}
    assert checks.record(meta, [None]) == [] and meta == {}    # nothing said: meta untouched
    checks.record(meta, ["d"])
    assert meta == {"warnings": ["d"]}


def test_the_cli_prints_each_warning_as_one_line_and_exits_0(baseline, tmp_path, monkeypatch,
                                                             capsys):
    from forcelab import cli, scenarios

    def fake_run(*args, **kwargs):
        checks.warn("f_d pushes away from the surface (issued)")
        result = baseline.truncated(len(baseline))
        checks.record(result, ["no contact in the whole run\n(recorded)",
                               "f_d pushes away from the surface (issued)"])
        return result

    monkeypatch.setattr(scenarios, "run", fake_run)
    with pytest.raises(SystemExit) as done:
        cli.main(["run", "baseline/impedance-wall", "--out", str(tmp_path)])
    assert done.value.code == 0
    err = capsys.readouterr().err.splitlines()
    assert err == ["forcelab: warning: no contact in the whole run (recorded)",
                   "forcelab: warning: f_d pushes away from the surface (issued)"]


# ---------------------------------------------------------------- axes and the figure
def test_a_hand_built_run_infers_its_axes_and_has_a_force_error(run):
    result, _ = run
    assert "motion_axes" not in result.meta and "force_axes" not in result.meta
    assert metrics.axes(result) == ([1], [0])
    e_x, e_f = metrics.task_errors(result)
    assert e_x.shape == (len(result), 1) and e_f.shape == (len(result), 1)
    np.testing.assert_array_equal(e_f[:, 0], result.f_contact[:, 0] - result.f_des[:, 0])
    s = metrics.summary(result)
    assert s["rms_force"] > 0 and s["rms_position"] > 0


def test_declared_axes_win_and_each_is_inferred_alone(run, baseline):
    result, _ = run
    assert metrics.axes(baseline) == (baseline.meta["motion_axes"], baseline.meta["force_axes"])
    given = SimResult(result.signals, {"force_axes": [1]})
    assert metrics.axes(given) == ([0], [1])
    given = SimResult(result.signals, {"motion_axes": [0, 1]})
    assert metrics.axes(given) == ([0, 1], [0])
    free = dict(result.signals, f_des=np.full_like(result.f_des, np.nan))
    assert metrics.axes(SimResult(free)) == ([0, 1], [])
    no_x = dict(free, x_des=np.full_like(result.x_des, np.nan))
    assert metrics.axes(SimResult(no_x)) == ([], [])


def _panel(fig, label):
    (ax,) = [a for a in fig.axes if a.get_ylabel() == label]
    return ax


def _finite_lines(ax):
    lines = ax.get_lines()
    assert lines, ax.get_ylabel()
    for line in lines:
        y = np.asarray(line.get_ydata(), float)
        assert y.size and np.all(np.isfinite(y)), (ax.get_ylabel(), line.get_label())
    return lines


def test_a_hand_built_run_plots_non_empty_force_panels(run, tmp_path):
    result, _ = run
    fig = result.plot(tmp_path / "run.png", title="hand-built")
    assert (tmp_path / "run.png").stat().st_size > 0
    assert [a.get_ylabel() for a in fig.axes] == list(PANELS[:5])
    force = _finite_lines(_panel(fig, "force [N]"))
    labels = [line.get_label() for line in force]
    assert "f[0] true" in labels and "f[0] desired" in labels
    true = force[labels.index("f[0] true")].get_ydata()
    np.testing.assert_array_equal(true, result.f_contact[:, 0])
    assert np.max(true) > 0
    _finite_lines(_panel(fig, "force error [N]"))
    _finite_lines(_panel(fig, "position [m]"))
    assert len(_finite_lines(_panel(fig, "joint torque [N m]"))) == 2
    assert fig._suptitle.get_text() == "hand-built"


def test_the_figure_adds_the_orientation_drift_in_degrees(run):
    result, _ = run
    angle = 0.1 * result.t                                  # about z, 0.1 rad/s
    quat = np.column_stack([np.cos(angle / 2), 0 * angle, 0 * angle, np.sin(angle / 2)])
    fig = SimResult(dict(result.signals, quat=quat), dict(result.meta)).plot()
    assert fig.axes[-1].get_ylabel() == "orientation drift [deg]"
    (line,) = _finite_lines(fig.axes[-1])
    np.testing.assert_allclose(line.get_ydata(), np.degrees(angle), atol=1e-6)


def test_report_keeps_its_figure_names(run, tmp_path):
    from forcelab.report import figures

    result, _ = run
    assert figures.plot_run(result, tmp_path / "r.png").stat().st_size > 0
    fig, ax = figures.new_figure(2, 1)
    ax[0].plot([0, 1], [0, 1], label="a")
    assert figures.save_figure(fig, tmp_path / "f.png", "t").is_file()
    assert ax[0].get_legend() is not None


# ---------------------------------------------------------------- one spelling in every file
def _namespaced(tmp_path, run):
    result, _ = run
    signals = dict(result.signals)
    signals["stale/force"] = (np.arange(len(result)) % 2).astype(float)
    r = SimResult(signals, dict(result.meta))
    assert r.diag_names
    return r, r.save(tmp_path / "run")


def test_diagnostics_are_diag_underscore_name_in_npz_csv_and_mat(run, tmp_path):
    r, d = _namespaced(tmp_path, run)
    wanted = {f"diag_{n}" for n in r.diag_names} | {"stale_force"}
    with np.load(d / "result.npz") as z:
        npz = set(z.files)
    csv = set((d / "result.csv").read_text().splitlines()[0].split(","))
    mat = {n for n in loadmat(d / "result.mat") if not n.startswith("__")}  # its header
    for names in (npz, csv, mat):
        assert wanted <= names
        assert not any("/" in n or "__" in n for n in names)
    back = SimResult.load(d)
    assert set(back.signals) == set(r.signals)
    for key in r.signals:
        np.testing.assert_array_equal(back[key], r[key])
    assert back.diag_names == r.diag_names
    np.testing.assert_array_equal(back.diag(r.diag_names[0]), r.diag(r.diag_names[0]))


def test_a_file_in_the_old_double_underscore_spelling_still_loads(tmp_path):
    t = np.arange(4.0)
    np.savez(tmp_path / "result.npz", t=t, q=np.ones((4, 2)), diag__gain=2 * t,
             stale__force=np.zeros(4))
    (tmp_path / "meta.json").write_text(json.dumps({"scenario": "old"}))
    back = SimResult.load(tmp_path)
    assert set(back.signals) == {"t", "q", "diag/gain", "stale/force"}
    np.testing.assert_array_equal(back.diag("gain"), 2 * t)
    assert back.diag_names == ["gain"] and back.meta == {"scenario": "old"}


@pytest.mark.parametrize("key", ["odd/name", "diag/", "diag/_hidden", "diag_plain"])
def test_a_name_that_would_not_read_back_is_refused_before_writing(key, tmp_path):
    t = np.arange(3.0)
    with pytest.raises(ValueError, match="signal"):
        SimResult({"t": t, key: t}).save(tmp_path / "run")
    assert not list((tmp_path / "run").glob("*"))


def test_a_joint_space_run_draws_its_joints_not_empty_position_panels():
    """zhou/config-a-hybrid has no task-space motion axis: the figure's motion panels show the
    joints and their error instead of two empty panels (found in the report issue)."""
    res = forcelab.run("zhou/config-a-hybrid", {"sim.duration": 0.05})
    fig = res.plot()
    top, err = fig.axes[0], fig.axes[1]
    assert top.get_ylabel() == "joint angle [rad]" and err.get_ylabel() == "joint error [rad]"
    assert len(top.lines) == 2 * res.q.shape[1] and len(err.lines) == res.q.shape[1]
    assert all(np.isfinite(line.get_ydata()).all() and len(line.get_ydata()) for line in
               top.lines + err.lines)
