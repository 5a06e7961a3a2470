"""Tasks (what a frame must do) and the trajectories of their references."""

from ikopt.task.base import (
    Task,
    TaskDrawing,
    TaskFunctions,
    TaskNumerics,
    TaskReference,
    TaskSymbolics,
)
from ikopt.task.orientation import (
    ConstantOrientation,
    OrientationReference,
    OrientationSample,
    SlerpOrientation,
)
from ikopt.task.planar_task import PlanarTask
from ikopt.task.pose_task import PoseTask
from ikopt.task.position_axis_task import PositionAxisTask
from ikopt.task.position_task import PositionTask
from ikopt.task.profile import ConstantSpeedProfile, Profile, SmoothProfile
from ikopt.task.projection import BatchProjector, IkSolution, project, solve_ik
from ikopt.task.trajectory import Circle, Line, TaskSample, Trajectory
from ikopt.task.waypoints import SplineOrientation, SplinePath, Waypoints, read_waypoints

__all__ = [
    "BatchProjector",
    "Circle",
    "ConstantOrientation",
    "ConstantSpeedProfile",
    "IkSolution",
    "Line",
    "OrientationReference",
    "OrientationSample",
    "PlanarTask",
    "PoseTask",
    "PositionAxisTask",
    "PositionTask",
    "Profile",
    "SlerpOrientation",
    "SmoothProfile",
    "SplineOrientation",
    "SplinePath",
    "Task",
    "TaskDrawing",
    "TaskFunctions",
    "TaskNumerics",
    "TaskReference",
    "TaskSample",
    "TaskSymbolics",
    "Trajectory",
    "Waypoints",
    "project",
    "read_waypoints",
    "solve_ik",
]
