"""Every controller on every common task it can run: the comparison (issue 14).

``scenario(task, controller)`` builds the full :class:`~forcelab.scenario.Scenario` of one
pair, ``supported(task, controller)`` says why a pair does not run (``None``: it does),
``compare(tasks, controllers, plants)`` runs the matrix and ``write_comparison(out_dir,
rows)`` writes its table and one overlay figure per task. See ``docs/comparison.md``.
"""

from forcelab.comparison.registry import (CAPABILITIES, CONTROLLERS, TASKS, ControllerAdapter,
                                          Task, TaskSetup, controller_names, position_unit,
                                          scenario, supported, task_names)
from forcelab.comparison.run import ComparisonRow, compare, write_comparison

__all__ = ["CAPABILITIES", "CONTROLLERS", "TASKS", "ControllerAdapter", "Task", "TaskSetup",
           "ComparisonRow", "compare", "controller_names", "position_unit", "scenario",
           "supported", "task_names", "write_comparison"]
