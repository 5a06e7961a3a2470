"""The :class:`Constraint` interface: a path constraint lower <= h(q, qd, qdd) <= upper at every
node, symbolically (CasADi SX, for the NLPs) and numerically (for the evaluation)."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ikopt.errors import ProblemError
from ikopt.model.central import Scheme
from ikopt.model.robot import Robot
from ikopt.model.series import NodeSeries


class Constraint(ABC):
    """A per-node constraint with constant bounds. ``name`` is its identifier (the key of its
    violation in results), ``unit`` the unit of ``expression``; ``friction`` says whether its
    torques include viscous friction.

    A new constraint is one subclass: ``expression`` (SX column at one node), ``values``
    (numeric, (N, rows)) and ``bounds``. A constraint that only bounds the configuration
    (``position_bounds`` not None) is made variable bounds by the transcription.
    """

    name: str = ""
    unit: str = ""
    friction: bool = False
    #: whether the constraint needs the robot's actuator model (``robot.actuators``)
    requires_actuators: bool = False
    #: the difference scheme its velocities and accelerations come from: "backward" (eq. 3-20)
    #: or "central" (q, qd, qdd at the same instant; :mod:`ikopt.transcription.differences`)
    scheme: Scheme = Scheme.BACKWARD

    @abstractmethod
    def expression(self, robot: Robot, q, qd, qdd):
        """The constrained quantity (SX column) at one node."""

    @abstractmethod
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of ``expression``."""

    @abstractmethod
    def values(self, series: NodeSeries) -> np.ndarray:
        """The constrained quantity at every node (N, rows), numerically, from the series'
        own velocities and accelerations (:meth:`on_scheme` picks the series of ``scheme``)."""

    def on_scheme(self, series: NodeSeries) -> NodeSeries:
        """The series of this constraint's difference scheme: ``series`` itself (backward), or
        its central-scheme twin when the constraint is central and the series knows its grid."""
        return series.on_scheme(self.scheme)[0]

    def position_bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(lower, upper) [rad] when the constraint is a box on q alone, else None."""
        return None

    def mismatch(self, robot: Robot) -> str | None:
        """Why this constraint does not fit ``robot`` (a bound vector of another length than
        the robot's coordinates), or None when it does; the problem refuses it with this."""
        return None

    def violation(self, series: NodeSeries) -> float:
        """The largest violation of the bounds along a trajectory (0 when kept)."""
        v = self.values(self.on_scheme(series))
        lo, hi = self.bounds()
        return float(max(np.max(lo - v, initial=0.0), np.max(v - hi, initial=0.0)))

    def describe(self) -> dict:
        lo, hi = self.bounds()
        return {"kind": self.name, "unit": self.unit, "lower": _finite(lo), "upper": _finite(hi)}


def bound_vector(owner: str, key: str, values, unit: str) -> np.ndarray:
    """A constraint's bounds as a 1-D float array: numbers (inf allowed), not NaN; anything
    else is the one-line :class:`~ikopt.errors.ProblemError` ``OWNER: KEY = VALUE: reason``."""
    if isinstance(values, (str, bytes)):
        raise ProblemError(owner, key, values, f"expected numbers [{unit}], one per joint")
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ProblemError(owner, key, values, f"expected numbers [{unit}], one per joint") from None
    if array.ndim != 1:
        raise ProblemError(owner, key, values, f"expected a list of numbers [{unit}], one per "
                           "joint")  # fmt: skip
    if np.any(np.isnan(array)):
        raise ProblemError(owner, key, array.tolist(), "expected numbers, not NaN")
    return array


def _finite(a: np.ndarray) -> list:
    return np.where(np.isfinite(a), a, None).tolist()


class JointBound(Constraint):
    """|h_i| <= limit_i per velocity coordinate; joints without a finite limit are dropped."""

    def __init__(self, limit, friction: bool = False) -> None:
        self.limit = bound_vector(type(self).__name__, "limit", limit, self.unit)
        if np.any(self.limit < 0):
            raise ProblemError(type(self).__name__, "limit", self.limit.tolist(),
                               "cannot be negative")  # fmt: skip
        self.rows = np.flatnonzero(np.isfinite(self.limit))
        self.friction = bool(friction)

    def mismatch(self, robot: Robot) -> str | None:
        if self.limit.size == robot.nv:
            return None
        return (f"{self.name}: expected {robot.nv} limits [{self.unit}] (one per joint of "
                f"{robot.name}), got {self.limit.size}")  # fmt: skip

    def bounds(self):
        lim = self.limit[self.rows]
        return -lim, lim

    @abstractmethod
    def full_expression(self, robot: Robot, q, qd, qdd):
        """The quantity of every velocity coordinate (SX, nv)."""

    @abstractmethod
    def full_values(self, series: NodeSeries) -> np.ndarray:
        """The quantity of every velocity coordinate at every node (N, nv)."""

    def expression(self, robot, q, qd, qdd):
        return self.full_expression(robot, q, qd, qdd)[self.rows.tolist()]

    def values(self, series):
        return self.full_values(series)[:, self.rows]

    def describe(self) -> dict:
        return {"kind": self.name, "unit": self.unit, "limit": _finite(self.limit),
                "friction": self.friction}  # fmt: skip

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.limit.tolist()})"
