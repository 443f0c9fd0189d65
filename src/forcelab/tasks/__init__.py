"""Tasks shared by several studies: the robot, environment, reference and start of a job."""
