"""The problem YAML's ``scene`` into a :class:`~ikopt.scene.Scene` (obstacles, the robot's
collision primitives, the margin), checked against the robot and the path's start."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from ikopt.config import schema
from ikopt.config.parse import Reader
from ikopt.errors import SceneError
from ikopt.scene import Box, Capsule, HalfSpace, LinkPrimitive, Scene, Sphere

_NEEDS = {
    schema.ObstacleKind.SPHERE: ("centre", "radius"),
    schema.ObstacleKind.CAPSULE: ("a", "b", "radius"),
    schema.ObstacleKind.BOX: ("centre", "half_extents"),
    schema.ObstacleKind.HALF_SPACE: ("normal", "offset"),
}


def _obstacle(spec: schema.ObstacleYaml, k: int, reader: Reader, rotation_of):
    key = f"scene.obstacles[{k}]"
    for name in _NEEDS[spec.kind]:
        if getattr(spec, name) is None:
            reader.fail(f"{key}.{name}", None, f"a {spec.kind.value} needs it")
    for name in ("radius",):
        value = getattr(spec, name)
        if value is not None and not value > 0:
            reader.fail(f"{key}.{name}", value, "must be positive")
    if spec.half_extents is not None and min(spec.half_extents) <= 0:
        reader.fail(f"{key}.half_extents", list(spec.half_extents), "must be positive")
    label = spec.name or f"{spec.kind.value}{k}"
    try:
        if spec.kind is schema.ObstacleKind.SPHERE:
            return Sphere(spec.centre, spec.radius, name=label)
        if spec.kind is schema.ObstacleKind.CAPSULE:
            return Capsule(spec.a, spec.b, spec.radius, name=label)
        if spec.kind is schema.ObstacleKind.BOX:
            R = None if spec.orientation is None else rotation_of(spec.orientation,
                                                                  f"{key}.orientation")  # fmt: skip
            return Box(spec.centre, spec.half_extents, R, name=label, smoothing=spec.smoothing)
        return HalfSpace(spec.normal, spec.offset, name=label)
    except SceneError as exc:
        reader.fail(key, dataclasses.asdict(spec), str(exc))


def _primitives(spec, robot, reader: Reader) -> tuple[LinkPrimitive, ...]:
    if isinstance(spec, str):
        from ikopt.scene.exact import urdf_path
        from ikopt.scene.fit import fitted_primitives

        if spec != "fitted":
            reader.fail("scene.robot", spec, "expected 'fitted' or a list of primitives")
        path = urdf_path(robot)
        if path is None:
            reader.fail("scene.robot", spec, f"robot {robot.name} has no URDF meshes to fit")
        return fitted_primitives(path, robot)
    out = []
    for k, p in enumerate(spec):
        key = f"scene.robot[{k}]"
        if not robot.model.existFrame(p.frame):
            reader.fail(f"{key}.frame", p.frame, f"no frame named {p.frame!r} in {robot.name}")
        if not p.radius > 0:
            reader.fail(f"{key}.radius", p.radius, "must be positive")
        out.append(LinkPrimitive(p.frame, p.a, p.radius, b=p.b, name=p.name or p.frame))
    return tuple(out)


def read_scene(spec: schema.SceneYaml, robot, task, start_q, reader: Reader, rotation_of) -> Scene:
    """The scene, refused (one line naming the key) when an obstacle contains the path's start
    point or overlaps the start configuration's primitives (``start_q``, when known)."""
    if spec.margin < 0:
        reader.fail("scene.margin", spec.margin, "cannot be negative")
    if not spec.obstacles:
        reader.fail("scene.obstacles", [], "give at least one obstacle")
    obstacles = [_obstacle(o, k, reader, rotation_of) for k, o in enumerate(spec.obstacles)]
    names = [o.name for o in obstacles]
    for k, n in enumerate(names):
        if names.index(n) != k:
            reader.fail(f"scene.obstacles[{k}].name", n, "used twice")
    primitives = _primitives(spec.robot, robot, reader)
    if not primitives:
        reader.fail("scene.robot", [], "give at least one primitive")
    scene = Scene(obstacles, primitives, margin=spec.margin, tolerance=spec.tolerance,
                  self_collision=spec.self_collision)  # fmt: skip
    point = np.zeros(3)
    start = np.asarray(task.reference_points(np.zeros(1))[0], dtype=float)
    point[: len(start)] = start
    for k, obs in enumerate(obstacles):
        depth = -float(obs.point_distance(ca.DM(point)))
        if depth >= 0:
            reader.fail(f"scene.obstacles[{k}]", obs.name, f"contains the path's start point "
                        f"{point.round(6).tolist()} [m] (depth {depth:.4g} m)")  # fmt: skip
    if start_q is not None:
        try:
            scene.check_start(robot, None, start_q)
        except SceneError as exc:
            reader.fail("scene", "start configuration", str(exc).split(": ", 1)[1])
    return scene
