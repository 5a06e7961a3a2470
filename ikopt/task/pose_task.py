"""The :class:`PoseTask`: the full placement (position and orientation, 6-D) of a frame.

Representation (one for every planner):

* value (12): the frame's world position p [m] followed by its world rotation matrix R flattened
  row by row (9): a smooth, unconstrained parameter for the NLPs (no quaternion sign, no angle
  wrap);
* difference ``a (-) b`` = [p_b - p_a; log3(R_b R_a^T)] (6): position [m], then the rotation
  vector [rad] of the world-frame rotation that takes R_a to R_b (SO(3)'s logarithm, Pinocchio's
  ``log3`` numerically, :func:`ikopt.task.rotation.sx_log3` symbolically). So the error of a
  configuration is e = [p(q) - p_ref; log3(R(q) R_ref^T)], with |e[3:]| = |log3(R_ref^T R(q))|
  the angle between the two orientations;
* Jacobian: the frame's LOCAL_WORLD_ALIGNED Jacobian (6 x nv), linear rows at the frame's origin
  [m/rad] over angular rows [rad/rad]; drift: the classical acceleration at qdd = 0.

Why these Jacobian rows match the error. Write E(t) = R(q(t)) R_ref(t)^T and e_r = log3(E). With
the world angular velocities omega = J_w qd of the frame and omega_ref of the reference,
dE/dt E^T = [omega]x - E [omega_ref]x E^T, so de_r/dt = Jl(e_r)^-1 (omega - E omega_ref), where
Jl is SO(3)'s left Jacobian (Jl(0) = I). On the path (e_r = 0, E = I) this is omega - omega_ref:
the task's tangent velocity is the world angular velocity, and the reference's velocity and
acceleration are its world omega_ref and omega_ref'. Off the path the rows differ from the exact
derivative by O(|e_r|), which keeps Gauss-Newton projections quadratically convergent and the
local methods' feedback (v = x_ref' + K e) a first-order-exact error dynamics. The linear rows
are exact everywhere (p is a vector space). The finite-difference velocity of the reference on a
grid, (x_ref(t_k) (-) x_ref(t_{k-1})) / dt = [dp; log3(R_k R_{k-1}^T)] / dt, is the same world
angular velocity to first order.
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


def pose_values(p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Task values (..., 12) of positions (..., 3) [m] and rotations (..., 3, 3)."""
    p, R = np.asarray(p, dtype=float), np.asarray(R, dtype=float)
    return np.concatenate([p, R.reshape(*R.shape[:-2], 9)], axis=-1)


def split_values(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (..., 3) and rotations (..., 3, 3) of pose values (..., 12)."""
    x = np.asarray(x, dtype=float)
    return x[..., :3], x[..., 3:12].reshape(*x.shape[:-1], 3, 3)


def rotation_difference(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """log3(R_b R_a^T) (..., 3) [rad], batched."""
    return rotation.log3(Rb @ np.swapaxes(Ra, -1, -2))


@dataclass(frozen=True, eq=False)
class PoseTask(Task):
    """The frame's origin follows ``trajectory`` (3-D) and its orientation ``orientation``."""

    trajectory: Trajectory
    orientation: OrientationReference
    frame: str | None = None
    orientation_rows = 3

    def __post_init__(self) -> None:
        if self.trajectory.dim != 3:
            raise TaskError(
                f"pose task: the position trajectory has {self.trajectory.dim} coordinates, "
                "expected 3 (x, y, z)"
            )

    @property
    def dim(self) -> int:
        return 6

    @property
    def value_size(self) -> int:
        return 12

    @property
    def closed(self) -> bool:
        return self.trajectory.closed and self.orientation.closed

    def signature(self) -> tuple:
        return ("pose", self.frame)

    def reference(self, t) -> TaskReference:
        s = self.trajectory.sample(t)
        o = self.orientation.sample(t)
        return TaskReference(
            t=s.t,
            value=pose_values(s.x, o.R),
            velocity=np.concatenate([s.xd, o.omega], axis=1),
            acceleration=np.concatenate([s.xdd, o.omega_dot], axis=1),
        )

    def symbolic_reference(self, t) -> tuple:
        x, xd, xdd = self.trajectory.symbolic(t)
        R, w, wd = self.orientation.symbolic(t)
        return ca.vertcat(x, rotation.sx_flat(R)), ca.vertcat(xd, w), ca.vertcat(xdd, wd)

    def difference(self, a, b):
        pa, Ra = split_values(a)
        pb, Rb = split_values(b)
        return np.concatenate([pb - pa, rotation_difference(Ra, Rb)], axis=-1)

    def symbolic_value(self, frame, q):
        p, R = frame.placement(q)
        return ca.vertcat(p, rotation.sx_flat(R))

    def symbolic_difference(self, a, b):
        Ra, Rb = rotation.sx_unflat(a[3:12]), rotation.sx_unflat(b[3:12])
        return ca.vertcat(b[:3] - a[:3], rotation.sx_log3(Rb @ Ra.T))

    def select(self, frame_rows):
        return frame_rows

    value_from_placement = True

    def placement_value(self, M) -> np.ndarray:
        return pose_values(M.translation, M.rotation)

    def value(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        return self.placement_value(robot.frame_placement(q, self.frame))

    def reference_points(self, t, anchor=None) -> np.ndarray:
        return self.trajectory.sample(t).x

    def describe(self) -> dict:
        return {**super().describe(), "space": "pose", "orientation": self.orientation.describe()}
