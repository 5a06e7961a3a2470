"""The exact clearance check, independent of the NLP's CasADi distances: Pinocchio's
``GeometryModel`` with coal (hpp-fcl's successor) computes the signed minimum distance between
the robot's collision geometry and every obstacle (GJK, EPA for penetration depths).

The robot's geometry is either its URDF collision meshes (``geometry="meshes"``; each mesh is
replaced by its convex hull so that penetrations get a signed depth; the URDF's full model is
rebuilt and the arm's joints copied in by name, locked joints at neutral) or the scene's declared
primitives as coal spheres and capsules (``geometry="primitives"``). Obstacles are coal shapes;
boxes are exact here (the NLP's smoothing is not).

:func:`trajectory_clearance` resamples the joint trajectory ``factor`` times finer than its grid
(a not-a-knot cubic spline through the nodes) and reports the worst clearance and where.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ikopt.errors import SceneError
from ikopt.scene.scene import non_adjacent_pairs

log = logging.getLogger(__name__)


def _coal_obstacle(obs):
    """(coal shape, world placement) of an obstacle."""
    import coal
    import pinocchio as pin

    if obs.kind == "sphere":
        return coal.Sphere(obs.radius), pin.SE3(np.eye(3), obs.centre)
    if obs.kind == "capsule":
        return _capsule(obs.a, obs.b, obs.radius)
    if obs.kind == "box":
        return coal.Box(*(2 * obs.half_extents)), pin.SE3(obs.rotation, obs.centre)
    if obs.kind == "half_space":
        return coal.Halfspace(obs.normal, obs.offset), pin.SE3.Identity()
    raise SceneError(f"obstacle {obs.name}: kind {obs.kind!r} has no coal shape")


def _capsule(a, b, radius):
    """A coal capsule (axis z, centred) on segment a-b [m] and its placement (or a sphere)."""
    import coal
    import pinocchio as pin

    axis = np.asarray(b, float) - np.asarray(a, float)
    length = float(np.linalg.norm(axis))
    mid = 0.5 * (np.asarray(a, float) + np.asarray(b, float))
    if length == 0:
        return coal.Sphere(radius), pin.SE3(np.eye(3), mid)
    z = axis / length
    R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), z).matrix()
    return coal.Capsule(radius, length), pin.SE3(R, mid)


def urdf_path(robot) -> Path | None:
    """The URDF the robot was loaded from (its ``source``), or None."""
    src = Path(str(robot.source)) if robot.source else None
    return src if src is not None and src.suffix == ".urdf" and src.is_file() else None


@dataclass(frozen=True)
class Clearance:
    """Worst signed clearance [m] along a resampled trajectory: ``minimum`` at time ``t`` [s]
    between ``robot_geometry`` and ``obstacle``; ``per_sample`` (S,) the minimum over pairs at
    each of the S = factor * N + 1 samples ``t_samples`` [s]; ``geometry``: meshes or
    primitives."""

    minimum: float
    t: float
    robot_geometry: str
    obstacle: str
    geometry: str
    factor: int
    t_samples: np.ndarray
    per_sample: np.ndarray

    def summary(self) -> dict:
        return {"min_clearance_m": self.minimum, "at_t_s": self.t,
                "robot_geometry": self.robot_geometry, "obstacle": self.obstacle,
                "geometry": self.geometry, "resampling_factor": self.factor,
                "samples": len(self.t_samples)}  # fmt: skip


class ExactChecker:
    """coal distances of one robot's geometry against a scene's obstacles (and between its own
    geometries on non-adjacent links when the scene asks for self-collision)."""

    def __init__(self, robot, scene, geometry: str = "auto") -> None:
        import pinocchio as pin

        self.robot, self.scene = robot, scene
        path = urdf_path(robot)
        if geometry == "auto":
            geometry = "meshes" if path is not None else "primitives"
        self.geometry = geometry
        if geometry == "meshes":
            if path is None:
                raise SceneError(f"robot {robot.name} has no URDF: check its primitives")
            model = pin.buildModelFromUrdf(str(path))
            gmodel = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION,
                                           package_dirs=_package_dirs(path))  # fmt: skip
            for obj in gmodel.geometryObjects:
                if hasattr(obj.geometry, "buildConvexHull"):
                    obj.geometry.buildConvexHull(True, "Qt")
                    obj.geometry = obj.geometry.convex
        elif geometry == "primitives":
            model = robot.model
            gmodel = pin.GeometryModel()
            for prim in scene.primitives:
                fid = model.getFrameId(prim.frame)
                frame = model.frames[fid]
                shape, local = _capsule(prim.a, prim.b, prim.radius)
                gmodel.addGeometryObject(pin.GeometryObject(
                    prim.name, frame.parentJoint, fid, frame.placement * local, shape))  # fmt: skip
        else:
            raise SceneError(f"geometry = {geometry!r}: expected auto, meshes or primitives")
        self.n_robot = len(gmodel.geometryObjects)
        self.robot_names = [o.name for o in gmodel.geometryObjects]
        for obs in scene.obstacles:
            shape, M = _coal_obstacle(obs)
            gmodel.addGeometryObject(pin.GeometryObject(f"obstacle:{obs.name}", 0, 0, M, shape))
        self.pairs = []
        for i in range(self.n_robot):
            for k in range(len(scene.obstacles)):
                gmodel.addCollisionPair(pin.CollisionPair(i, self.n_robot + k))
                self.pairs.append((self.robot_names[i], scene.obstacles[k].name))
        if scene.self_collision:
            self._add_self_pairs(model, gmodel)
        self.model, self.gmodel = model, gmodel
        self.data, self.gdata = model.createData(), gmodel.createData()
        self._map = _joint_map(robot.model, model) if model is not robot.model else None

    def _add_self_pairs(self, model, gmodel) -> None:
        """Collision pairs of the robot's geometries on non-adjacent joints (as the scene's
        self-collision rows: the same joint, or a joint and its parent, are excluded)."""
        import pinocchio as pin

        joints = [o.parentJoint for o in gmodel.geometryObjects[: self.n_robot]]
        for i, j in non_adjacent_pairs(model, joints):
            gmodel.addCollisionPair(pin.CollisionPair(i, j))
            self.pairs.append((self.robot_names[i], self.robot_names[j]))

    def full_q(self, q: np.ndarray) -> np.ndarray:
        """The checker model's configuration for the arm's q [rad]."""
        if self._map is None:
            return np.asarray(q, dtype=float)
        import pinocchio as pin

        out = pin.neutral(self.model)
        for src, dst, n in self._map:
            out[dst : dst + n] = q[src : src + n]
        return out

    def distances(self, q: np.ndarray) -> np.ndarray:
        """Signed distance [m] of every (robot geometry, obstacle) pair at q."""
        import pinocchio as pin

        pin.computeDistances(self.model, self.data, self.gmodel, self.gdata, self.full_q(q))
        return np.array([r.min_distance for r in self.gdata.distanceResults])

    def clearance(self, t: np.ndarray, Q: np.ndarray, factor: int = 10) -> Clearance:
        """Worst clearance along joint positions Q (N+1, nq) at times t (N+1,) [s], resampled
        ``factor`` times finer (cubic spline through the nodes)."""
        from scipy.interpolate import CubicSpline

        t = np.asarray(t, dtype=float)
        ts = np.linspace(t[0], t[-1], factor * (len(t) - 1) + 1)
        Qs = CubicSpline(t, np.asarray(Q, dtype=float), axis=0)(ts) if factor > 1 else Q
        D = np.array([self.distances(q) for q in Qs])
        i, k = np.unravel_index(int(np.argmin(D)), D.shape)
        robot_geom, obstacle = self.pairs[k]
        return Clearance(minimum=float(D[i, k]), t=float(ts[i]), robot_geometry=robot_geom,
                         obstacle=obstacle, geometry=self.geometry, factor=factor,
                         t_samples=ts, per_sample=D.min(axis=1))  # fmt: skip


def _package_dirs(path: Path) -> list[str]:
    """Folders that ``package://`` mesh paths may be relative to (the URDF's ancestors)."""
    return [str(p) for p in path.parents]


def _joint_map(reduced, full) -> list[tuple[int, int, int]]:
    """(index in reduced q, index in full q, nq) for every joint of the reduced model."""
    out = []
    for j in range(1, reduced.njoints):
        name = reduced.names[j]
        if not full.existJointName(name):
            raise SceneError(f"joint {name} of the arm is not in its URDF")
        jf = full.joints[full.getJointId(name)]
        jr = reduced.joints[j]
        out.append((jr.idx_q, jf.idx_q, jr.nq))
    return out


def checker_for(robot, scene, geometry: str = "auto") -> ExactChecker:
    """The scene's :class:`ExactChecker` for ``robot`` (built once, kept by the scene)."""
    key = ("exact", id(robot), geometry)
    if key not in scene._cache:
        scene._cache[key] = (robot, ExactChecker(robot, scene, geometry))
    return scene._cache[key][1]


def trajectory_clearance(problem_or_robot, scene, t, Q, factor: int = 10,
                         geometry: str = "auto") -> Clearance:  # fmt: skip
    """:meth:`ExactChecker.clearance` in one call (a robot, or a problem's robot)."""
    robot = getattr(problem_or_robot, "robot", problem_or_robot)
    return checker_for(robot, scene, geometry).clearance(t, Q, factor)
