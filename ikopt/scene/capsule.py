"""A capsule obstacle (a rod, a post, the other arm's link)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ikopt.errors import SceneError
from ikopt.scene import distance


class Capsule:
    """Points within ``radius`` [m] of the segment ``a``-``b`` [m] (world frame)."""

    kind = "capsule"

    def __init__(self, a, b, radius: float, name: str = "capsule") -> None:
        self.a = np.asarray(a, dtype=float).reshape(3)
        self.b = np.asarray(b, dtype=float).reshape(3)
        self.radius = float(radius)
        self.name = name
        if not self.radius > 0:
            raise SceneError(f"obstacle {name}: radius = {radius}: must be positive")
        if np.linalg.norm(self.b - self.a) == 0:
            raise SceneError(f"obstacle {name}: a = b = {self.a.tolist()}: give a sphere")

    def point_distance(self, p):
        """Signed distance [m] from p (3,) to the surface."""
        return distance.point_segment(p, ca.DM(self.a), ca.DM(self.b)) - self.radius

    def capsule_rows(self, a, b, radius: float, n: int, extra: float) -> list:
        """Segment-segment distance by the ball chain of :mod:`ikopt.scene.distance` (``n``
        balls of radius ``radius + extra`` [m]), one row per ball."""
        return distance.chain_rows(self.point_distance, a, b, radius, n, extra)

    def describe(self) -> dict:
        return {"kind": self.kind, "name": self.name, "a_m": self.a.tolist(),
                "b_m": self.b.tolist(), "radius_m": self.radius}  # fmt: skip
