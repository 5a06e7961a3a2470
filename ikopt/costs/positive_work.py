"""Positive mechanical work of the motors."""

from __future__ import annotations

import numpy as np

from ikopt.costs.motor import MotorCost


class PositiveWork(MotorCost):
    """G = sum_i max(tau_m,i qd_i, 0) [W], integral [J]: the work the motors put in (tau_m the
    joint-side torque with reflected rotor inertia and friction, :mod:`ikopt.model.actuators`).

    The NLPs lift the clip max(p, 0) (exact at their solutions) and smooth the Coulomb sign
    ~ tanh(qd / delta); error of the integrand per joint at most d |qd| (d the Coulomb torque's
    error, d |qd| <= 0.2785 f_c delta)."""

    name = "positive_work"

    def clip_parts(self, actuators, state):
        return 0.0 * state.mechanical, np.ones(len(actuators)), state.mechanical

    def node_bound(self, actuators, state, qd):
        return self.torque_error(actuators, qd) * np.abs(qd)
