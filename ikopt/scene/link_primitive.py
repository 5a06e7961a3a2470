"""A robot collision primitive: a sphere or a capsule fixed to one frame of the arm."""

from __future__ import annotations

import numpy as np

from ikopt.errors import SceneError
from ikopt.scene import distance


class LinkPrimitive:
    """Points within ``radius`` [m] of the segment ``a``-``b`` [m] given in ``frame``'s
    coordinates (a sphere when b is None or equals a). The primitive moves with the frame:
    its world axis is p(q) + R(q) a, p(q) + R(q) b (:mod:`ikopt.model.symbolic`)."""

    def __init__(self, frame: str, a, radius: float, b=None, name: str = "") -> None:
        self.frame = frame
        self.a = np.asarray(a, dtype=float).reshape(3)
        self.b = self.a.copy() if b is None else np.asarray(b, dtype=float).reshape(3)
        self.radius = float(radius)
        self.name = name or frame
        if not self.radius > 0:
            raise SceneError(f"robot primitive {self.name}: radius = {radius}: must be positive")

    @property
    def is_sphere(self) -> bool:
        return bool(np.all(self.a == self.b))

    @property
    def kind(self) -> str:
        return "sphere" if self.is_sphere else "capsule"

    @property
    def length(self) -> float:
        """Axis length [m] (0 for a sphere)."""
        return float(np.linalg.norm(self.b - self.a))

    def chain(self, tolerance: float) -> tuple[int, float]:
        """The ball chain covering this capsule (:func:`ikopt.scene.distance.chain`)."""
        return distance.chain(self.length, tolerance)

    def check(self, robot) -> None:
        """Raise :class:`SceneError` when ``robot`` has no frame of this name."""
        if not robot.model.existFrame(self.frame):
            raise SceneError(f"robot primitive {self.name}: frame = {self.frame!r}: no such "
                             f"frame in {robot.name}")  # fmt: skip

    def world_axis(self, robot, q):
        """World ends (a, b) [m] of the axis at configuration q (symbolic or numeric)."""
        p, R = robot.frame_functions(self.frame).placement(q)
        return p + R @ self.a.reshape(3, 1), p + R @ self.b.reshape(3, 1)

    def describe(self) -> dict:
        return {"kind": self.kind, "name": self.name, "frame": self.frame, "a_m": self.a.tolist(),
                "b_m": self.b.tolist(), "radius_m": self.radius}  # fmt: skip
