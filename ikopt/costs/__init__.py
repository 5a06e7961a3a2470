"""Costs: integrands G(q, qd, qdd) whose rectangle-rule integral over the grid is the objective.

A :class:`Cost` gives its per-node integrand as CasADi SX (the NLPs and the local engine map it
over the nodes) and numerically (the evaluation). Add a cost by subclassing :class:`Cost`; any
list of weighted costs is a :class:`WeightedSum`.
"""

from ikopt.costs.arm_kinetic_energy import ArmKineticEnergy
from ikopt.costs.attitude_deviation import AttitudeDeviation
from ikopt.costs.base import Cost, Lifted, WeightedSum, objective
from ikopt.costs.copper_losses import CopperLosses
from ikopt.costs.electrical_energy import ElectricalEnergy
from ikopt.costs.kinetic_energy import KineticEnergy
from ikopt.costs.motor import MotorCost
from ikopt.costs.positive_work import PositiveWork
from ikopt.costs.squared_torque import SquaredTorque, SquaredTorqueFriction
from ikopt.costs.wheel_kinetic_energy import WheelKineticEnergy

__all__ = [
    "ArmKineticEnergy",
    "AttitudeDeviation",
    "CopperLosses",
    "Cost",
    "ElectricalEnergy",
    "KineticEnergy",
    "Lifted",
    "MotorCost",
    "PositiveWork",
    "SquaredTorque",
    "SquaredTorqueFriction",
    "WeightedSum",
    "WheelKineticEnergy",
    "objective",
]
