"""Tasks shared by several studies and the comparison: the robot, environment, reference and
start of a job (:mod:`~forcelab.tasks.wall`, :mod:`~forcelab.tasks.contact`,
:mod:`~forcelab.tasks.surface`, :mod:`~forcelab.tasks.press`)."""
