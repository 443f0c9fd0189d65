"""The model plant: energy conservation, spring-wall equilibrium, KKT constraint force, RK4."""

import numpy as np
import pytest

from forcelab import robots, simulate
from forcelab.controllers.base import Controller
from forcelab.environments import FreeSpace, HolonomicConstraint, SpringWall
from forcelab.plants import JointFriction, ModelPlant
from forcelab.references import TrajectoryReference
from forcelab.robots import JointModule, LinkModule, assemble


class ConstantTorque(Controller):
    def __init__(self, tau):
        super().__init__()
        self.tau = np.asarray(tau, float)

    def step(self, t, meas, ref):
        return self.tau


def point_mass_xy(mass=2.0, gravity=(0.0, -9.81, 0.0)):
    """A point mass on two prismatic joints (x, y): the plant's simplest hand-checkable arm."""
    return assemble([JointModule("x", prismatic=True, lower=-5, upper=5), LinkModule(0.0, 0.0),
                     JointModule("y", prismatic=True, lower=-5, upper=5), LinkModule(0.0, mass)],
                    gravity=gravity)


def test_unforced_arm_conserves_energy():
    r = robots.get("planar-2dof")
    plant = ModelPlant(r)             # joint 1 swings past -π: the arm declares no limit there
    plant.reset([0.3, -0.4], [1.0, -0.5])
    u = np.zeros(2)
    e0 = plant.energy()
    drift = []
    for _ in range(2000):  # 2 s at 1 kHz, RK4
        plant.step(u, 1e-3)
        drift.append(abs(plant.energy() - e0))
    assert max(drift) < 1e-6 * max(1.0, abs(e0)), max(drift)


def test_rk4_has_fourth_order_convergence():
    r = robots.get("planar-2dof")
    def final(h):
        p = ModelPlant(r)
        p.reset([0.3, -0.4], [1.0, -0.5])
        for _ in range(int(round(0.5 / h))):
            p.step(np.zeros(2), h)
        return p.y.copy()
    ref = final(1e-4)
    errs = [np.linalg.norm(final(h) - ref) for h in (0.02, 0.01, 0.005)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.6), orders


def test_mass_on_spring_wall_settles_at_stiffness_times_penetration():
    # 1-DOF prismatic mass pushed into a wall by a constant force
    arm = assemble([JointModule("x", prismatic=True, lower=-1, upper=1), LinkModule(0.0, 1.5)],
                   gravity=(0, 0, 0), task_rows=[[1.0, 0, 0]])
    wall = SpringWall([1.0], offset=0.1, stiffness=2000.0, damping=40.0)
    plant = ModelPlant(arm, wall)
    res = simulate(plant, ConstantTorque([7.0]), TrajectoryReference(), 3.0, q0=[0.0])
    depth = res.x[-1, 0] - 0.1
    assert res.f_contact[-1, 0] == pytest.approx(7.0, rel=1e-4)
    assert res.f_contact[-1, 0] == pytest.approx(2000.0 * depth, rel=1e-3)
    assert np.all(res.f_contact[res.x[:, 0] < 0.1] == 0.0)  # unilateral: no force outside


def test_kkt_force_matches_hand_derivation_on_a_floor():
    # point mass on the line y = 0 (phi = y), pushed down by -5 N and pulled by gravity:
    # m*a_y = F_y - m g - lambda with a_y = 0  =>  lambda = F_y - m g (negative: pushing down)
    m = 2.0
    arm = point_mass_xy(m)
    floor = HolonomicConstraint(lambda q: np.array([q[1]]), lambda q: np.array([[0.0, 1.0]]),
                                lambda q, v: np.zeros(1))
    plant = ModelPlant(arm, floor)
    res = simulate(plant, ConstantTorque([0.0, -5.0]), TrajectoryReference(), 0.5,
                   q0=[0.0, 0.0], v0=[0.3, 0.0])
    np.testing.assert_allclose(res.f_contact[1:, 0], -5.0 - m * 9.81, atol=1e-9)
    np.testing.assert_allclose(res.q[:, 1], 0.0, atol=1e-9)
    assert res.q[-1, 0] == pytest.approx(0.15, abs=1e-9)  # free direction moves on


def test_kkt_force_includes_centripetal_term_on_a_circle():
    # point mass on the circle x^2 + y^2 = R^2 at (R, 0) moving at speed w: lambda = m w^2 / R
    # (gravity along the tangent there). phi normalised so grad(phi) is the unit radial.
    m, R, w = 2.0, 0.8, 1.5
    arm = point_mass_xy(m)
    circle = HolonomicConstraint(lambda q: np.array([(q @ q - R**2) / (2 * R)]))  # FD Jacobians
    plant = ModelPlant(arm, circle)
    plant.reset([R, 0.0], [0.0, w])
    truth = plant.observe(np.zeros(2))
    assert truth.f_contact[0] == pytest.approx(m * w**2 / R, rel=1e-5)  # presses outward


def test_friction_and_payload_only_change_the_true_plant():
    r = robots.get("planar-2dof")
    plant = ModelPlant(r, friction=JointFriction(viscous=0.5), payload_mass=0.3)
    assert plant.robot is not r and plant.robot.data is not r.data
    assert plant.robot.mass_matrix(np.zeros(2))[0, 0] > r.mass_matrix(np.zeros(2))[0, 0]
    plant.reset([0.0, 0.0], [1.0, 0.0])
    truth = plant.observe(np.array([2.0, 0.0]))
    assert truth.tau_joint[0] == pytest.approx(2.0 - 0.5)


def test_plant_never_shares_pinocchio_data_with_the_model_it_was_given():
    r = robots.get("planar-2dof")
    plant = ModelPlant(r)                     # no payload: still its own copy
    assert plant.robot is not r
    assert plant.robot.data is not r.data and plant.robot.model is not r.model
    q = np.array([0.3, 0.7])
    np.testing.assert_array_equal(plant.robot.mass_matrix(q), r.mass_matrix(q))


@pytest.mark.parametrize("call, match", [
    (lambda: SpringWall([1.0, 0.0], 1.0, -5.0), "stiffness K_e .* must be > 0"),
    (lambda: SpringWall([0.0, 0.0], 1.0, 5.0), "normal must be non-zero"),
    (lambda: ModelPlant(robots.get("planar-2dof"), SpringWall([1, 0, 0], 1.0, 5.0)),
     "3 components but the robot's task space has 2"),
    (lambda: ModelPlant(robots.get("planar-2dof"), payload_mass=-1), "payload_mass"),
    (lambda: ModelPlant(robots.get("planar-2dof")).reset([0.0]), r"shape \(2,\)"),
    (lambda: ModelPlant(robots.get("exoskeleton-2dof")).reset([3.0, 0.0]), "joint limits"),
    (lambda: JointFriction(viscous=-1), "viscous friction"),
    (lambda: HolonomicConstraint("x"), "callable"),
])
def test_bad_input_is_rejected_clearly(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_free_space_reports_zero_force():
    r = robots.get("planar-2dof")
    plant = ModelPlant(r, FreeSpace())
    plant.reset([0.1, 0.2])
    assert np.all(plant.observe(np.zeros(2)).f_contact == 0)
