"""Export a serial :class:`RobotModel` to MuJoCo's MJCF, for cross-checks and MuJoCo plants.

Each Pinocchio joint becomes a MuJoCo body at the same placement with a hinge (or slide)
joint on the same axis and the same inertial parameters, so ``mj_fullM`` and ``qfrc_bias``
are an independent route to ``M(q)`` and ``C(q, v) v + G(q)`` (a joint's ``armature``, the
reflected rotor inertia, goes with it; none is written where the model has none). The end
effector is a site ``ee``. MuJoCo rejects singular body inertias, so principal moments are floored at
``1e-9`` kg m² (a thin rod's axial moment, which a planar arm never excites). The ``ee``
site carries the end-effector frame's placement, position and orientation, so MuJoCo's
``site_xmat`` is the end effector's rotation.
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


def to_mjcf(robot, timestep: float = 1e-3, integrator: str = "RK4", limits: bool = False,
            damping=None, frictionloss=None, ee_geom: str = "", world: str = "",
            extra: str = "", motors: bool = True) -> str:
    """MJCF text of ``robot`` (fixed base, serial chain of 1-DOF joints).

    Parameters
    ----------
    limits : bool
        Enforce the joint position limits as MuJoCo joint ranges (finite limits only).
    damping, frictionloss : (nq,) array_like, optional
        Joint viscous damping [N m s/rad] and dry friction [N m].
    ee_geom : str
        MJCF placed in the end effector's link (a contact geom); ``{pos}`` is replaced by the
        ``ee`` site's position in that link.
    world, extra : str
        MJCF added to ``<worldbody>`` and after it (``<equality>``, more actuators, ...).
    motors : bool
        One ``<motor>`` (gear 1, unlimited) per arm joint, in joint order.
    """
    model = robot.model
    g = model.gravity.linear
    nq = model.nv
    damping = np.zeros(nq) if damping is None else np.broadcast_to(damping, (nq,))
    frictionloss = np.zeros(nq) if frictionloss is None else np.broadcast_to(frictionloss, (nq,))
    lines = [f'<mujoco model="{robot.name}">', '  <compiler angle="radian"/>',
             f'  <option timestep="{timestep}" gravity="{_vec(g)}" integrator="{integrator}"/>',
             '  <worldbody>']
    ee = model.frames[robot.ee_id]
    rotor = np.asarray(model.armature, float)

    def armature(j) -> str:      # the reflected rotor inertia, written only where it is set
        return f' armature="{rotor[j]:.12g}"' if rotor[j] else ""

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
        limited = "true" if limits and np.isfinite(lo) and np.isfinite(hi) and hi - lo < 1e6 else "false"
        inertia = _vec([Ifull[0, 0], Ifull[1, 1], Ifull[2, 2], Ifull[0, 1], Ifull[0, 2],
                        Ifull[1, 2]])
        lines += [f'{ind}<body name="link{i}" pos="{_vec(M.translation)}" '
                  f'quat="{_quat(M.rotation)}">',
                  f'{ind}  <joint name="{model.names[i]}" type="{kind}" axis="{_vec(axis)}" '
                  f'range="{lo:.9g} {hi:.9g}" limited="{limited}" '
                  f'damping="{damping[i - 1]:.12g}" frictionloss="{frictionloss[i - 1]:.12g}"'
                  f'{armature(i - 1)}/>',
                  f'{ind}  <inertial pos="{_vec(I.lever)}" '
                  f'mass="{max(I.mass, _MIN_INERTIA):.12g}" fullinertia="{inertia}"/>']
        if i == ee.parentJoint:
            pos = _vec(ee.placement.translation)
            quat = _quat(ee.placement.rotation)       # the site frame is the ee frame
            lines.append(f'{ind}  <site name="ee" pos="{pos}" quat="{quat}"/>')
            if ee_geom:   # the link's <inertial> wins: the geom adds no mass
                lines.append(f'{ind}  ' + ee_geom.format(pos=pos))
        depth += 1
    for d in range(depth, 0, -1):
        lines.append("  " * (d + 1) + "</body>")
    lines += [world, '  </worldbody>', extra]
    if motors:
        lines += ['  <actuator>'] + [f'    <motor joint="{model.names[i]}" gear="1"/>'
                                     for i in range(1, model.njoints)] + ['  </actuator>']
    lines.append('</mujoco>')
    return "\n".join(line for line in lines if line)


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
