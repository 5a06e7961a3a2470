"""YAML names of the task spaces (``task.space``) and how each builds its :class:`Task` from the
task section. Adding a task space to the YAML language is one :func:`register_task_space` call
(from user code too); the library itself knows tasks only as objects."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import NoReturn

import numpy as np

from ikopt.config.parse import Reader
from ikopt.errors import IkoptError
from ikopt.model.robot import Robot
from ikopt.task import (
    ConstantOrientation,
    PlanarTask,
    PoseTask,
    PositionAxisTask,
    PositionTask,
    SlerpOrientation,
    SplineOrientation,
    Task,
    Trajectory,
    Waypoints,
)
from ikopt.task.orientation import OrientationReference


@dataclass(frozen=True)
class TaskInput:
    """What the problem file's task section gives a task space's builder.

    ``trajectory``: the path of the task's position coordinates [m] on the world ``axes``
    (the space's :attr:`TaskSpaceEntry.axes`); ``frame``: the frame that tracks it (None: the
    end effector); ``spec``: the whole task section (a ``TaskYaml``: read space-specific keys
    such as ``axis`` from it); for a space with an orientation, the start and end rotations
    (3 x 3, ``end_rotation`` None for a constant orientation) or the ``waypoints`` file's."""

    trajectory: Trajectory
    axes: tuple[int, ...]
    frame: str | None
    spec: object
    reader: Reader
    start_rotation: np.ndarray | None = None
    end_rotation: np.ndarray | None = None
    waypoints: Waypoints | None = None

    def fail(self, key: str, value, reason: str) -> NoReturn:
        """Fail naming ``task.KEY = VALUE`` in the problem file."""
        self.reader.fail(f"task.{key}", value, reason)

    @functools.cached_property
    def orientation(self) -> OrientationReference:
        """The orientation reference: the waypoints' spline, else constant at the start rotation
        or the slerp from it to the end rotation on the path's profile."""
        if self.waypoints is not None:
            return SplineOrientation(self.waypoints)
        if self.end_rotation is None:
            return ConstantOrientation(self.start_rotation)
        return SlerpOrientation(self.start_rotation, self.end_rotation, self.trajectory.profile)


def _spatial_axes(robot: Robot) -> tuple[int, ...]:
    return (0, 1, 2)


@dataclass(frozen=True)
class TaskSpaceEntry:
    """A YAML task space: ``build`` makes the task from a :class:`TaskInput`; ``axes`` gives
    the world axes of the path's coordinates on a robot (x, y, z by default); ``orientation``
    says whether the space reads the orientation keys (``orientation``, ``end_orientation``,
    the waypoints' rotations; a space without one refuses them)."""

    build: Callable[[TaskInput], Task]
    axes: Callable[[Robot], tuple[int, ...]] = _spatial_axes
    orientation: bool = True


#: YAML ``task.space`` name -> its entry.
TASK_SPACES: dict[str, TaskSpaceEntry] = {}


def register_task_space(
    name: str,
    build: Callable[[TaskInput], Task],
    axes: Callable[[Robot], tuple[int, ...]] | None = None,
    orientation: bool = True,
) -> None:
    """Make a task space available in problem YAML files as ``task.space: NAME``.

    ``build(inp)`` returns the :class:`~ikopt.task.Task` for a :class:`TaskInput`;
    ``axes(robot)`` the world axes (indices of x, y, z) its path runs on (default all three);
    ``orientation``: whether it takes the task section's orientation keys."""
    if not name or not isinstance(name, str):
        raise IkoptError(f"register_task_space: name = {name!r}: expected a non-empty string")
    if not callable(build):
        raise IkoptError(f"register_task_space: {name}: build = {build!r}: expected a callable")
    TASK_SPACES[name] = TaskSpaceEntry(build, axes or _spatial_axes, orientation)


def task_space(name: str, reader: Reader) -> TaskSpaceEntry:
    """The entry of ``task.space = name``; an unknown name fails naming the key."""
    if name not in TASK_SPACES:
        reader.fail("task.space", name, f"unknown task space (known: {', '.join(TASK_SPACES)})")
    return TASK_SPACES[name]


def _axis(inp: TaskInput) -> tuple[float, float, float]:
    axis = inp.spec.axis
    if not np.all(np.isfinite(axis)) or np.linalg.norm(axis) == 0:
        inp.fail("axis", list(axis), "expected a nonzero vector")
    return axis


def _position(inp: TaskInput) -> Task:
    if inp.waypoints is not None and len(inp.axes) != 3:
        inp.fail("space", inp.spec.space, "waypoints are 3-D positions")
    return PositionTask(trajectory=inp.trajectory, axes=inp.axes, frame=inp.frame)


def _pose(inp: TaskInput) -> Task:
    return PoseTask(inp.trajectory, inp.orientation, inp.frame)


def _position_axis(inp: TaskInput) -> Task:
    return PositionAxisTask(inp.trajectory, inp.orientation, _axis(inp), inp.frame)


def _yaw(R: np.ndarray) -> float:
    return float(np.arctan2(R[1, 0], R[0, 0]))


def _planar(inp: TaskInput) -> Task:
    if inp.waypoints is not None:
        inp.fail("space", inp.spec.space, "waypoints are spatial poses")
    yaw1 = None if inp.end_rotation is None else _yaw(inp.end_rotation)
    return PlanarTask(inp.trajectory, _yaw(inp.start_rotation), yaw1, inp.frame)


register_task_space(
    "position", _position, axes=lambda robot: robot.task_space.rows, orientation=False
)
register_task_space("pose", _pose)
register_task_space("position_axis", _position_axis)
register_task_space("planar", _planar, axes=lambda robot: (0, 1))
