"""Contacts in the simulation: the problem's obstacle scene and the robot's collision geometry
as MuJoCo geoms, so that MuJoCo's own collision detection reports when the simulated robot
touches an obstacle, independently of coal and of ikopt's CasADi distances.

The robot's geometry is either the URDF's collision meshes (``meshes``, the default for a URDF
robot: MuJoCo collides their convex hulls, as coal's check does; primitive collision shapes of
the URDF become MuJoCo's box, sphere, cylinder or capsule) or the scene's declared primitives
(``primitives``: spheres and capsules on frames, the ``robot: fitted`` bounding capsules or the
ones listed), each a geom of its joint's body at the placement Pinocchio gives it; obstacles are world geoms (``box``,
``sphere``, ``capsule``; a half-space is a ``plane`` whose normal points into free space).
Robot geoms collide with obstacles only (``contype``/``conaffinity``), not with one another;
the bodies keep their Pinocchio inertias (the geoms carry no mass). A contact is recorded at
every sample where MuJoCo finds a robot geom and an obstacle at distance <= 0 [m] (the contact
forces then act on the plant, as a real obstacle would)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from ikopt.errors import ConfigError
from ikopt.problem.problem import Problem
from ikopt.simulation.mjcf import MjcfOptions, _quat, _vec

#: Prefixes of the geom names (robot primitives, obstacles).
ROBOT, OBSTACLE = "robot:", "obstacle:"


def _robot_geom(prim, placement: pin.SE3) -> str:
    a = placement.act(prim.a)
    b = placement.act(prim.b)
    name = quoteattr(ROBOT + prim.name)
    common = 'contype="1" conaffinity="0" margin="0" mass="0" rgba="0.2 0.5 0.9 0.4"'
    if prim.is_sphere:
        return f'<geom name={name} type="sphere" size="{prim.radius!r}" pos="{_vec(a)}" {common}/>'
    return (f'<geom name={name} type="capsule" size="{prim.radius!r}" '
            f'fromto="{_vec(np.concatenate([a, b]))}" {common}/>')  # fmt: skip


def _obstacle_geom(obs) -> str:
    name = quoteattr(OBSTACLE + obs.name)
    common = 'contype="0" conaffinity="1" margin="0" rgba="0.9 0.3 0.2 0.5"'
    if obs.kind == "box":
        return (f'<geom name={name} type="box" size="{_vec(obs.half_extents)}" '
                f'pos="{_vec(obs.centre)}" quat="{_quat(obs.rotation)}" {common}/>')  # fmt: skip
    if obs.kind == "sphere":
        return (f'<geom name={name} type="sphere" size="{float(obs.radius)!r}" '
                f'pos="{_vec(obs.centre)}" {common}/>')  # fmt: skip
    if obs.kind == "capsule":
        ends = np.concatenate([obs.a, obs.b])
        return (f'<geom name={name} type="capsule" size="{float(obs.radius)!r}" '
                f'fromto="{_vec(ends)}" {common}/>')  # fmt: skip
    if obs.kind == "half_space":
        n = np.asarray(obs.normal, dtype=float)
        R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), n).matrix()
        return (f'<geom name={name} type="plane" size="0 0 1" pos="{_vec(obs.offset * n)}" '
                f'quat="{_quat(R)}" {common}/>')  # fmt: skip
    raise ConfigError("scene", "obstacles.kind", obs.kind, "no MuJoCo geom for this obstacle")


def _shape(geometry) -> str | None:
    """The MuJoCo type and size of a coal primitive (box, sphere, cylinder, capsule: centred,
    axis z, as MuJoCo's), None for a mesh."""
    kind = type(geometry).__name__
    if kind == "Box":
        return f'type="box" size="{_vec(np.asarray(geometry.halfSide))}"'
    if kind == "Sphere":
        return f'type="sphere" size="{float(geometry.radius)!r}"'
    if kind in ("Cylinder", "Capsule"):
        return (f'type="{kind.lower()}" size="{float(geometry.radius)!r} '
                f'{float(geometry.halfLength)!r}"')  # fmt: skip
    return None


def _mesh_geoms(robot, scene) -> tuple[dict[str, list[str]], list[str], str]:
    """The URDF's collision meshes as MuJoCo mesh geoms (MuJoCo collides their convex hulls, as
    coal's check does): (joint name -> geoms, world geoms, assets). Each mesh is placed on the
    body of its nearest joint the robot keeps, at the placement Pinocchio gives it there (locked
    joints at their neutral value)."""
    from ikopt.scene.exact import ExactChecker

    checker = ExactChecker(robot, scene, "meshes")
    full, gmodel = checker.model, checker.gmodel
    data, gdata = full.createData(), gmodel.createData()
    q_ref = robot.neutral()
    pin.updateGeometryPlacements(full, data, gmodel, gdata, checker.full_q(q_ref))
    pin.forwardKinematics(robot.model, robot.data, q_ref)
    bodies: dict[str, list[str]] = {}
    world, assets = [], []
    for i in range(checker.n_robot):
        obj = gmodel.geometryObjects[i]
        j = obj.parentJoint
        while j > 0 and not robot.model.existJointName(full.names[j]):
            j = full.parents[j]
        owner = robot.model.getJointId(full.names[j]) if j > 0 else 0
        local = robot.data.oMi[owner].inverse() * gdata.oMg[i]
        shape = _shape(obj.geometry)
        if shape is None:
            mesh = f"mesh{i}"
            assets.append(f'<mesh name="{mesh}" file={quoteattr(obj.meshPath)} '
                          f'scale="{_vec(obj.meshScale)}"/>')  # fmt: skip
            shape = f'type="mesh" mesh="{mesh}"'
        geom = (f'<geom name={quoteattr(ROBOT + obj.name)} {shape} '
                f'pos="{_vec(local.translation)}" quat="{_quat(local.rotation)}" contype="1" '
                f'conaffinity="0" margin="0" mass="0" rgba="0.2 0.5 0.9 0.4"/>')  # fmt: skip
        if owner == 0:
            world.append(geom)
        else:
            bodies.setdefault(robot.model.names[owner], []).append(geom)
    return bodies, world, " ".join(assets)


@dataclass(frozen=True)
class ContactModel:
    """The MJCF fragments of a problem's scene: ``bodies`` (joint name -> robot geoms),
    ``world`` (obstacle geoms), ``assets`` (meshes); ``geometry``: ``primitives`` (the scene's
    spheres and capsules) or ``meshes`` (the URDF's collision meshes)."""

    bodies: dict
    world: str
    assets: str = ""
    geometry: str = "primitives"

    @staticmethod
    def of(problem: Problem, geometry: str = "auto") -> ContactModel:
        """The scene of ``problem``'s clearance constraint with the robot's ``geometry``
        (``auto``: the URDF's collision meshes when the robot comes from a URDF, else the
        scene's primitives); a :class:`ConfigError` when the problem has none."""
        constraint = problem.constraint("clearance")
        if constraint is None:
            raise ConfigError("command line", "--contacts", problem.name,
                              "the problem has no obstacle scene")  # fmt: skip
        if geometry == "auto":
            from ikopt.scene.exact import urdf_path

            geometry = "meshes" if urdf_path(problem.robot) is not None else "primitives"
        if geometry not in ("primitives", "meshes"):
            raise ConfigError("command line", "--contact-geometry", geometry,
                              "expected primitives or meshes")  # fmt: skip
        scene, model = constraint.scene, problem.robot.model
        obstacles = [_obstacle_geom(o) for o in scene.obstacles]
        if geometry == "meshes":
            bodies, fixed, assets = _mesh_geoms(problem.robot, scene)
            return ContactModel({k: " ".join(v) for k, v in bodies.items()},
                                " ".join([*fixed, *obstacles]), assets, geometry)  # fmt: skip
        bodies = {}
        fixed = []  # primitives on frames fixed to the world (the robot's base)
        for prim in scene.primitives:
            prim.check(problem.robot)
            frame = model.frames[model.getFrameId(prim.frame)]
            geom = _robot_geom(prim, frame.placement)
            if frame.parentJoint == 0:
                fixed.append(geom)
            else:
                bodies.setdefault(model.names[frame.parentJoint], []).append(geom)
        world = " ".join([*fixed, *obstacles])
        return ContactModel({k: " ".join(v) for k, v in bodies.items()}, world)

    def options(self, options: MjcfOptions) -> MjcfOptions:
        """``options`` with contacts on and the scene's geoms."""
        return dataclasses.replace(options, contacts=True, extra_worldbody=self.world,
                                   extra_bodies=self.bodies, extra_assets=self.assets)  # fmt: skip

    @staticmethod
    def contacts_at(mjmodel, data, t: float) -> list[tuple[float, str, str, float]]:
        """(t [s], robot geom, obstacle, distance [m]) of every robot-obstacle contact now."""
        out = []
        for i in range(data.ncon):
            c = data.contact[i]
            if c.dist > 0:
                continue
            a, b = mjmodel.geom(c.geom1).name, mjmodel.geom(c.geom2).name
            if a.startswith(OBSTACLE):
                a, b = b, a
            if a.startswith(ROBOT) and b.startswith(OBSTACLE):
                out.append((t, a[len(ROBOT) :], b[len(OBSTACLE) :], float(c.dist)))
        return out
