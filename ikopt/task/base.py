"""The :class:`Task`: what one frame of the robot must do along the path.

A task owns its reference (a :class:`~ikopt.task.trajectory.Trajectory` and a task space), and
knows, numerically (Pinocchio) and symbolically (CasADi), the task value of a configuration, its
error against the reference in the tangent space of the task space, its Jacobian and its drift
(pink's ``Task``, aligator's residual). Planners, the local engine, the candidates, the evaluation
and the figures ask the task; none of them assumes positions.

Conventions, for a task of dimension ``m`` whose values are vectors of size ``value_size``:

* ``difference(a, b)`` is ``b (-) a``, the tangent vector (m) that takes value ``a`` to ``b``;
* ``error(q, ref) = difference(ref, value(q))``: zero on the path;
* ``jacobian(q)`` (m x nv) maps joint velocities to the task velocity in the same tangent
  coordinates, ``drift(q, qd)`` (m) is its ``dJ/dt qd`` term, so that the task acceleration is
  ``J qdd + drift``;
* the reference's ``velocity`` and ``acceleration`` (m) are in the same coordinates.
"""

from __future__ import annotations

import weakref
from abc import ABC, abstractmethod
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.model.robot import Robot
from ikopt.model.symbolic import FrameFunctions
from ikopt.task.trajectory import Trajectory


@dataclass(frozen=True)
class TaskReference:
    """A task's reference at times ``t`` (N,) [s]: ``value`` (N, value_size), ``velocity`` and
    ``acceleration`` (N, m) in the task's tangent coordinates (for position tasks [m], [m/s],
    [m/s^2])."""

    t: np.ndarray
    value: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@dataclass(frozen=True)
class TaskFunctions:
    """The task's named CasADi functions on one robot: ``value`` (q) -> x, ``error`` (q, ref)
    -> e, ``jacobian`` (q) -> J, ``drift`` (q, qd) -> a; see :class:`Task`."""

    value: ca.Function
    error: ca.Function
    jacobian: ca.Function
    drift: ca.Function
    dim: int
    value_size: int


