"""A forcelab plant behind the robot link's interface (:mod:`forcelab.hardware.link`): the
hardware loop run offline, for unit tests and rehearsals, without libfranka.

:class:`PlantLink` behaves as the FR3 does where the loop can tell: it adds gravity from
its own (true) model to the torque it is sent, clips to the efforts, reports ``O_T_EE`` from
its kinematics, the measured link torques with gravity in them, and the external wrench it
feels as ``O_F_ext`` (the plant's true contact force, turned into the wrench on the robot:
:data:`forcelab.hardware.loop.ROBOT_WRENCH_SIGN`), and steps its plant one period per
command. Its :attr:`plant` keeps the true signals a test grades the loop by.
"""

from __future__ import annotations

import numpy as np

from forcelab.hardware.link import RobotSample

_G = np.array([0.0, 0.0, -9.81])


class _Model:
    def __init__(self, robot):
        self.robot = robot

    def mass(self, sample):
        return self.robot.mass_matrix(sample.q) - np.diag(np.asarray(self.robot.model.armature,
                                                                      float))

    def gravity(self, sample):
        return self.robot.gravity(sample.q)


class PlantLink:
    """``plant`` (a :class:`~forcelab.plants.ModelPlant`, at its current state, or reset to
    ``q0``) driven at ``dt`` per command; ``wrench``: report the contact as the robot's
    external-wrench estimate (else zeros, as franky-sim does)."""

    def __init__(self, plant, q0=None, dt: float = 1e-3, wrench: bool = True):
        self.plant, self.dt, self.wrench = plant, dt, wrench
        self.robot = plant.robot
        if q0 is not None:
            plant.reset(np.asarray(q0, float))
        self._u = np.zeros(plant.nq)
        self.time = 0.0
        self.sent = []            # every command written (gravity excluded)

    def _sample(self) -> RobotSample:
        truth = self.plant.observe(self._u)
        x, R, _ = self.robot.pose(truth.q)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, x
        f = np.zeros(6)
        if self.wrench:
            f[:3] = -truth.f_contact          # the wrench on the robot (the robot's sign)
        return RobotSample(self.time, truth.q.copy(), truth.v.copy(), truth.tau_joint.copy(),
                           T, f, 1.0, _G.copy())

    def read(self) -> RobotSample:
        return self._sample()

    def vendor_model(self):
        return _Model(self.robot)

    def start(self):
        return _Control(self)

    def close(self) -> None:
        pass


class _Control:
    def __init__(self, link: PlantLink):
        self.link = link
        self.finished = False

    def read(self):
        return self.link._sample(), self.link.dt

    def write(self, tau) -> None:
        link = self.link
        tau = np.asarray(tau, float)
        link.sent.append(tau.copy())
        q = link.plant.observe(link._u).q
        effort = link.robot.limits.effort
        link._u = np.clip(tau + link.robot.gravity(q), -effort, effort)   # the robot adds it
        link.plant.step(link._u, link.dt, 1)
        link.time += link.dt

    def finish(self) -> None:
        self.finished = True
