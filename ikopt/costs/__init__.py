"""Costs: integrands G(q, qd, qdd) whose rectangle-rule integral over the grid is the objective.

A :class:`Cost` builds its per-node integrand as CasADi SX; the transcription maps it over the
nodes. Users add a cost by subclassing :class:`Cost` (``integrand`` and ``name``); any list of
weighted costs is a :class:`WeightedSum`.
"""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from collections.abc import Sequence

import casadi as ca

from ikopt.config.schema import CostKind
from ikopt.model.robot import Robot
from ikopt.problem.problem import CostTerm


class Cost(ABC):
    """An integral cost; ``unit`` is the integral's unit."""

    name: str = ""
    unit: str = ""

    @abstractmethod
    def integrand(self, robot: Robot, q, qd, qdd):
        """The per-node integrand (SX scalar) at q [rad], qd [rad/s], qdd [rad/s^2]."""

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


class KineticEnergy(Cost):
    """Kinetic-energy integral (eq. 4-3): G = 1/2 qd^T M(q) qd [J]; integral [J s]."""

    name = "kinetic_energy"
    unit = "J s"

    def integrand(self, robot, q, qd, qdd):
        return robot.symbolic.kinetic_energy(q, qd)


class SquaredTorque(Cost):
    """Squared-torque-norm integral (eq. 4-4): G = ||tau(q, qd, qdd)||^2 [N^2 m^2]; [N^2 m^2 s].
    Only actuated joints count."""

    name = "torque"
    unit = "N^2 m^2 s"

    def integrand(self, robot, q, qd, qdd):
        tau = robot.symbolic.inverse_dynamics(q, qd, qdd)
        return ca.sumsqr(tau[[i for i in range(robot.nv) if robot.actuated[i]]])


class SquaredTorqueFriction(Cost):
    """The same with viscous friction (eq. 4-5): tau + diag(friction) qd."""

    name = "torque_friction"
    unit = "N^2 m^2 s"

    def integrand(self, robot, q, qd, qdd):
        tau = robot.symbolic.inverse_dynamics(q, qd, qdd) + ca.DM(robot.friction) * qd
        return ca.sumsqr(tau[[i for i in range(robot.nv) if robot.actuated[i]]])


class WeightedSum(Cost):
    """sum_i w_i C_i of other costs (weights dimensionless)."""

    def __init__(self, terms: Sequence[tuple[float, Cost]]) -> None:
        self.terms = tuple(terms)
        self.name = "+".join(f"{w:g}*{c.name}" for w, c in self.terms)
        units = {c.unit for _, c in self.terms}
        self.unit = units.pop() if len(units) == 1 else "mixed"

    def integrand(self, robot, q, qd, qdd):
        return sum(w * c.integrand(robot, q, qd, qdd) for w, c in self.terms)


COSTS: dict[CostKind, type[Cost]] = {
    CostKind.KINETIC_ENERGY: KineticEnergy,
    CostKind.TORQUE: SquaredTorque,
    CostKind.TORQUE_FRICTION: SquaredTorqueFriction,
}


def make_cost(terms: Sequence[CostTerm]) -> Cost:
    """The problem's objective from its cost terms (a single unit-weight term stays itself)."""
    if len(terms) == 1 and terms[0].weight == 1.0:
        return COSTS[terms[0].kind]()
    return WeightedSum([(t.weight, COSTS[t.kind]()) for t in terms])


def cost_of_kind(kind: CostKind) -> Cost:
    return COSTS[kind]()


__all__ = [
    "COSTS",
    "Cost",
    "KineticEnergy",
    "SquaredTorque",
    "SquaredTorqueFriction",
    "WeightedSum",
    "cost_of_kind",
    "make_cost",
]
