"""The :class:`PlanarTask`: x, y [m] and yaw [rad] of a frame of a planar arm (motion in the
world x-y plane, joints about z).

Value (3): x, y and yaw = atan2(R10, R00). Difference: [x_b - x_a, y_b - y_a,
wrap(yaw_b - yaw_a)] with wrap(a) = atan2(sin a, cos a) in (-pi, pi] (the planar case of the
pose task's log3(R_b R_a^T): for rotations about z it is the wrapped yaw difference). Jacobian
and drift: rows x, y and the angular z of the LOCAL_WORLD_ALIGNED frame Jacobian (yaw' = omega_z
for a rotation about z). The yaw reference goes from ``yaw_start`` to ``yaw_end`` on the path's
own arc-length profile (constant when equal).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.errors import TaskError
from ikopt.model.robot import Robot
from ikopt.task.base import Task, TaskReference
from ikopt.task.trajectory import Trajectory

_ROWS = (0, 1, 5)


@dataclass(frozen=True, eq=False)
class PlanarTask(Task):
    """The frame's x, y follow ``trajectory`` (2-D) and its yaw goes from ``yaw_start`` to
    ``yaw_end`` [rad] on the trajectory's profile."""

    trajectory: Trajectory
    yaw_start: float
    yaw_end: float | None = None
    frame: str | None = None
    orientation_rows = 1

    def __post_init__(self) -> None:
        if self.trajectory.dim != 2:
            raise TaskError(
                f"planar task: the trajectory has {self.trajectory.dim} coordinates, expected 2"
            )
        if self.yaw_end is None:
            object.__setattr__(self, "yaw_end", float(self.yaw_start))

    @property
    def dim(self) -> int:
        return 3

    @property
    def value_size(self) -> int:
        return 3

    @property
    def closed(self) -> bool:
        return self.trajectory.closed and self.yaw_end == self.yaw_start

    def signature(self) -> tuple:
        return ("planar", self.frame)

    def _fraction(self, s, L):
        return s / L if L > 0 else 0 * s

    def reference(self, t) -> TaskReference:
        s = self.trajectory.sample(t)
        arc, sd, sdd = self.trajectory.profile(s.t)
        L, turn = self.trajectory.length, self.yaw_end - self.yaw_start
        yaw = self.yaw_start + turn * self._fraction(arc, L)
        return TaskReference(
            t=s.t,
            value=np.column_stack([s.x, yaw]),
            velocity=np.column_stack([s.xd, turn * self._fraction(sd, L)]),
            acceleration=np.column_stack([s.xdd, turn * self._fraction(sdd, L)]),
        )

    def symbolic_reference(self, t) -> tuple:
        x, xd, xdd = self.trajectory.symbolic(t)
        arc, sd, sdd = self.trajectory.profile.symbolic(t)
        L, turn = self.trajectory.length, self.yaw_end - self.yaw_start
        return (
            ca.vertcat(x, self.yaw_start + turn * self._fraction(arc, L)),
            ca.vertcat(xd, turn * self._fraction(sd, L)),
            ca.vertcat(xdd, turn * self._fraction(sdd, L)),
        )

    def difference(self, a, b):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        d = b[..., 2] - a[..., 2]
        return np.concatenate([b[..., :2] - a[..., :2], np.arctan2(np.sin(d), np.cos(d))[..., None]],
                              axis=-1)  # fmt: skip

    def symbolic_value(self, frame, q):
        p, R = frame.placement(q)
        return ca.vertcat(p[0], p[1], ca.atan2(R[1, 0], R[0, 0]))

    def symbolic_difference(self, a, b):
        d = b[2] - a[2]
        return ca.vertcat(b[:2] - a[:2], ca.atan2(ca.sin(d), ca.cos(d)))

    def select(self, frame_rows):
        if isinstance(frame_rows, np.ndarray):
            return frame_rows[list(_ROWS)]
        return frame_rows[list(_ROWS), :]

    value_from_placement = True

    def placement_value(self, M) -> np.ndarray:
        R = M.rotation
        return np.array([M.translation[0], M.translation[1], np.arctan2(R[1, 0], R[0, 0])])

    def value(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        return self.placement_value(robot.frame_placement(q, self.frame))

    def reference_points(self, t, anchor=None) -> np.ndarray:
        x = self.trajectory.sample(t).x
        out = np.zeros((len(x), 3))
        if anchor is not None:
            out[:] = np.asarray(anchor, dtype=float)
        out[:, :2] = x
        return out

    def describe(self) -> dict:
        return {**super().describe(), "space": "planar", "yaw_start_rad": self.yaw_start,
                "yaw_end_rad": self.yaw_end}  # fmt: skip
