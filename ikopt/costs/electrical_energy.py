"""Electrical energy drawn from the supply by the motors."""

from __future__ import annotations

import numpy as np

from ikopt.costs.motor import MotorCost


class ElectricalEnergy(MotorCost):
    """G = sum_i s_i(P_i) [W], integral [J]: P_i = V_i i_i = tau_m,i qd_i + R_i i_i^2 the power at
    motor i's terminals (mechanical power plus copper losses), s(P) = P / eta drawn while
    motoring and r eta P returned while braking (r = 0: braking power clipped at zero), i.e.
    s(P) = r eta P + w max(P, 0) with w = 1/eta - r eta >= 0.

    The NLPs lift the clip (a slack s >= 0, s >= P per node and joint, w s in the integrand:
    exact at their solutions) and smooth sign(qd) ~ tanh(qd / delta) in the Coulomb friction.
    Bound of the integrand's error per joint (s is Lipschitz with 1/eta)::

        (1/eta) [d |qd| + R k^2 d (2 |tau_m| + d)]

    with k = 1/(G k_t) and d = f_c (1 - tanh(|qd| / delta)) the Coulomb torque's error (0 at
    qd = 0); d |qd| <= 0.2785 f_c delta.

    ``regeneration`` [0, 1] overrides every actuator's own (None: the actuators' values)."""

    name = "electrical_energy"

    def __init__(self, smoothing=None, regeneration: float | None = None) -> None:
        super().__init__(smoothing)
        if regeneration is not None and not 0.0 <= regeneration <= 1.0:
            from ikopt.errors import ModelError

            raise ModelError(f"electrical_energy: regeneration = {regeneration}: not in [0, 1]")
        self.regeneration = regeneration

    def _actuators(self, actuators):
        if self.regeneration is None:
            return actuators
        return actuators.with_regeneration(self.regeneration)

    def clip_parts(self, actuators, state):
        return self._actuators(actuators).supply_parts(state.power)

    def node_bound(self, actuators, state, qd):
        actuators = self._actuators(actuators)
        d = self.torque_error(actuators, qd)
        lipschitz = 1.0 / actuators.efficiency
        return lipschitz * (d * np.abs(qd) + self.copper_bound(actuators, state, qd))

    def describe(self) -> dict:
        out = super().describe()
        if self.regeneration is not None:
            out["regeneration"] = self.regeneration
        return out
