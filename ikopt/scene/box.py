"""A box obstacle (a fixture, a wall, a table as a slab)."""

from __future__ import annotations

import numpy as np

from ikopt.errors import SceneError
from ikopt.scene import distance


class Box:
    """The box |R^T (x - centre)| <= half_extents [m]; ``rotation`` (3 x 3) is world-from-box.
    Distances are the smoothed ones of :func:`ikopt.scene.distance.box_point` (``smoothing``
    eps [m]: they are at most eps below the true ones)."""

    kind = "box"

    def __init__(self, centre, half_extents, rotation=None, name: str = "box",
                 smoothing: float = distance.SMOOTHING) -> None:  # fmt: skip
        self.centre = np.asarray(centre, dtype=float).reshape(3)
        self.half_extents = np.asarray(half_extents, dtype=float).reshape(3)
        self.rotation = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
        self.name = name
        self.smoothing = float(smoothing)
        if np.any(~(self.half_extents > 0)):
            raise SceneError(
                f"obstacle {name}: half_extents = {self.half_extents.tolist()}: must be positive"
            )
        if not np.allclose(self.rotation.T @ self.rotation, np.eye(3), atol=1e-9):
            raise SceneError(f"obstacle {name}: rotation: not a rotation matrix")
        if not self.smoothing >= 0:
            raise SceneError(f"obstacle {name}: smoothing = {smoothing}: cannot be negative")

    def point_distance(self, p):
        """Smoothed signed distance [m] from p (3,) to the surface."""
        return distance.box_point(p, self.centre, self.rotation, self.half_extents, self.smoothing)

    def capsule_rows(self, a, b, radius: float, n: int, extra: float) -> list:
        """The ball chain (``n`` balls of radius ``radius + extra`` [m]), one row per ball."""
        return distance.chain_rows(self.point_distance, a, b, radius, n, extra)

    def describe(self) -> dict:
        return {"kind": self.kind, "name": self.name, "centre_m": self.centre.tolist(),
                "half_extents_m": self.half_extents.tolist(),
                "rotation": self.rotation.tolist(), "smoothing_m": self.smoothing}  # fmt: skip
