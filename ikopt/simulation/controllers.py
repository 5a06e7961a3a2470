"""Joint controllers of the replay: each step they turn the simulated state and the planned
sample into the torques [N m] the drives apply, computed once per control step (zero-order hold).

The gains that need no tuning are the ones scaled by the robot's own inertia: with
``tau = tau_ref + M(q) (Kp e + Kd e_dot)`` (or the computed torque
``M(q) (qdd_ref + Kp e + Kd e_dot) + n(q, qd) + friction qd``) every joint's error obeys the
same ``e_ddot = -Kp e - Kd e_dot`` whatever its inertia, and the discrete loop at step h is
stable when ``h Kd < 2``: the default natural frequency ``omega = 2 pi rate / 100`` [rad/s],
critically damped, gives ``h Kd = 4 pi / 100 = 0.13`` at every rate. Textbook fixed gains
(:class:`FixedGainPD`) divide by each joint's inertia instead: a light wrist with
``h Kd / M_jj > 2`` diverges however good the plan. M(q) and n(q, qd) come from the problem's
Pinocchio model (the plant may differ from it: the model-error study).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ikopt.errors import ConfigError

if TYPE_CHECKING:  # the CLI imports this module for its choices: no Pinocchio at start-up
    from ikopt.model.robot import Robot

#: The controllers ``ikopt simulate --controller`` knows.
CONTROLLERS = ("feedforward", "pd", "computed_torque")


@dataclass(frozen=True)
class Reference:
    """The planned sample of one control step: q [rad], qd [rad/s], qdd [rad/s^2] and the
    drive torque tau [N m] (rigid body plus viscous friction)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray


class Controller:
    """Torques [N m] (nv) from the simulated state (q [rad], qd [rad/s]) and the reference."""

    name = "controller"

    def torque(self, robot: Robot, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        raise NotImplementedError

    def describe(self, rate: float) -> dict:
        return {"kind": self.name}


def default_frequency(rate: float) -> float:
    """omega = 2 pi rate / 100 [rad/s] (62.8 rad/s at 1 kHz): h Kd = 0.13 at any rate."""
    return 2.0 * math.pi * rate / 100.0


@dataclass(frozen=True)
class Feedforward(Controller):
    """Open loop: the planned drive torque, nothing else."""

    name = "feedforward"

    def torque(self, robot, q, qd, ref):
        return np.asarray(ref.tau, dtype=float)


@dataclass(frozen=True)
class ScaledPD(Controller):
    """The planned torque plus a PD scaled by M(q): ``M(q) (omega^2 e + 2 zeta omega e_dot)``.

    frequency: omega [rad/s] (None: :func:`default_frequency` of the rate); damping: zeta [-].
    """

    frequency: float | None = None
    damping: float = 1.0
    name = "pd"

    def for_rate(self, rate: float) -> ScaledPD:
        """This controller with its frequency fixed for control rate ``rate`` [Hz]."""
        if self.frequency is not None:
            return self
        return dataclasses.replace(self, frequency=default_frequency(rate))

    @property
    def gains(self) -> tuple[float, float]:
        """(Kp [1/s^2], Kd [1/s]) once :meth:`for_rate` fixed the frequency."""
        w = float(self.frequency)
        return w * w, 2.0 * self.damping * w

    def torque(self, robot, q, qd, ref):
        kp, kd = self.gains
        e, ed = robot.angle_difference(q, ref.q), ref.qd - qd
        return ref.tau + robot.mass_matrix(q) @ (kp * e + kd * ed)

    def describe(self, rate):
        kp, kd = self.for_rate(rate).gains
        return {"kind": self.name, "kp_per_s2": kp, "kd_per_s": kd, "scaled_by": "M(q)",
                "h_kd": kd / rate}  # fmt: skip


@dataclass(frozen=True)
class ComputedTorque(ScaledPD):
    """``M(q) (qdd_ref + omega^2 e + 2 zeta omega e_dot) + n(q, qd) + friction qd``."""

    name = "computed_torque"

    def torque(self, robot, q, qd, ref):
        kp, kd = self.gains
        e, ed = robot.angle_difference(q, ref.q), ref.qd - qd
        a = ref.qdd + kp * e + kd * ed
        return robot.mass_matrix(q) @ a + robot.nonlinear(q, qd) + robot.friction * qd


@dataclass(frozen=True)
class FixedGainPD(Controller):
    """The planned torque plus a textbook joint PD with the same gains on every joint:
    ``kp e + kd e_dot`` (kp [N m/rad], kd [N m s/rad]); stable only when ``h kd / M_jj < 2``
    on every joint (not by construction)."""

    kp: float = 400.0
    kd: float = 40.0
    name = "pd_fixed"

    def torque(self, robot, q, qd, ref):
        e, ed = robot.angle_difference(q, ref.q), ref.qd - qd
        return ref.tau + self.kp * e + self.kd * ed

    def describe(self, rate):
        return {"kind": self.name, "kp_nm_per_rad": self.kp, "kd_nms_per_rad": self.kd}


def make_controller(kind: str | Controller) -> Controller:
    """A controller by name (``feedforward``, ``pd``, ``computed_torque``) or as given."""
    if isinstance(kind, Controller):
        return kind
    table = {"feedforward": Feedforward, "pd": ScaledPD, "computed_torque": ComputedTorque}
    if kind not in table:
        raise ConfigError("command line", "--controller", kind,
                          f"unknown controller (known: {', '.join(CONTROLLERS)})")  # fmt: skip
    return table[kind]()


def for_rate(controller: Controller, rate: float) -> Controller:
    """The controller with its gains for control rate ``rate`` [Hz]."""
    return controller.for_rate(rate) if isinstance(controller, ScaledPD) else controller
