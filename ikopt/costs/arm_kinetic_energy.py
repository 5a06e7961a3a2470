"""The arm's kinetic energy on a spacecraft: the system's less the base body's and the wheels'."""

from __future__ import annotations

import numpy as np

from ikopt.costs.base import Cost
from ikopt.costs.spacecraft_terms import base_energy, wheel_energy


class ArmKineticEnergy(Cost):
    """G = 1/2 v^T M v - 1/2 v_b^T I_b v_b - wheels' [J] (the arm links' energy in the inertial
    frame; on a fixed base the whole kinetic energy); integral [J s]."""

    name = "arm_kinetic_energy"
    unit = "J s"

    def integrand(self, robot, q, qd, qdd):
        system = robot.symbolic.kinetic_energy(q, qd)
        return system - base_energy(robot, qd) - wheel_energy(robot, qd)

    def values(self, series):
        r = series.robot
        return series.kinetic_energy - np.array(
            [base_energy(r, v) + wheel_energy(r, v) for v in series.qd], dtype=float
        )
