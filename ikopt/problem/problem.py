"""The :class:`Problem`: robot + task + cost + constraints + boundary conditions."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ikopt.config.schema import CostKind, InitialKind
from ikopt.model.robot import Robot
from ikopt.task.trajectory import Trajectory


@dataclass(frozen=True)
class CostTerm:
    """One weighted term of the objective."""

    kind: CostKind
    weight: float = 1.0


@dataclass(frozen=True)
class ProblemLimits:
    """Limits the problem enforces; ``inf`` entries (or ``None`` positions) are not enforced.

    lower, upper: joint positions [rad] (nq); velocity [rad/s], torque [N m], power [W] (nv).
    """

    lower: np.ndarray | None
    upper: np.ndarray | None
    velocity: np.ndarray
    torque: np.ndarray
    power: np.ndarray

    def describe(self) -> dict:
        def fin(a):
            return (
                None
                if a is None or not np.any(np.isfinite(a))
                else np.where(np.isfinite(a), a, None).tolist()
            )

        return {
            "joint_position_lower": fin(self.lower),
            "joint_position_upper": fin(self.upper),
            "joint_velocity": fin(self.velocity),
            "joint_torque": fin(self.torque),
            "joint_power": fin(self.power),
        }


@dataclass(frozen=True)
class InitialCondition:
    """Boundary conditions at t = 0: ``configuration`` q0 [rad] is required when fixed (and a seed
    otherwise); ``zero_velocity`` imposes qd(0) = 0 [rad/s]."""

    kind: InitialKind
    configuration: np.ndarray | None
    zero_velocity: bool = True


@dataclass(frozen=True)
class Problem:
    """What a planner solves: track ``task`` exactly with ``robot`` minimising ``costs``."""

    name: str
    robot: Robot
    task: Trajectory
    costs: tuple[CostTerm, ...]
    limits: ProblemLimits
    initial: InitialCondition
    source: str = ""
    description: str = ""
    seed_configuration: np.ndarray | None = field(default=None, compare=False)

    @property
    def uses_friction(self) -> bool:
        return any(c.kind is CostKind.TORQUE_FRICTION for c in self.costs)

    def describe(self) -> dict:
        return {
            "name": self.name,
            "source": self.source,
            "robot": self.robot.name,
            "task": {**self.task.describe(), "duration": self.task.duration},
            "cost": [{"kind": c.kind.value, "weight": c.weight} for c in self.costs],
            "limits": self.limits.describe(),
            "initial": {
                "kind": self.initial.kind.value,
                "configuration": None
                if self.initial.configuration is None
                else self.initial.configuration.tolist(),
                "zero_velocity": self.initial.zero_velocity,
            },
        }
