"""The :class:`PositionTask`: the world position of a frame, on some of the world axes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ikopt.errors import TaskError
from ikopt.model.robot import Robot
from ikopt.task.base import Task
from ikopt.task.trajectory import Trajectory

_AXES = "xyz"


@dataclass(frozen=True, eq=False)
class PositionTask(Task):
    """The frame's origin follows ``trajectory`` on the world ``axes`` (indices of x, y, z).

    Values are positions [m] on those axes; the error is ``p(q) - p_ref`` [m] and the Jacobian
    the rows of the world-aligned linear frame Jacobian [m/rad]. A planar arm's task is
    ``axes=(0, 1)``; a spatial position task ``(0, 1, 2)``. Its value size, reference and
    difference are :class:`~ikopt.task.Task`'s defaults (a vector space on the trajectory).
    """

    trajectory: Trajectory
    axes: tuple[int, ...] = (0, 1, 2)
    frame: str | None = None

    def __post_init__(self) -> None:
        axes = tuple(int(a) for a in self.axes)
        if not axes or len(set(axes)) != len(axes) or not set(axes) <= {0, 1, 2}:
            raise TaskError(f"position task: axes = {list(self.axes)}: expected distinct 0, 1, 2")
        object.__setattr__(self, "axes", axes)
        if self.trajectory.dim != len(axes):
            raise TaskError(
                f"position task: the trajectory has {self.trajectory.dim} coordinates but the "
                f"task has {len(axes)} axes ({self.axis_names})"
            )

    @property
    def axis_names(self) -> str:
        return "".join(_AXES[a] for a in self.axes)

    @property
    def dim(self) -> int:
        return len(self.axes)

    def signature(self) -> tuple:
        return ("position", self.axes, self.frame)

    def symbolic_value(self, frame, q):
        return frame.placement(q)[0][list(self.axes)]

    def select(self, frame_rows):
        rows = list(self.axes)
        if isinstance(frame_rows, np.ndarray):
            return frame_rows[rows]
        return frame_rows[rows, :]  # CasADi: rows of a matrix, or entries of a column

    value_from_placement = True

    def placement_value(self, M) -> np.ndarray:
        return M.translation[list(self.axes)].copy()

    def value(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        return self.placement_value(robot.frame_placement(q, self.frame))

    def reference_points(self, t, anchor=None) -> np.ndarray:
        x = self.trajectory.sample(t).x
        out = np.zeros((len(x), 3))
        if anchor is not None:  # the axes the task leaves free, at the anchor's coordinates
            out[:] = np.asarray(anchor, dtype=float)
        out[:, list(self.axes)] = x
        return out

    def describe(self) -> dict:
        return {**super().describe(), "space": "position", "axes": self.axis_names}
