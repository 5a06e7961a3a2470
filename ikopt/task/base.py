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


class _Identity:
    """A hashable stand-in for one object (hashed and compared by identity; keeps it alive)."""

    __slots__ = ("obj",)

    def __init__(self, obj) -> None:
        self.obj = obj

    def __hash__(self) -> int:
        return id(self.obj)

    def __eq__(self, other) -> bool:
        return isinstance(other, _Identity) and other.obj is self.obj


class TaskNumerics(ABC):
    """The numeric side of a task space (Pinocchio, numpy): the value of a configuration, the
    error, Jacobian and drift. A new space gives :attr:`dim` and :meth:`value`, and
    :meth:`select` (its rows of the frame's 6-row world-aligned Jacobian) or its own
    :meth:`jacobian` and :meth:`drift`; the rest has defaults (a vector space: ``b - a``)."""

    #: The frame that tracks the task (``None``: the robot's end-effector frame).
    frame: str | None = None
    #: How many of the error's last rows are an orientation [rad] (the rest positions [m]).
    orientation_rows = 0
    #: True when the task value is :meth:`placement_value` of the frame's world placement and
    #: the Jacobian :meth:`select`'s rows of the frame Jacobian (position, pose, planar).
    value_from_placement = False

    @property
    @abstractmethod
    def dim(self) -> int:
        """Task dimension m: the size of the error, velocity and Jacobian rows."""

    @property
    def value_size(self) -> int:
        """Size of one task value (by default ``dim``: a vector space)."""
        return self.dim

    def difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``b (-) a`` (..., m) of values (..., value_size); by default ``b - a``."""
        return np.asarray(b) - np.asarray(a)

    def select(self, frame_rows):
        """The task's rows (m) of a frame's 6-row world-aligned Jacobian or drift (numeric or
        symbolic); the default :meth:`jacobian`, :meth:`drift` and symbolic Jacobian use it."""
        raise NotImplementedError(
            f"{type(self).__name__}: give select() or jacobian(), drift() and their symbolic twins"
        )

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

    @abstractmethod
    def value(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        """The task value of configuration ``q``."""

    def error(self, robot: Robot, q: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """``value(q) (-) ref`` (m)."""
        return self.difference(ref, self.value(robot, q))

    def jacobian(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        """Task Jacobian J (m x nv)."""
        return self.select(robot.frame_jacobian(q, self.frame))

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


class TaskSymbolics(ABC):
    """The symbolic side of a task space (CasADi): the same value, error, Jacobian and drift as
    named functions for the NLPs. A new space gives :meth:`symbolic_value`; the difference
    defaults to ``b - a`` and the Jacobian and drift to :meth:`TaskNumerics.select`'s rows of
    the frame's (override :meth:`signature` to share the functions between tasks)."""

    @abstractmethod
    def symbolic_value(self, frame: FrameFunctions, q) -> ca.SX:
        """The task value (column) of configuration ``q`` from the frame's functions."""

    def symbolic_difference(self, a, b) -> ca.SX:
        """``b (-) a`` of two symbolic values; by default ``b - a``."""
        return b - a

    def symbolic_jacobian(self, frame: FrameFunctions, q) -> ca.SX:
        """The task Jacobian (m x nv) from the frame's functions: by default the Jacobian of
        the task's own rows of the frame velocity (CasADi then differentiates only what the
        task uses; the same numbers as before the task objects)."""
        qd = ca.SX.sym("qd", frame.velocity.size1_in(1))
        return ca.jacobian(self.select(frame.velocity(q, qd)), qd)

    def symbolic_drift(self, frame: FrameFunctions, q, qd) -> ca.SX:
        """dJ/dt qd (m) from the frame's functions (its rows by default)."""
        return self.select(frame.drift(q, qd))

    def signature(self) -> tuple:
        """What the task functions depend on (space and frame, not the reference): tasks with
        equal signatures share their functions and can run in one batch. By default the task
        itself (no sharing); the built-in spaces give their space, parameters and frame."""
        return (type(self).__qualname__, self.frame, _Identity(self))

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


class TaskDrawing:
    """What the figures and the viewer draw of a task: world points [m]."""

    def point(self, robot: Robot, q: np.ndarray) -> np.ndarray:
        """World position [m] of the task's frame (3), for drawing."""
        return robot.frame_placement(q, self.frame).translation.copy()

    def reference_points(self, t, anchor=None) -> np.ndarray:
        """World positions [m] (N, 3) of the reference at times ``t``, for drawing; coordinates
        the task leaves free are taken from ``anchor`` (3,) [m] when given, else 0. By default
        the trajectory's first (up to three) coordinates as x, y, z."""
        x = np.atleast_2d(self.trajectory.sample(t).x)
        out = np.zeros((len(x), 3))
        if anchor is not None:
            out[:] = np.asarray(anchor, dtype=float)
        d = min(3, x.shape[1])
        out[:, :d] = x[:, :d]
        return out


class Task(TaskNumerics, TaskSymbolics, TaskDrawing):
    """A reference for one frame of the robot in a task space; see the module docstring.

    The space's numerics (:class:`TaskNumerics`), symbolics (:class:`TaskSymbolics`) and
    drawing (:class:`TaskDrawing`) are separate; a new task space needs only :attr:`dim`,
    :meth:`value`, :meth:`symbolic_value` and :meth:`select` (or its own Jacobian and drift),
    plus its difference when it is not a vector space and its reference when its value is not
    the trajectory's point. Register it for YAML with :func:`ikopt.register_task_space`."""

    #: The trajectory of the reference.
    trajectory: Trajectory

    @property
    def duration(self) -> float:
        """T [s]."""
        return self.trajectory.duration

    @property
    def closed(self) -> bool:
        """Whether the path ends where it starts (a cyclic task is possible)."""
        return self.trajectory.closed

    def reference(self, t) -> TaskReference:
        """The reference at times ``t`` [s] (scalar or array); by default the trajectory's
        point, velocity and acceleration."""
        s = self.trajectory.sample(t)
        return TaskReference(t=s.t, value=s.x, velocity=s.xd, acceleration=s.xdd)

    def symbolic_reference(self, t) -> tuple:
        """Value, velocity and acceleration as CasADi columns of a symbolic time ``t`` [s]; by
        default the trajectory's."""
        return self.trajectory.symbolic(t)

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
