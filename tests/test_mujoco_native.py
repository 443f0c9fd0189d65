"""``plant="mujoco-native"``: MuJoCo's own contact law beside the calibrated wall
(docs/mujoco.md). Exact-model scenarios only (the realistic condition moves under us); every
bound is within about 2× of what was measured (in the comments)."""

import numpy as np
import pytest
from typer.testing import CliRunner

import forcelab
from forcelab.cli import app
from forcelab.plants.mujoco_plant import (NATIVE_SOLIMP, NativeContact, fitted_stiffness,
                                          press_curve)
from forcelab.report.claims import HEADER, VERDICTS, claims_table, judge
from forcelab.report.conditions import CONDITIONS, RunCache
from forcelab.scenarios import catalog
from forcelab.sections import PlantConfig, make_plant

NATIVE = "realistic, MuJoCo contact"


def _normal_force(name, plant, duration):
    res = forcelab.run(name, {"sim.duration": duration}, plant=plant)
    return res.signals["t"], res.signals["f_contact"], res


def test_the_native_force_trace_differs_from_the_calibrated_walls():
    # baseline/parallel-force-wall, 2 s: RMS of the difference of the normal-force traces
    # after 0.5 s measured 1.75 N (the native contact loses and regains contact while it
    # slides: MuJoCo's soft cone trades normal against friction force); the calibrated wall
    # and the model plant differ by 7e-6 N there
    t, f_cal, _ = _normal_force("baseline/parallel-force-wall", "mujoco", 2.0)
    _, f_nat, _ = _normal_force("baseline/parallel-force-wall", "mujoco-native", 2.0)
    _, f_mod, _ = _normal_force("baseline/parallel-force-wall", "model", 2.0)
    k = t > 0.5
    d_native = np.sqrt(np.mean((f_nat[k, 0] - f_cal[k, 0]) ** 2))
    d_engine = np.sqrt(np.mean((f_mod[k, 0] - f_cal[k, 0]) ** 2))
    assert 0.9 < d_native < 3.6, d_native
    assert d_engine < 1e-4


def _sat_native():
    sc = catalog.get("robust-hybrid/sat")
    return sc, sc.setup(sc.config, "mujoco-native")


def _law_stiffness(model, q, normal_w, force):
    """MuJoCo's own statement of the law at the press's last level: ``f/r = k·imp/R``
    from ``efc_KBIP`` and ``efc_R`` of the contact's normal row (MuJoCo's docs, "Solver
    parameters": ``a_ref = −b v − k imp r``, statics ``f = a_ref/R``)."""
    import copy

    import mujoco

    depth, _ = press_curve(model, q, normal_w, force, levels=(1.0,))
    m = copy.deepcopy(model)
    d = mujoco.MjData(m)
    d.qpos[: len(q)] = q
    mujoco.mj_forward(m, d)
    n = np.asarray(normal_w, float)
    ball = m.geom("ee_ball").id
    m.geom_pos[m.geom("wall").id] = d.site_xpos[m.site("ee").id] + n * (
        m.geom_size[ball, 0] - depth[0])     # the same penetration, held statically
    mujoco.mj_forward(m, d)
    row = int(np.flatnonzero(d.efc_type == mujoco.mjtConstraint.mjCNSTR_CONTACT_ELLIPTIC)[0])
    k, _, imp, _ = d.efc_KBIP[row]
    return k * imp / d.efc_R[row]


def test_the_press_recovers_the_native_stiffness_and_paper_c_is_told_it():
    sc, s = _sat_native()
    plant = s.plant
    force = sc.config.task.force_offset + sc.config.task.force_amplitude
    k_id = plant.identified_stiffness(s.q0, force)
    n_w = plant.robot.R_TW.T @ np.asarray(plant.environment.normal, float)
    # measured 5998 N/m (6.0× the configured 1000 N/m, at timeconst 0.1 s); the law's own
    # f/r at the deepest level 5849 N/m, 2.5 % off (the law is not linear in depth)
    assert 3000 < k_id < 12000
    assert k_id == pytest.approx(_law_stiffness(plant.model, s.q0, n_w, force), rel=0.05)
    depth, push = press_curve(plant.model, s.q0, n_w, force)
    assert fitted_stiffness(depth, push) == k_id
    assert push == pytest.approx(force * np.array([0.25, 0.5, 0.75, 1.0]), rel=1e-3)
    theta0 = s.controller.theta0          # [m̂1, m̂1/k̂_e, m̂2, m̂2/k̂_e], read back
    assert theta0[0::2] / theta0[1::2] == pytest.approx([k_id, k_id], rel=1e-12)
    cal = sc.setup(sc.config, "mujoco").controller.theta0
    assert cal[0::2] / cal[1::2] == pytest.approx([800.0, 800.0])      # 0.8 × true, as told


