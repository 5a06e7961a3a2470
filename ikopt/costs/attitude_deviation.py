"""The base attitude's deviation of a free-floating base (a spacecraft) from a reference."""

from __future__ import annotations

import numpy as np

from ikopt.costs.base import Cost
from ikopt.errors import ModelError


class AttitudeDeviation(Cost):
    """G = 4 (1 - (quat_ref . quat_b)^2) = 4 sin^2(theta / 2) [rad^2] (theta^2 for small theta:
    the rotation angle from the reference attitude ``reference``, a unit quaternion (x, y, z, w),
    identity by default); integral [rad^2 s]. Zero on a fixed base."""

    name = "attitude_deviation"
    unit = "rad^2 s"

    def __init__(self, reference=(0.0, 0.0, 0.0, 1.0)) -> None:
        ref = np.asarray(reference, dtype=float)
        if ref.shape != (4,) or not np.isfinite(ref).all() or np.linalg.norm(ref) < 1e-12:
            raise ModelError(f"attitude_deviation: reference = {reference}: expected a "
                             "quaternion (x, y, z, w)")  # fmt: skip
        self.reference = ref / np.linalg.norm(ref)

    def _value(self, robot, q):
        if not robot.floating_base:
            return 0.0  # a fixed base does not turn
        if robot.nq != robot.nv + 1:
            raise ModelError(f"robot {robot.name}: attitude_deviation needs a free-flyer base")
        quat = q[3:7]
        c = sum(float(self.reference[i]) * quat[i] for i in range(4))
        return 4.0 * (1.0 - c * c)

    def integrand(self, robot, q, qd, qdd):
        return self._value(robot, q)

    def values(self, series):
        return np.array([self._value(series.robot, q) for q in series.q], dtype=float)
