"""Export a serial :class:`RobotModel` to MuJoCo's MJCF, for cross-checks and MuJoCo plants.

Each Pinocchio joint becomes a MuJoCo body at the same placement with a hinge (or slide)
joint on the same axis and the same inertial parameters, so ``mj_fullM`` and ``qfrc_bias``
are an independent route to ``M(q)`` and ``C(q, v) v + G(q)``. The end effector is a site
``ee``. MuJoCo rejects singular body inertias, so principal moments are floored at
``1e-9`` kg m² (a thin rod's axial moment, which a planar arm never excites).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

_MIN_INERTIA = 1e-9


def _vec(a) -> str:
    return " ".join(f"{float(x):.12g}" for x in np.ravel(a))


def _quat(R) -> str:
    q = pin.Quaternion(R)
    return _vec([q.w, q.x, q.y, q.z])


def to_mjcf(robot, timestep: float = 1e-3, integrator: str = "RK4") -> str:
    """MJCF text of ``robot`` (fixed base, serial chain of 1-DOF joints, no contacts)."""
    model = robot.model
    g = model.gravity.linear
    lines = [f'<mujoco model="{robot.name}">',
             f'  <option timestep="{timestep}" gravity="{_vec(g)}" integrator="{integrator}"/>',
             '  <worldbody>']
    ee = model.frames[robot.ee_id]
    depth = 0
    for i in range(1, model.njoints):
        if model.parents[i] != i - 1:
            raise ValueError("to_mjcf supports serial chains only")
        jm = model.joints[i].extract() if hasattr(model.joints[i], "extract") else model.joints[i]
        kind = "slide" if "Prismatic" in model.joints[i].shortname() else "hinge"
        axis = np.asarray(getattr(jm, "axis", None) if hasattr(jm, "axis") else
                          _axis_from_name(model.joints[i].shortname()), float)
        M = model.jointPlacements[i]
        I = model.inertias[i]
        w, V = np.linalg.eigh(I.inertia)
        w = np.maximum(w, _MIN_INERTIA)
        Ifull = V @ np.diag(w) @ V.T
        ind = "  " * (depth + 2)
        lo, hi = model.lowerPositionLimit[i - 1], model.upperPositionLimit[i - 1]
        lines += [f'{ind}<body name="link{i}" pos="{_vec(M.translation)}" quat="{_quat(M.rotation)}">',
                  f'{ind}  <joint name="{model.names[i]}" type="{kind}" axis="{_vec(axis)}" '
                  f'range="{lo:.9g} {hi:.9g}" limited="false"/>',
                  f'{ind}  <inertial pos="{_vec(I.lever)}" mass="{max(I.mass, _MIN_INERTIA):.12g}" '
                  f'fullinertia="{_vec([Ifull[0, 0], Ifull[1, 1], Ifull[2, 2], Ifull[0, 1], Ifull[0, 2], Ifull[1, 2]])}"/>']
        if i == ee.parentJoint:
            lines.append(f'{ind}  <site name="ee" pos="{_vec(ee.placement.translation)}"/>')
        depth += 1
    for d in range(depth, 0, -1):
        lines.append("  " * (d + 1) + "</body>")
    lines += ['  </worldbody>']
    lines += ['  <actuator>'] + [f'    <motor joint="{model.names[i]}" gear="1"/>'
                                 for i in range(1, model.njoints)] + ['  </actuator>', '</mujoco>']
    return "\n".join(lines)


def _axis_from_name(short: str):
    for key, ax in (("RX", (1, 0, 0)), ("RY", (0, 1, 0)), ("RZ", (0, 0, 1)),
                    ("PX", (1, 0, 0)), ("PY", (0, 1, 0)), ("PZ", (0, 0, 1))):
        if short.endswith(key):
            return ax
    raise ValueError(f"cannot export joint type {short} to MJCF")


def mujoco_model(robot, **kw):
    """A compiled ``mujoco.MjModel`` of ``robot``."""
    import mujoco

    return mujoco.MjModel.from_xml_string(to_mjcf(robot, **kw))
