"""The :class:`Scene`: obstacles, the robot's collision primitives and the safety margin."""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ikopt.errors import SceneError
from ikopt.scene import distance
from ikopt.scene.link_primitive import LinkPrimitive

#: Default ball-chain tolerance [m] (:mod:`ikopt.scene.distance`).
TOLERANCE = 0.005


def non_adjacent_pairs(model, joints: list[int]) -> list[tuple[int, int]]:
    """Index pairs (i < j) of ``joints`` (Pinocchio joint indices of ``model``) that are
    neither the same joint nor a joint and its parent: the pairs self-collision checks."""
    out = []
    for i in range(len(joints)):
        for j in range(i + 1, len(joints)):
            a, b = joints[i], joints[j]
            if a != b and model.parents[a] != b and model.parents[b] != a:
                out.append((i, j))
    return out


@dataclass(frozen=True, eq=False)
class Scene:
    """``obstacles`` (Sphere, Capsule, Box, HalfSpace, fixed in the world), the robot's
    ``primitives`` (:class:`LinkPrimitive`), the clearance ``margin`` [m] every primitive keeps
    from every obstacle, and the ball-chain ``tolerance`` [m] of capsule-box and
    capsule-capsule distances (their constraint rows are at most this much conservative).

    ``self_collision``: also keep ``margin`` between every two robot primitives on links that
    are not adjacent (the same joint, or a joint and its parent, are excluded): each pair's rows
    are the first primitive's ball chain against the second's exact capsule. The pairs depend
    on the robot's kinematic tree, so they are found when :meth:`function` first sees a robot
    (the rows of the last robot seen name :meth:`pairs`)."""

    obstacles: tuple
    primitives: tuple[LinkPrimitive, ...]
    margin: float = 0.0
    tolerance: float = TOLERANCE
    self_collision: bool = False
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "primitives", tuple(self.primitives))
        if not self.obstacles:
            raise SceneError("scene: obstacles = []: give at least one obstacle")
        if not self.primitives:
            raise SceneError("scene: robot = []: give at least one robot primitive")
        if not self.margin >= 0:
            raise SceneError(f"scene: margin = {self.margin}: cannot be negative")
        if not self.tolerance > 0:
            raise SceneError(f"scene: tolerance = {self.tolerance}: must be positive")
        names = [o.name for o in self.obstacles]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise SceneError(f"scene: obstacle name = {sorted(dup)[0]!r}: used twice")

    def __getstate__(self) -> dict:
        # the cached CasADi functions and coal checkers are rebuilt where the scene lands
        return {k: v for k, v in self.__dict__.items() if k != "_cache"}

    def __setstate__(self, state: dict) -> None:
        for k, v in state.items():
            object.__setattr__(self, k, v)
        object.__setattr__(self, "_cache", {})

    def pairs(self) -> list[tuple[str, str]]:
        """(primitive name, obstacle or primitive name) of every constraint row, in row order."""
        out = []
        for prim in self.primitives:
            n, _ = prim.chain(self.tolerance)
            for obs in self.obstacles:
                rows = obs.capsule_rows(ca.DM.zeros(3), ca.DM.ones(3), 0.0, n, 0.0)
                out += [(prim.name, obs.name)] * len(rows)
        if self.self_collision:
            pairs = self._cache.get("self_pairs")
            if pairs is None:
                raise SceneError("scene: self_collision = true: the pairs are known once the "
                                 "scene has seen its robot (Scene.function(robot))")  # fmt: skip
            for i, j in pairs:
                a, b = self.primitives[i], self.primitives[j]
                out += [(a.name, b.name)] * a.chain(self.tolerance)[0]
        return out

    def self_pairs(self, robot) -> list[tuple[int, int]]:
        """Index pairs (i < j) of the primitives on non-adjacent links of ``robot``."""
        model = robot.model
        joint = [model.frames[model.getFrameId(p.frame)].parentJoint for p in self.primitives]
        return non_adjacent_pairs(model, joint)

    def rows(self, robot, q) -> list:
        """The constraint rows [m] at configuration q (SX or MX column)."""
        out = []
        axes = [prim.world_axis(robot, q) for prim in self.primitives]
        for prim, (a, b) in zip(self.primitives, axes):
            n, extra = prim.chain(self.tolerance)
            for obs in self.obstacles:
                out += obs.capsule_rows(a, b, prim.radius, n, extra)
        if self.self_collision:
            for i, j in self.self_pairs(robot):
                (a, b), (c, d) = axes[i], axes[j]
                other = self.primitives[j]

                def to_other(p, c=c, d=d, r=other.radius, sphere=other.is_sphere):
                    return distance.point_segment(p, c, d, degenerate=sphere) - r

                n, extra = self.primitives[i].chain(self.tolerance)
                out += distance.chain_rows(to_other, a, b, self.primitives[i].radius, n, extra)
        return out

    def function(self, robot) -> ca.Function:
        """The named ``clearance`` function q -> d (rows,) [m] of ``robot`` (built once)."""
        key = id(robot)
        if key not in self._cache:
            for prim in self.primitives:
                prim.check(robot)
            q = ca.SX.sym("q", robot.nq)
            d = ca.vertcat(*self.rows(robot, q))
            if self.self_collision:
                self._cache["self_pairs"] = self.self_pairs(robot)
            self._cache[key] = (robot, ca.Function("clearance", [q], [d], ["q"], ["d"],
                                                   {"cse": True}))  # fmt: skip
        return self._cache[key][1]

    def distances(self, robot, Q: np.ndarray) -> np.ndarray:
        """Constraint rows at every configuration of Q (K, nq): (K, rows) [m]."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        fn = self.function(robot)
        return np.asarray(fn.map(len(Q))(Q.T)).T.reshape(len(Q), -1)

    def check_start(self, robot, point: np.ndarray | None, q: np.ndarray | None) -> None:
        """Refuse an obstacle containing the path's start ``point`` [m] (task frame position),
        and a start configuration ``q`` whose primitives penetrate an obstacle."""
        if point is not None:
            p = np.zeros(3)
            p[: len(point)] = point
            for obs in self.obstacles:
                d = float(obs.point_distance(ca.DM(p)))
                if d < 0:
                    raise SceneError(f"scene: obstacle {obs.name} contains the path's start point "
                                     f"{p.round(6).tolist()} (depth {-d:.4g} m)")  # fmt: skip
        if q is not None:
            d = self.distances(robot, q)[0]
            k = int(np.argmin(d))
            if d[k] < 0:
                prim, obs = self.pairs()[k]
                raise SceneError(f"scene: obstacle {obs} overlaps robot primitive {prim} at the "
                                 f"start configuration (depth {-d[k]:.4g} m)")  # fmt: skip

    def describe(self) -> dict:
        return {"margin_m": self.margin, "tolerance_m": self.tolerance,
                "self_collision": self.self_collision,
                "obstacles": [o.describe() for o in self.obstacles],
                "robot": [p.describe() for p in self.primitives]}  # fmt: skip
