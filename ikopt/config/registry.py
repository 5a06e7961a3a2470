"""YAML names of the cost classes. Adding a cost to the YAML language is one line here (or
:func:`register_cost` from user code); the library itself knows costs only as objects."""

from __future__ import annotations

from ikopt.config.parse import Reader
from ikopt.costs import (
    ArmKineticEnergy,
    AttitudeDeviation,
    CopperLosses,
    Cost,
    ElectricalEnergy,
    KineticEnergy,
    MotorCost,
    PositiveWork,
    SquaredTorque,
    SquaredTorqueFriction,
    WheelKineticEnergy,
)
from ikopt.model.actuators import Smoothing

#: YAML cost name -> cost class (constructed without arguments).
COSTS: dict[str, type[Cost]] = {
    "kinetic_energy": KineticEnergy,
    "torque": SquaredTorque,
    "torque_friction": SquaredTorqueFriction,
    "electrical_energy": ElectricalEnergy,
    "positive_work": PositiveWork,
    "copper_losses": CopperLosses,
    "arm_kinetic_energy": ArmKineticEnergy,  # a spacecraft's arm links
    "wheel_kinetic_energy": WheelKineticEnergy,  # a spacecraft's reaction wheels
    "attitude_deviation": AttitudeDeviation,  # a spacecraft's base attitude from identity
}


def register_cost(name: str, cls: type[Cost]) -> None:
    """Make ``cls`` available in problem and Pareto YAML files as ``name``."""
    COSTS[name] = cls


def make_cost(name: str, reader: Reader, key: str, smoothing: Smoothing | None = None) -> Cost:
    """The cost called ``name``; an unknown name fails naming ``key``. ``smoothing`` sets a motor
    cost's widths (:class:`~ikopt.costs.MotorCost`); other costs refuse it."""
    if name not in COSTS:
        reader.fail(key, name, f"unknown cost (known: {', '.join(COSTS)})")
    cls = COSTS[name]
    if smoothing is None:
        return cls()
    if not issubclass(cls, MotorCost):
        reader.fail(key, name, "only the motor costs take a smoothing")
    return cls(smoothing)
