"""The parts a plant is given, and the check that each has the interface its plant calls.

A plant steps and observes; what a job apart from that is (a MuJoCo wall's contact law, a
harmonic drive's rotors, the force of an environment MuJoCo has no model of, the model
plant's joint stops) is an object the caller may pass in, each with a small interface: the
methods the plant calls on it at construction, at reset, every physics step and at observe
(``docs/mujoco.md``, "The parts' interfaces"; ``docs/limits.md`` for the stops). A part not
passed in is today's, built from the plant's other arguments (:func:`forcelab.plants.mujoco_plant.mujoco_parts`), so the short
call sites keep working. :func:`require` refuses, at construction, a part that lacks a
method its plant will call, with a one-line message naming the argument and the methods.
"""

from __future__ import annotations

#: ``MujocoPlant(contact=...)``: a wall's contact law (``CalibratedContact``,
#: ``NativeContact``). ``tool_radius(arm)`` [m] and ``rigid_dt(physics_dt)`` (the rigid
#: constraints' stiffest step, ``None``: MuJoCo's default softness) when the scene is
#: built; ``prepare(model)`` once compiled; ``set_stiffness(model, wall, k)`` at
#: construction and whenever a wall's stiffness schedule steps; attribute ``friction``:
#: MuJoCo's own friction coefficient of the contact, ``None`` where MuJoCo's contact is
#: frictionless and the plant applies the wall's regularised Coulomb law.
CONTACT = ("tool_radius", "rigid_dt", "prepare", "set_stiffness")
#: ``MujocoPlant(rotors=...)``: a drive's motor rotors on MuJoCo (``RotorCoupling``).
#: ``bodies_xml()``, ``motors_xml(ctrl)`` when the scene is built; ``bind(model)`` once
#: compiled; ``set_state(data, q0, v0, tau0)`` at reset; ``apply(data, u)`` every physics
#: step; ``link_torque(data, u)`` and ``state(data)`` at observe; attribute ``drive``: the
#: transmission it couples (the plant's ``transmission``).
ROTORS = ("bodies_xml", "motors_xml", "bind", "set_state", "apply", "link_torque", "state")
#: ``MujocoPlant(applied=...)``: a force applied to the arm every physics step
#: (``AppliedForce``, the human arm's). ``bind(plant)`` at construction (the part may keep
#: ``plant.robot``, ``plant.nq`` and ``plant.ee_state``); ``apply(model, data, t)`` every
#: physics step, adding to ``data.qfrc_applied``; ``force(t)`` at observe where the
#: environment is one MuJoCo has no model of (the part's force is then ``Truth.f_contact``).
APPLIED = ("bind", "apply")
#: ``ModelPlant(stops=...)``: the joint stops (``JointStops``). ``bind(plant)`` at
#: construction (``plant.robot``, ``plant.monitor``, ``plant.enforce_limits``);
#: ``restart(q0)`` at reset; ``scan(y, dt)`` once per step (0 quiet, 1 near a limit, 2
#: beyond one); ``size(h, q)`` before a step near a limit; ``torque(q, v)`` (``None``: no
#: joint beyond its stop) at every RK4 stage of such a step; ``gains(h, q)`` for
#: ``plant.stop_gains``; attributes ``stops`` (the enforced ``(joint, lower, upper)``) and
#: ``watch`` (whether any limit is declared: else no step is scanned).
STOPS = ("bind", "restart", "scan", "size", "torque", "gains")


def require(part, argument: str, methods) -> object:
    """``part`` where it has every method in ``methods`` (callable attributes), else
    ``TypeError`` naming ``argument``, the part's type and what it lacks."""
    missing = [m for m in methods if not callable(getattr(part, m, None))]
    if missing:
        raise TypeError(f"{argument}={type(part).__name__}: a {argument} part needs the "
                        f"methods {', '.join(methods)}; it lacks {', '.join(missing)} "
                        f"(docs/mujoco.md, \"The parts' interfaces\")")
    return part