def test_the_comparisons_paper_c_is_told_the_identified_stiffness():
    from forcelab import comparison

    s = comparison.scenario("wall-slide-2dof", "robust-hybrid").setup(None, "mujoco-native")
    theta0 = s.controller.theta0
    k_id = s.plant.identified_stiffness(s.q0, 2.0)       # f_d = 1 + sin t: 2 N at its peak
    assert theta0[0::2] / theta0[1::2] == pytest.approx([k_id, k_id], rel=1e-5)


def test_friction_acts_while_sliding():
    # baseline/impedance-wall, 1 s: the tool slides along y; the tangential force is on
    # the cone (|f_t| = μ f_n, μ = 0.5) while in contact and sliding; none on the calibrated
    # (frictionless) wall
    t, f, res = _normal_force("baseline/impedance-wall", "mujoco-native", 1.0)
    xd = np.gradient(res.signals["x"][:, 1], t)
    sliding = (f[:, 0] > 0.2) & (np.abs(xd) > 0.05)
    assert sliding.sum() > 100
    ratio = np.abs(f[sliding, 1]) / f[sliding, 0]
    assert np.median(ratio) == pytest.approx(0.5, rel=0.05)
    assert np.all(ratio < 0.5 * 1.01)
    assert np.all(np.sign(f[sliding, 1]) == np.sign(xd[sliding]))   # it opposes the tool
    _, f_cal, _ = _normal_force("baseline/impedance-wall", "mujoco", 1.0)
    assert np.abs(f_cal[:, 1]).max() == 0.0


def test_stated_parameters_reach_mujoco():
    _, s = _sat_native()
    m = s.plant.model
    wall = m.geom("wall").id
    assert tuple(m.geom_solref[wall]) == (0.1, 1.0)          # Paper C's arm: 0.1 s
    assert tuple(m.geom_solimp[wall]) == NATIVE_SOLIMP
    assert m.geom_friction[wall, 0] == 0.5 and m.geom_condim[wall] == 3
    import mujoco

    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    panda = catalog.get("panda-press/impedance").setup(None, "mujoco-native").plant.model
    assert panda.geom_size[panda.geom("ee_ball").id, 0] == 0.015
    assert tuple(panda.geom_solref[panda.geom("wall").id]) == (0.02, 1.0)   # MuJoCo's default


def test_rigid_constraints_get_mujocos_default_softness_and_the_human_is_unchanged():
    cal = catalog.get("zhou/config-a").setup(None, "mujoco").plant
    nat = catalog.get("zhou/config-a").setup(None, "mujoco-native").plant
    assert tuple(nat.model.eq_solref[0]) == (0.02, 1.0)
    assert tuple(nat.model.eq_solimp[0, :3]) == (0.9, 0.95, 0.001)
    assert cal.model.eq_solref[0, 0] < 0.001 and not nat.identifies_contact
    human = catalog.get("huang/subject-1").setup(None, "mujoco-native").plant
    assert human._kind == "applied" and not human.identifies_contact
    with pytest.raises(ValueError, match="only the native contact of a wall"):
        human.identified_stiffness(np.zeros(2), 1.0)


def test_every_claim_gets_a_column_and_a_verdict_under_the_native_condition():
    assert (NATIVE, "-realistic", "mujoco-native") in CONDITIONS
    assert HEADER[-2:] == [f"{NATIVE}: measured", f"{NATIVE}: verdict"]
    from forcelab.studies.robust_hybrid.report import CLAIMS

    claim = next(c for c in CLAIMS if c.id == "C-sat-force-bound")

    class Short:            # the claim's own scenario, 3 s (the full 12 s is too slow here)
        def __init__(self, name):
            self.sc = catalog.get(name)

        def run(self, over, plant, progress=None):
            return self.sc.run({**(over or {}), "sim.duration": 3.0, "task.transient": 2.0,
                                "task.final_window": 1.0}, plant)

    names = [*claim.runs, *(r + "-realistic" for r in claim.runs)]
    runs = RunCache({n: Short(n) for n in names})
    row = claims_table([claim], runs, plant="mujoco-native")[0]
    assert row[-1] in VERDICTS and row[-2] and not any(row[5:-2])
    out = judge(claim, lambda r: runs(r, "mujoco-native"))      # the exact twin too
    assert out.verdict in VERDICTS and np.isfinite(out.values["faithful"])


def test_an_unknown_plant_is_refused_by_name():
    with pytest.raises(ValueError, match="unknown plant 'mujoco-nativ'.*mujoco-native"):
        make_plant("mujoco-nativ", None, None, PlantConfig())
    with pytest.raises(ValueError, match="unknown plant"):
        forcelab.run("baseline/impedance-wall", {"sim.duration": 0.01}, plant="native")
    res = CliRunner().invoke(app, ["run", "baseline/impedance-wall", "--plant", "mujoko"])
    assert res.exit_code != 0 and "mujoco-native" in res.output
    with pytest.raises(ValueError, match="timeconst"):
        NativeContact(timeconst=0.0)
