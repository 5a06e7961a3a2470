"""Obstacle clearance: every robot primitive keeps the scene's margin [m] from every obstacle at
every node (:mod:`ikopt.scene`; how each distance is made smooth and its error bound are in
:mod:`ikopt.scene.distance`)."""

from __future__ import annotations

import numpy as np

from ikopt.constraints.base import Constraint
from ikopt.scene import Scene


class ObstacleClearance(Constraint):
    """d_k(q) >= margin [m] for every row k of ``scene.rows`` (one per primitive-obstacle pair,
    or per ball of a chain). The expression depends on q alone: the frames' symbolic placements
    (:mod:`ikopt.model.symbolic`) give Ipopt exact first and second derivatives."""

    name = "clearance"
    unit = "m"

    def __init__(self, scene: Scene) -> None:
        self.scene = scene

    def expression(self, robot, q, qd, qdd):
        return self.scene.function(robot)(q)

    def bounds(self):
        n = len(self.scene.pairs())
        return np.full(n, self.scene.margin), np.full(n, np.inf)

    def values(self, series):
        return self.scene.distances(series.robot, series.q)

    def configuration_values(self, robot, Q: np.ndarray) -> np.ndarray:
        """The rows at configurations Q (K, nq): (K, rows) [m]."""
        return self.scene.distances(robot, Q)

    def penetration(self, robot, Q: np.ndarray) -> np.ndarray:
        """Sum over configurations of Q (C, nodes, nq) of the largest shortfall below the margin
        [m]: 0 for a trajectory that keeps the margin at every node (C,)."""
        C, N, nq = Q.shape
        D = self.configuration_values(robot, Q.reshape(C * N, nq)).reshape(C, N, -1)
        return np.maximum(self.scene.margin - D.min(axis=2), 0.0).sum(axis=1)

    def describe(self) -> dict:
        return {"kind": self.name, "unit": self.unit, "rows": len(self.scene.pairs()),
                "scene": self.scene.describe()}  # fmt: skip

    def __repr__(self) -> str:
        s = self.scene
        return (f"ObstacleClearance({len(s.obstacles)} obstacles, {len(s.primitives)} "
                f"primitives, margin {s.margin} m)")  # fmt: skip
