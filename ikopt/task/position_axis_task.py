"""The :class:`PositionAxisTask`: a frame's position and the direction of one of its axes (5-D):
a tool (torch, spray nozzle, glue gun) whose spin about its own axis is free.

Representation:

* value (6): the frame's world position p [m] and the world direction d = R a (unit) of the
  tool axis a (given in the frame);
* tangent basis of the direction sphere at d: U(d) = [u1 u2] with u1 = (h x d) / |h x d|,
  u2 = d x u1, for a fixed world helper axis h chosen once per task as the world axis farthest
  from every reference direction (the basis is smooth wherever d is not parallel to h);
* difference ``a (-) b`` = [p_b - p_a; U(m)^T phi(d_a, d_b)] (5), where phi(d_a, d_b) =
  theta / sin(theta) (d_a x d_b) is the rotation vector of the smallest rotation taking d_a to
  d_b (theta the angle between them, theta / sin(theta) the smooth g of
  :mod:`ikopt.task.rotation`) and m = (d_a + d_b) / |d_a + d_b| the direction halfway: phi is
  orthogonal to m, so its two coordinates in U(m) lose nothing, and the midpoint basis makes
  the difference antisymmetric (a central difference of reference values is then a
  second-order estimate of the tangent velocity);
* Jacobian: [J_v; U(d(q))^T J_w] (5 x nv) from the LOCAL_WORLD_ALIGNED frame Jacobian: the
  angular velocity components orthogonal to the tool axis (the spin about it, the free
  rotation, maps to zero). Along a motion with d(q(t)) on the reference, the error's angular
  part changes at U^T (omega - omega_ref), as for the pose task; the reference's tangent
  velocity is U(d_ref)^T omega_ref and its acceleration d/dt of that, with d_ref' =
  omega_ref x d_ref;
* drift: d/dt(U(d)^T J_w qd) at qdd = 0 = U(d)^T (dJ_w/dt qd) + (dU/dt)^T omega.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.errors import TaskError
from ikopt.model.robot import Robot
from ikopt.task import rotation
from ikopt.task.base import Task, TaskReference
from ikopt.task.orientation import OrientationReference
from ikopt.task.trajectory import Trajectory


def basis(d: np.ndarray, h: np.ndarray) -> np.ndarray:
    """U(d) (..., 3, 2) for unit directions d (..., 3) and helper axis h (3)."""
    n = np.cross(h, d)
    u1 = n / np.linalg.norm(n, axis=-1, keepdims=True)
    return np.stack([u1, np.cross(d, u1)], axis=-1)


def tangent_rates(d, omega, omega_dot, h) -> tuple[np.ndarray, np.ndarray]:
    """The tangent velocity U(d)^T omega (..., 2) and its time derivative (..., 2) of a direction
    d (..., 3) turning with angular velocity omega and acceleration omega_dot (..., 3)."""
    d_dot = np.cross(omega, d)
    n = np.cross(h, d)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    u1 = n / norm
    n_dot = np.cross(h, d_dot)
    u1_dot = (n_dot - u1 * np.sum(u1 * n_dot, axis=-1, keepdims=True)) / norm
    u2 = np.cross(d, u1)
    u2_dot = np.cross(d_dot, u1) + np.cross(d, u1_dot)
    v = np.stack([np.sum(u1 * omega, -1), np.sum(u2 * omega, -1)], axis=-1)
    a = np.stack(
        [
            np.sum(u1_dot * omega + u1 * omega_dot, -1),
            np.sum(u2_dot * omega + u2 * omega_dot, -1),
        ],
        axis=-1,
    )
    return v, a


def sx_basis(d, h: np.ndarray):
    """Symbolic U(d) (3 x 2)."""
    hh = ca.DM(h)
    n = ca.cross(hh, d)
    u1 = n / ca.norm_2(n)
    return ca.horzcat(u1, ca.cross(d, u1))


def direction_difference(da: np.ndarray, db: np.ndarray) -> np.ndarray:
    """phi(d_a, d_b) (..., 3) [rad]: the smallest rotation vector taking d_a to d_b."""
    c = np.cross(da, db)
    x = 1.0 - np.clip(np.sum(da * db, axis=-1), -1.0, 1.0)
    return rotation.theta_over_sin(x)[..., None] * c


def helper_axis(directions: np.ndarray) -> np.ndarray:
    """The world axis (3) whose largest |cosine| with the directions (N, 3) is smallest."""
    worst = np.max(np.abs(directions), axis=0)
    h = np.zeros(3)
    h[int(np.argmin(worst))] = 1.0
    return h


@dataclass(frozen=True, eq=False)
class PositionAxisTask(Task):
    """The frame's origin follows ``trajectory`` and its ``axis`` (in the frame, [-]) points
    along ``orientation`` applied to it: d_ref = R_ref axis (the reference's spin about the
    axis is ignored)."""

    trajectory: Trajectory
    orientation: OrientationReference
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    frame: str | None = None
    helper: tuple[float, float, float] | None = None
    orientation_rows = 2

    def __post_init__(self) -> None:
        if self.trajectory.dim != 3:
            raise TaskError(
                f"position_axis task: the trajectory has {self.trajectory.dim} coordinates, "
                "expected 3 (x, y, z)"
            )
        a = np.asarray(self.axis, dtype=float)
        if a.shape != (3,) or not np.isfinite(a).all() or np.linalg.norm(a) == 0:
            raise TaskError(
                f"position_axis task: axis = {list(self.axis)}: expected a nonzero 3-vector"
            )
        object.__setattr__(self, "axis", tuple(float(v) for v in a / np.linalg.norm(a)))
        if self.helper is None:
            t = np.linspace(0.0, self.duration, 201)
            d = self.orientation.sample(t).R @ np.asarray(self.axis)
            object.__setattr__(self, "helper", tuple(helper_axis(d)))

    @property
    def dim(self) -> int:
        return 5

    @property
    def value_size(self) -> int:
        return 6

    @property
    def closed(self) -> bool:
        return self.trajectory.closed and self.orientation.closed

    def signature(self) -> tuple:
        return ("position_axis", self.axis, self.helper, self.frame)

    def reference(self, t) -> TaskReference:
        s = self.trajectory.sample(t)
        o = self.orientation.sample(t)
        d = o.R @ np.asarray(self.axis)
        v, a = tangent_rates(d, o.omega, o.omega_dot, np.asarray(self.helper))
        return TaskReference(
            t=s.t,
            value=np.concatenate([s.x, d], axis=1),
            velocity=np.concatenate([s.xd, v], axis=1),
            acceleration=np.concatenate([s.xdd, a], axis=1),
        )

    def symbolic_reference(self, t) -> tuple:
        x, xd, xdd = self.trajectory.symbolic(t)
        R, w, _ = self.orientation.symbolic(t)
        d = R @ ca.DM(self.axis)
        v = sx_basis(d, np.asarray(self.helper)).T @ w
        return ca.vertcat(x, d), ca.vertcat(xd, v), ca.vertcat(xdd, ca.jacobian(v, t))

    def difference(self, a, b):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        phi = direction_difference(a[..., 3:6], b[..., 3:6])
        mid = a[..., 3:6] + b[..., 3:6]
        U = basis(mid / np.linalg.norm(mid, axis=-1, keepdims=True), np.asarray(self.helper))
        return np.concatenate([b[..., :3] - a[..., :3], (phi[..., None, :] @ U)[..., 0, :]], -1)

    def symbolic_value(self, frame, q):
        p, R = frame.placement(q)
        return ca.vertcat(p, R @ ca.DM(self.axis))

    def symbolic_difference(self, a, b):
        da, db = a[3:6], b[3:6]
        x = 1.0 - ca.dot(da, db)
        phi = rotation.sx_theta_over_sin(x) * ca.cross(da, db)
        mid = (da + db) / ca.norm_2(da + db)
        return ca.vertcat(b[:3] - a[:3], sx_basis(mid, np.asarray(self.helper)).T @ phi)

    def select(self, frame_rows):
        raise NotImplementedError("a position_axis task's rows depend on the configuration")

    def _sx_velocity(self, frame, q, qd):
        """The task velocity [v; U(d)^T omega] (5) of the frame's world-aligned velocity."""
        _, R = frame.placement(q)
        v = frame.velocity(q, qd)
        U = sx_basis(R @ ca.DM(self.axis), np.asarray(self.helper))
        return ca.vertcat(v[:3], U.T @ v[3:])

    def symbolic_jacobian(self, frame, q):
        qd = ca.SX.sym("qd", frame.velocity.size1_in(1))
        return ca.jacobian(self._sx_velocity(frame, q, qd), qd)

    def symbolic_drift(self, frame, q, qd):
        # d/dt of the angular rows at qdd = 0 is their directional derivative along qd
        angular = self._sx_velocity(frame, q, qd)[3:]
        return ca.vertcat(frame.drift(q, qd)[:3], ca.jtimes(angular, q, qd))

    def jacobian(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        J = robot.frame_jacobian(q, self.frame)
        U = basis(self._direction(robot, q), np.asarray(self.helper))
        return np.vstack([J[:3], U.T @ J[3:]])

    def drift(self, robot: Robot, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        J = robot.frame_jacobian(q, self.frame)
        acc = robot.frame_drift(q, qd, self.frame)
        _, a = tangent_rates(
            self._direction(robot, q), J[3:] @ qd, acc[3:], np.asarray(self.helper)
        )
        return np.concatenate([acc[:3], a])

    def _direction(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        return robot.frame_placement(q, self.frame).rotation @ np.asarray(self.axis)

    def value(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        M = robot.frame_placement(q, self.frame)
        return np.concatenate([M.translation, M.rotation @ np.asarray(self.axis)])

    def reference_points(self, t, anchor=None) -> np.ndarray:
        return self.trajectory.sample(t).x

    def describe(self) -> dict:
        return {**super().describe(), "space": "position_axis", "axis": list(self.axis),
                "orientation": self.orientation.describe()}  # fmt: skip