#: Built task functions per robot, keyed by the task's :meth:`Task.signature`: tasks that differ
#: only in their reference share them.
_FUNCTIONS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class Task(ABC):
    """A reference for one frame of the robot in a task space; see the module docstring."""

    #: The trajectory of the reference.
    trajectory: Trajectory
    #: The frame that tracks it (``None``: the robot's end-effector frame).
    frame: str | None = None

    # -- size and time -------------------------------------------------------------------------
    @property
    @abstractmethod
    def dim(self) -> int:
        """Task dimension m: the size of the error, velocity and Jacobian rows."""

    @property
    @abstractmethod
    def value_size(self) -> int:
        """Size of one task value (equal to ``dim`` for positions)."""

    @property
    def duration(self) -> float:
        """T [s]."""
        return self.trajectory.duration

    @property
    def closed(self) -> bool:
        """Whether the path ends where it starts (a cyclic task is possible)."""
        return self.trajectory.closed

    @abstractmethod
    def signature(self) -> tuple:
        """What the task functions depend on (space and frame, not the reference)."""

    # -- reference -----------------------------------------------------------------------------
    @abstractmethod
    def reference(self, t) -> TaskReference:
        """The reference at times ``t`` [s] (scalar or array)."""

    @abstractmethod
    def symbolic_reference(self, t) -> tuple:
        """Value, velocity and acceleration as CasADi columns of a symbolic time ``t`` [s]."""

    def grid(self, intervals: int) -> TaskReference:
        """The reference on the uniform grid of ``intervals`` steps over [0, T]."""
        return self.reference(np.linspace(0.0, self.duration, intervals + 1))

    @property
    def start_value(self) -> np.ndarray:
        """The reference value at t = 0."""
        return self.reference(0.0).value[0]

    @property
    def end_value(self) -> np.ndarray:
        """The reference value at t = T."""
        return self.reference(self.duration).value[0]

    # -- the task space --------------------------------------------------------------------------
    @abstractmethod
    def difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``b (-) a`` (..., m) of values (..., value_size)."""

    @abstractmethod
    def symbolic_value(self, frame: FrameFunctions, q) -> ca.SX:
        """The task value (column) of configuration ``q`` from the frame's functions."""

    @abstractmethod
    def symbolic_difference(self, a, b) -> ca.SX:
        """``b (-) a`` of two symbolic values."""

    @abstractmethod
    def select(self, frame_rows):
        """The task's rows (m) of a frame's 6-row world-aligned Jacobian or drift (numeric or
        symbolic)."""

    def symbolic_jacobian(self, frame: FrameFunctions, q) -> ca.SX:
        """The task Jacobian (m x nv) from the frame's functions: by default the Jacobian of
        the task's own rows of the frame velocity (CasADi then differentiates only what the
        task uses; the same numbers as before the task objects)."""
        qd = ca.SX.sym("qd", frame.velocity.size1_in(1))
        return ca.jacobian(self.select(frame.velocity(q, qd)), qd)

    def symbolic_drift(self, frame: FrameFunctions, q, qd) -> ca.SX:
        """dJ/dt qd (m) from the frame's functions (its rows by default)."""
        return self.select(frame.drift(q, qd))

    #: How many of the error's last rows are an orientation [rad] (the rest positions [m]).
    orientation_rows = 0

    def tracking_errors(self, e: np.ndarray) -> dict[str, np.ndarray]:
        """Norms of the parts of errors ``e`` (..., m), named with their units:
        ``{"position_m": ...}``, and ``"orientation_rad"`` for tasks with an orientation."""
        e = np.asarray(e, dtype=float)
        k = self.orientation_rows
        if not k:
            return {"position_m": np.linalg.norm(e, axis=-1)}
        return {
            "position_m": np.linalg.norm(e[..., :-k], axis=-1),
            "orientation_rad": np.linalg.norm(e[..., -k:], axis=-1),
        }

    def tracking_norm(self, e: np.ndarray) -> np.ndarray:
        """The one error norm that tolerances and stop rules compare with a threshold: the
        position error [m], or for tasks with an orientation the larger of it and the
        orientation error [rad] (a tolerance of 1e-3 then means 1 mm and 1 mrad)."""
        parts = self.tracking_errors(e)
        if "orientation_rad" not in parts:
            return parts["position_m"]
        return np.maximum(parts["position_m"], parts["orientation_rad"])

    # -- numeric (Pinocchio) ---------------------------------------------------------------------
    @abstractmethod
    def value(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        """The task value of configuration ``q``."""

    def error(self, robot: Robot, q: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """``value(q) (-) ref`` (m)."""
        return self.difference(ref, self.value(robot, q))

    def jacobian(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        """Task Jacobian J (m x nv)."""
        return self.select(robot.frame_jacobian(q, self.frame))

    #: True when the task value is :meth:`placement_value` of the frame's world placement and
    #: the Jacobian :meth:`select`'s rows of the frame Jacobian (position, pose, planar).
    value_from_placement = False

    def placement_value(self, M) -> np.ndarray:
        """The task value of the frame's world placement ``M`` (a ``pinocchio.SE3``), for tasks
        with :attr:`value_from_placement`."""
        raise NotImplementedError(f"{type(self).__name__}: the value is not the placement's")

    def error_and_jacobian(
        self, robot: Robot, q: np.ndarray, ref: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`error` and :meth:`jacobian` at one configuration; with
        :attr:`value_from_placement` both from one Pinocchio pass (the Jacobian pass places the
        frame with the same products as the forward kinematics: the same numbers, bit for bit,
        as the two calls, for the Gauss-Newton steps of the predictive methods' guesses)."""
        if not self.value_from_placement:
            return self.error(robot, q, ref), self.jacobian(robot, q)
        M, J = robot.frame_placement_and_jacobian(q, self.frame)
        return self.difference(ref, self.placement_value(M)), self.select(J)

    def drift(self, robot: Robot, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """dJ/dt qd (m)."""
        return self.select(robot.frame_drift(q, qd, self.frame))

    def values(self, robot: Robot, Q: np.ndarray) -> np.ndarray:
        """Task values of many configurations Q (N, nq), (N, value_size)."""
        return np.array([self.value(robot, q) for q in Q]).reshape(len(Q), self.value_size)

    def point(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        """World position [m] of the task's frame (3), for drawing."""
        return robot.frame_placement(q, self.frame).translation.copy()

    @abstractmethod
    def reference_points(self, t, anchor=None) -> np.ndarray:
        """World positions [m] (N, 3) of the reference at times ``t``, for drawing; coordinates
        the task leaves free are taken from ``anchor`` (3,) [m] when given, else 0."""

    # -- symbolic (CasADi) -----------------------------------------------------------------------
    def functions(self, robot: Robot) -> TaskFunctions:
        """The task's named CasADi functions on ``robot`` (built once per robot and signature)."""
        per_robot = _FUNCTIONS.setdefault(robot, {})
        key = self.signature()
        if key not in per_robot:
            per_robot[key] = self._build(robot)
        return per_robot[key]

    def _build(self, robot: Robot) -> TaskFunctions:
        frame = robot.frame_functions(self.frame)
        q = ca.SX.sym("q", robot.nq)
        qd = ca.SX.sym("qd", robot.nv)
        ref = ca.SX.sym("ref", self.value_size)
        x = self.symbolic_value(frame, q)
        opts = {"cse": True}
        return TaskFunctions(
            value=ca.Function("task_value", [q], [x], ["q"], ["x"], opts),
            error=ca.Function(
                "task_error",
                [q, ref],
                [self.symbolic_difference(ref, x)],
                ["q", "ref"],
                ["e"],
                opts,
            ),
            jacobian=ca.Function(
                "task_jacobian", [q], [self.symbolic_jacobian(frame, q)], ["q"], ["J"], opts
            ),
            drift=ca.Function(
                "task_drift",
                [q, qd],
                [self.symbolic_drift(frame, q, qd)],
                ["q", "qd"],
                ["a"],
                opts,
            ),
            dim=self.dim,
            value_size=self.value_size,
        )

    def describe(self) -> dict:
        return {
            "space": type(self).__name__,
            "frame": self.frame,
            "dim": self.dim,
            **self.trajectory.describe(),
            "duration": self.duration,
        }


def common_task(tasks: list[Task]) -> Task:
    """The first of ``tasks`` after checking they share one task space and frame (a batch runs
    one set of task functions)."""
    first = tasks[0]
    for task in tasks[1:]:
        if task.signature() != first.signature():
            raise ValueError(
                f"a batch needs one task space: {task.signature()} != {first.signature()}"
            )
    return first
