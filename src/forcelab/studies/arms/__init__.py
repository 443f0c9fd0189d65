"""Real arms: the task-space controllers on the Franka Panda and the UR5 (table press)."""
