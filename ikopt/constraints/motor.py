"""The shared base of the limits on motor quantities (:mod:`ikopt.model.actuators`)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ikopt.constraints.base import JointBound
from ikopt.model.actuators import MotorState, Smoothing
from ikopt.model.central import Scheme
from ikopt.model.motor import actuated_indices, symbolic_motor_state


class MotorBound(JointBound):
    """|h_i| <= limit_i for a motor quantity h per velocity coordinate (``limit`` has nv entries,
    inf where no motor is limited). The NLPs see the smoothed Coulomb friction (``smoothing``),
    the evaluation the exact one. Like the motor costs, the limit holds on the central
    difference scheme (q, qd, qdd at the same instant: the current's inertial part at t_k, not
    the backward scheme's acceleration centred at t_{k-1}), at the nodes the energy integrates
    on and where the results report the peaks."""

    requires_actuators = True
    scheme = Scheme.CENTRAL

    def __init__(self, limit, smoothing: Smoothing | None = None) -> None:
        super().__init__(limit)
        self.smoothing = Smoothing() if smoothing is None else smoothing

    def quantity(self, state: MotorState):
        """The limited quantity of every actuated joint (from the motor state)."""
        raise NotImplementedError

    def full_expression(self, robot, q, qd, qdd):
        value = self.quantity(symbolic_motor_state(robot, q, qd, qdd, self.smoothing))
        act = actuated_indices(robot)
        out = ca.SX.zeros(robot.nv, 1)
        out[act] = value
        return out

    def full_values(self, series):
        robot = series.robot
        out = np.zeros((len(series), robot.nv))
        out[:, np.asarray(robot.actuated, dtype=bool)] = self.quantity(series.motor)
        return out

    def describe(self) -> dict:
        out = super().describe()
        out.pop("friction", None)
        out["smoothing_velocity_rad_s"] = self.smoothing.velocity
        out["scheme"] = Scheme(self.scheme).value
        return out
