"""Joint position limits (eq. 4-11)."""

from __future__ import annotations

import numpy as np

from ikopt.constraints.base import Constraint, bound_vector
from ikopt.errors import ProblemError


class JointPositionLimit(Constraint):
    """lower <= q <= upper [rad] (variable bounds in the NLPs)."""

    name = "joint_position"
    unit = "rad"

    def __init__(self, lower, upper) -> None:
        self.lower = bound_vector("JointPositionLimit", "lower", lower, self.unit)
        self.upper = bound_vector("JointPositionLimit", "upper", upper, self.unit)
        if self.lower.shape != self.upper.shape:
            raise ProblemError("JointPositionLimit", "upper", self.upper.tolist(),
                               f"expected {self.lower.size} values, as lower has")  # fmt: skip
        if np.any(self.lower > self.upper):
            raise ProblemError("JointPositionLimit", "lower", self.lower.tolist(),
                               f"above upper {self.upper.tolist()}")  # fmt: skip

    def mismatch(self, robot):
        if self.lower.size == robot.nq:
            return None
        return (f"{self.name}: expected {robot.nq} bounds [{self.unit}] (one per coordinate of "
                f"{robot.name}), got {self.lower.size}")  # fmt: skip

    def expression(self, robot, q, qd, qdd):
        return q

    def bounds(self):
        return self.lower, self.upper

    def values(self, series):
        return series.q

    def position_bounds(self):
        return self.lower, self.upper

    def __repr__(self) -> str:
        return f"JointPositionLimit({self.lower.tolist()}, {self.upper.tolist()})"
