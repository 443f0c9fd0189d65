"""``nominal.source = "identified"``: the controller's model identified on the true plant
before the run, as a cell identifies its arm before a task (issue 26, part 4).

:func:`identified_setup` builds a scenario's closed loop with the told model, runs
:func:`~forcelab.identification.procedure.identify_arm` on its true plant (moved into free
space, through the scenario's own sensors: a ``-realistic`` twin's are a real cell's), and
builds the loop again with the controller's links carrying the identified parameters (the
``nominal.model_file`` route, through a file of its own that lives only while the loop is
built). The identification's record is kept per process (the same configuration and plant,
the same record: it is deterministic), and its validation errors go to the run's
``meta["identification"]``. The plant is never touched, and the identified values come only
from what the recorder measured.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from forcelab.config import apply_overrides, to_dict
from forcelab.validation import choice

#: What ``nominal.source`` may say.
SOURCES = ("told", "identified")

_RECORDS: dict = {}


def source(cfg) -> str:
    """``cfg``'s ``nominal.source`` (``"told"`` where it has none), checked."""
    return choice(getattr(getattr(cfg, "nominal", None), "source", "told"), SOURCES,
                  "nominal.source")


def identified_setup(build, cfg, plant: str, label: str):
    """``build(cfg, plant)``, the closed loop on the told model, where ``cfg`` says
    ``nominal.source = "told"``; else the loop built on the identified model (see the
    module). ``ValueError`` where the section also names a ``model_file``, or the
    controller has no arm model."""
    if source(cfg) == "told":
        return with_tool_stage(build(cfg, plant), cfg, plant, label)
    if cfg.nominal.model_file:
        raise ValueError(f"nominal.source = 'identified' identifies the model itself; "
                         f"nominal.model_file = {cfg.nominal.model_file!r} gives one: set one")
    setup = build(cfg, plant)
    record = identification_record(cfg, plant, setup, label)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "identified.json"
        path.write_text(json.dumps(record))
        told = apply_overrides(cfg, {"nominal.model_file": str(path), "nominal.source": "told"})
        rebuilt = build(told, plant)
    rebuilt.meta = {**rebuilt.meta, "identification": {**record["validation"],
                                                       "condition": record["condition"],
                                                       "samples": record["samples"]}}
    return with_tool_stage(rebuilt, cfg, plant, label)


def with_tool_stage(setup, cfg, plant: str, label: str):
    """``setup`` with its sensor suite's ``stage`` set where its wrist sensor carries a tool
    (:class:`~forcelab.sensors.WristSensor`): ``sensors.tool_compensation = "identified"``,
    the tool and bias identified from static poses on the true plant
    (:func:`~forcelab.identification.procedure.identify_tool`, once per task, plant and
    configuration in a process; its fit in ``meta["tool"]``); ``"frame"``, the reading only
    turned into the task frame. Either from the controller's kinematics."""
    from forcelab.sensors import WristSensor

    sensors = setup.sensors
    if sensors is None or not isinstance(sensors.force, WristSensor):
        return setup
    from forcelab.identification.ft_sensor import ToolCompensation
    from forcelab.sections import TOOL_COMPENSATION

    robot = setup.controller.robot
    if choice(cfg.sensors.tool_compensation, TOOL_COMPENSATION,
              "sensors.tool_compensation") == "frame":
        sensors.stage = ToolCompensation(robot)
        return setup
    key = ("tool", *_key(cfg, plant, label))
    if key not in _RECORDS:
        from forcelab.identification.procedure import identify_tool

        _RECORDS[key] = identify_tool(setup.plant, sensors.force, robot, setup.q0)
    fit = _RECORDS[key]
    sensors.stage = ToolCompensation.from_fit(robot, fit)
    setup.meta = {**setup.meta, "tool": {"mass": fit.mass, "com": fit.com.tolist(),
                                         "force_bias": fit.force_bias.tolist(),
                                         "condition": fit.condition}}
    return setup


def _key(cfg, plant: str, label: str) -> tuple:
    # the controller's gains enter no identification (the experiment tracks with its own PD)
    told = {k: v for k, v in to_dict(cfg).items() if k != "controller"}
    return (label.split("/")[0], plant, json.dumps(told, sort_keys=True, default=str))


def identification_record(cfg, plant: str, setup, label: str) -> dict:
    """The ``identified.json`` record of ``setup``'s arm (identified once per task, plant
    and configuration but the controller's section, in this process)."""
    key = _key(cfg, plant, label)
    if key not in _RECORDS:
        from forcelab.identification.procedure import (identify_arm, record_of,  # scipy, cvxpy
                                                       told_robot)

        found = identify_arm(setup.plant, told_robot(setup.controller), setup.sensors,
                             setup.q0, label=label)
        _RECORDS[key] = record_of(found)
    return _RECORDS[key]
