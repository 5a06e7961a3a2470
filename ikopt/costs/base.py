"""The :class:`Cost` interface and :class:`WeightedSum`."""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.model.central import Scheme
from ikopt.model.robot import Robot
from ikopt.model.series import NodeSeries


@dataclass(frozen=True)
class Lifted:
    """An integrand ``smooth + weights^T max(clipped, 0)``: ``smooth`` an SX scalar,
    ``weights`` (m,) >= 0 [-], ``clipped`` an SX column (m). The NLPs lift the clips with
    slacks (:mod:`ikopt.transcription.nlp`): smooth derivatives, no width, exact at a
    solution."""

    smooth: object
    weights: np.ndarray
    clipped: object

    @property
    def size(self) -> int:
        return len(self.weights)


class Cost(ABC):
    """An integral cost: the rectangle-rule integral over the grid of a per-node integrand
    G(q, qd, qdd). ``name`` is its identifier (also its YAML name), ``unit`` the integral's
    unit; ``friction`` says whether its torques include the robot's viscous friction.

    A new cost is one subclass: ``integrand`` (CasADi SX, used by every NLP and the local engine)
    and ``values`` (numeric, Pinocchio, used by the evaluation).
    """

    name: str = ""
    unit: str = ""
    friction: bool = False
    #: whether the cost needs the robot's actuator model (``robot.actuators``)
    requires_actuators: bool = False
    #: the difference scheme the NLPs evaluate the integrand on: backward (eq. 3-20, the
    #: rectangle rule) or central (the trapezoid rule; :mod:`ikopt.transcription.differences`)
    scheme: Scheme = Scheme.BACKWARD

    @abstractmethod
    def integrand(self, robot: Robot, q, qd, qdd):
        """The per-node integrand (SX scalar) at q [rad], qd [rad/s], qdd [rad/s^2]."""

    @abstractmethod
    def values(self, series: NodeSeries) -> np.ndarray:
        """The integrand at every node of a trajectory (N,), numerically."""

    def integral(self, series: NodeSeries, weights: np.ndarray) -> float:
        """The cost of a trajectory: ``weights @ values`` (the grid's quadrature weights [s])."""
        return float(weights @ self.values(series))

    def lifted(self, robot: Robot, q, qd, qdd) -> Lifted:
        """The integrand as the NLPs transcribe it (:class:`Lifted`); without clipped parts,
        the integrand itself and no slacks."""
        return Lifted(self.integrand(robot, q, qd, qdd), np.zeros(0), ca.SX(0, 1))

    def function(self, robot: Robot) -> ca.Function:
        """The integrand as a named CasADi function ``(q, qd, qdd) -> G``."""
        q = ca.SX.sym("q", robot.nq)
        qd, qdd = ca.SX.sym("qd", robot.nv), ca.SX.sym("qdd", robot.nv)
        # a weighted sum's name ("0.7*kinetic_energy+...") is no valid CasADi function name
        ident = re.sub(r"\W", "_", self.name)
        return ca.Function(
            f"integrand_{ident}", [q, qd, qdd], [self.integrand(robot, q, qd, qdd)],
            ["q", "qd", "qdd"], ["G"],
        )  # fmt: skip

    def describe(self) -> dict:
        return {"kind": self.name, "unit": self.unit}

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class WeightedSum(Cost):
    """sum_i w_i C_i of other costs (weights dimensionless)."""

    def __init__(self, terms: Sequence[tuple[float, Cost]]) -> None:
        self.terms = tuple((float(w), c) for w, c in terms)
        self.name = "+".join(f"{w:g}*{c.name}" for w, c in self.terms)
        units = {c.unit for _, c in self.terms}
        self.unit = units.pop() if len(units) == 1 else "mixed"
        self.friction = any(c.friction for _, c in self.terms)
        self.requires_actuators = any(c.requires_actuators for _, c in self.terms)

    def integrand(self, robot, q, qd, qdd):
        return sum(w * c.integrand(robot, q, qd, qdd) for w, c in self.terms)

    def values(self, series):
        return sum(w * c.values(series) for w, c in self.terms)

    def integral(self, series, weights):
        return float(sum(w * c.integral(series, weights) for w, c in self.terms))

    def describe(self) -> dict:
        return {
            "kind": "weighted_sum",
            "terms": [{"weight": w, **c.describe()} for w, c in self.terms],
        }


def objective(terms: Sequence[tuple[float, Cost]]) -> Cost:
    """One cost from weighted terms (a single unit-weight term stays itself)."""
    terms = tuple(terms)
    if len(terms) == 1 and terms[0][0] == 1.0:
        return terms[0][1]
    return WeightedSum(terms)
