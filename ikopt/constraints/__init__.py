"""Path constraints evaluated at every node: lower <= h(q, qd, qdd) <= upper.

Joint position limits are variable bounds (eq. 4-11) and live in the transcription; the others
(eqs. 4-12 to 4-14) are :class:`Constraint` objects whose ``expression`` the transcription maps
over the nodes. Users add one by subclassing :class:`Constraint`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import casadi as ca
import numpy as np

from ikopt.model.robot import Robot
from ikopt.problem.problem import Problem


class Constraint(ABC):
    """A per-node constraint with constant bounds (``inf`` rows are dropped)."""

    name: str = ""

    @abstractmethod
    def expression(self, robot: Robot, q, qd, qdd):
        """The constrained quantity (SX column) at one node."""

    @abstractmethod
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of ``expression``."""


def _torque(robot: Robot, q, qd, qdd, friction: bool):
    tau = robot.symbolic.inverse_dynamics(q, qd, qdd)
    return tau + ca.DM(robot.friction) * qd if friction else tau


class _Symmetric(Constraint):
    def __init__(self, limit: np.ndarray) -> None:
        self.limit = np.asarray(limit, dtype=float)
        self.rows = np.flatnonzero(np.isfinite(self.limit))

    def bounds(self):
        lim = self.limit[self.rows]
        return -lim, lim


class JointVelocityLimit(_Symmetric):
    """|qd_i| <= limit_i [rad/s] (eq. 4-12)."""

    name = "joint_velocity"

    def expression(self, robot, q, qd, qdd):
        return qd[self.rows.tolist()]


class JointTorqueLimit(_Symmetric):
    """|tau_i| <= limit_i [N m] (eq. 4-13), with viscous friction when the problem has it."""

    name = "joint_torque"

    def __init__(self, limit: np.ndarray, friction: bool) -> None:
        super().__init__(limit)
        self.friction = friction

    def expression(self, robot, q, qd, qdd):
        return _torque(robot, q, qd, qdd, self.friction)[self.rows.tolist()]


class JointPowerLimit(_Symmetric):
    """|tau_i qd_i| <= limit_i [W] (eq. 4-14), signed per-joint power."""

    name = "joint_power"

    def __init__(self, limit: np.ndarray, friction: bool) -> None:
        super().__init__(limit)
        self.friction = friction

    def expression(self, robot, q, qd, qdd):
        tau = _torque(robot, q, qd, qdd, self.friction)
        return (tau * qd)[self.rows.tolist()]


def path_constraints(problem: Problem) -> list[Constraint]:
    """The per-node constraints a problem declares."""
    lim, out = problem.limits, []
    friction = problem.uses_friction
    if np.any(np.isfinite(lim.velocity)):
        out.append(JointVelocityLimit(lim.velocity))
    if np.any(np.isfinite(lim.torque)):
        out.append(JointTorqueLimit(lim.torque, friction))
    if np.any(np.isfinite(lim.power)):
        out.append(JointPowerLimit(lim.power, friction))
    return out


__all__ = [
    "Constraint",
    "JointPowerLimit",
    "JointTorqueLimit",
    "JointVelocityLimit",
    "path_constraints",
]
