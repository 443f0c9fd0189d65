"""Plants: the true systems controllers act on."""

from forcelab.plants.friction import JointFriction, SinusoidalDisturbance
from forcelab.plants.model_plant import ModelPlant

__all__ = ["ModelPlant", "JointFriction", "SinusoidalDisturbance"]
