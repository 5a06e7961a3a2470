"""A half-space obstacle (a table top, a floor, a wall of infinite extent)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ikopt.errors import SceneError


class HalfSpace:
    """The solid n . x <= offset [m] (``normal`` n points out of the solid, into free space)."""

    kind = "half_space"

    def __init__(self, normal, offset: float, name: str = "half_space") -> None:
        n = np.asarray(normal, dtype=float).reshape(3)
        if not np.linalg.norm(n) > 0:
            raise SceneError(f"obstacle {name}: normal = {n.tolist()}: must be nonzero")
        self.normal = n / np.linalg.norm(n)
        self.offset = float(offset)
        self.name = name

    def point_distance(self, p):
        """Signed distance [m] from p (3,) to the boundary plane."""
        return ca.dot(ca.DM(self.normal), p) - self.offset

    def capsule_rows(self, a, b, radius: float, n: int, extra: float) -> list:
        """Exact: one row per end of the axis (the nearer end is the capsule's closest point)."""
        if n == 1:
            return [self.point_distance(a) - radius]
        return [self.point_distance(a) - radius, self.point_distance(b) - radius]

    def describe(self) -> dict:
        return {"kind": self.kind, "name": self.name, "normal": self.normal.tolist(),
                "offset_m": self.offset}  # fmt: skip
