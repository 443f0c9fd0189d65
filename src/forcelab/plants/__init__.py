"""Plants: the true systems controllers act on (``MujocoPlant`` loads MuJoCo on first use)."""

from forcelab.plants.friction import JointFriction, SinusoidalDisturbance
from forcelab.plants.model_plant import ModelPlant

__all__ = ["JointFriction", "ModelPlant", "MujocoPlant", "SinusoidalDisturbance"]


def __getattr__(name):
    if name == "MujocoPlant":
        from forcelab.plants.mujoco_plant import MujocoPlant

        return MujocoPlant
    raise AttributeError(f"module 'forcelab.plants' has no attribute {name!r}")
