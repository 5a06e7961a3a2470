"""Copper (Joule) losses in the motor windings."""

from __future__ import annotations

from ikopt.costs.motor import MotorCost


class CopperLosses(MotorCost):
    """G = sum_i R_i i_i^2 [W], integral [J], i = tau_m / (G k_t).

    Smooth but for the Coulomb friction's sign (~ tanh(qd / delta)); error of the integrand per
    joint at most R k^2 d (2 |tau_m| + d), k = 1/(G k_t), d the Coulomb torque's error."""

    name = "copper_losses"

    def clip_parts(self, actuators, state):
        return state.copper, None, None

    def node_bound(self, actuators, state, qd):
        return self.copper_bound(actuators, state, qd)
