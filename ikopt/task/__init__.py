"""Task trajectories of the end effector."""

from ikopt.task.profile import ConstantSpeedProfile, Profile, SmoothProfile
from ikopt.task.trajectory import Circle, Line, TaskSample, Trajectory

__all__ = [
    "Circle",
    "ConstantSpeedProfile",
    "Line",
    "Profile",
    "SmoothProfile",
    "TaskSample",
    "Trajectory",
]
