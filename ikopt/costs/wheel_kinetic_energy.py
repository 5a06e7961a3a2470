"""The reaction wheels' kinetic energy of a spacecraft (thesis §5.5)."""

from __future__ import annotations

import numpy as np

from ikopt.costs.base import Cost
from ikopt.costs.spacecraft_terms import wheel_energy


class WheelKineticEnergy(Cost):
    """G = sum over the wheels' rotors of 1/2 w_r^T I_r w_r, w_r = w_b + a w [J] (about
    1/2 I_w (a . w_b + w)^2 when the wheels spin fast); integral [J s]."""

    name = "wheel_kinetic_energy"
    unit = "J s"

    def integrand(self, robot, q, qd, qdd):
        return wheel_energy(robot, qd)

    def values(self, series):
        return np.array([wheel_energy(series.robot, v) for v in series.qd], dtype=float)
