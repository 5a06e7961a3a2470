"""A spherical obstacle."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ikopt.errors import SceneError
from ikopt.scene import distance


class Sphere:
    """Ball of ``radius`` [m] about ``centre`` [m] (world frame); a circle for a planar arm."""

    kind = "sphere"

    def __init__(self, centre, radius: float, name: str = "sphere") -> None:
        self.centre = np.asarray(centre, dtype=float).reshape(3)
        self.radius = float(radius)
        self.name = name
        if not self.radius > 0:
            raise SceneError(f"obstacle {name}: radius = {radius}: must be positive")

    def point_distance(self, p):
        """Signed distance [m] from p (3,) to the surface."""
        return distance.norm(p - ca.DM(self.centre)) - self.radius

    def capsule_rows(self, a, b, radius: float, n: int, extra: float) -> list:
        """Distances [m] of a capsule (axis a-b [m], ``radius`` [m]) whose minimum is its
        clearance: here one exact row (``n``, ``extra``: the ball chain, unused)."""
        return [distance.point_segment(ca.DM(self.centre), a, b, n == 1) - self.radius - radius]

    def describe(self) -> dict:
        return {"kind": self.kind, "name": self.name, "centre_m": self.centre.tolist(),
                "radius_m": self.radius}  # fmt: skip
