"""``view.html``: a self-contained page that plays the arm along each optimum of a result.

The page is a meshcat viewer (three.js inside meshcat's prebuilt ``main.min.js``, about 850 kB,
inlined) driven by meshcat's own msgpack commands, which this module builds with meshcat's Python
API (``meshcat.Visualizer`` over a recording window, ``meshcat.geometry``,
``meshcat.animation``). It holds:

* one set of geometry, shared by every optimum: the URDF's meshes for URDF and
  example-robot-data arms (simplified to a triangle budget, see :data:`MAX_TRIANGLES`), or, for
  built-in and chain arms, a box along every link between joint frames and a cylinder on every
  joint axis; each piece hangs under the node of the joint that carries it;
* the reference path (a line through the task's points and a dot at every node) and a marker on
  the reference point of the current time;
* one meshcat animation per optimum (position and orientation keyframes of the joint nodes at the
  trajectory's nodes), the first loaded; a small selector above the viewer swaps them, and
  meshcat's *Animations* panel gives play, pause, reset, the time slider and the speed.

The URL fragment selects what the page shows first, for screenshots and links:
``view.html#optimum=2&t=0.5&hide=robot,reference&controls=0`` (optimum 2, paused at t = 0.5 s,
robot and reference hidden, no control panels).

Why meshcat and not viser: a meshcat scene is one JavaScript file plus the commands, so the page
works from ``file://`` with no server, and animations play in the browser. viser renders from a
running Python websocket server; its static embedding replays a ``.viser`` recording with its
client build, which has to be served over HTTP beside the recording: not a single file that opens
offline. ``Visualizer.static_html()`` itself asks meshcat's ZMQ server subprocess for the scene,
so this module records the same commands without a server and writes the page the same way
(the script inlined, then the commands), decoding them in order instead of through ``fetch``.
"""

from __future__ import annotations

import base64
import html
import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ikopt.errors import IkoptError
from ikopt.evaluation import JointTrajectory
from ikopt.model.robot import Robot, TaskSpace
from ikopt.problem.problem import Problem

log = logging.getLogger(__name__)

VIEW_FILE = "view.html"

#: Triangle budget [-] of all URDF meshes together; larger meshes are simplified by vertex
#: clustering until they fit (the Panda's visual meshes have 135k triangles, 10 MB of COLLADA).
MAX_TRIANGLES = 30000

#: Most keyframes [-] per optimum; longer trajectories (local methods at dt = 1 ms) are strided.
MAX_KEYFRAMES = 400

LINK_COLOUR = 0xC8CDD2  # arms without meshes, and URDF meshes without a material colour
JOINT_COLOUR = 0x3A4A5C
REFERENCE_COLOUR = 0xD62728
MARKER_COLOUR = 0xFF7F0E
OBSTACLE_COLOUR = 0x8C564B
#: Half-spaces are drawn as a square slab this wide [m] and thick [m], its top on the plane.
HALF_SPACE_SIZE, HALF_SPACE_THICKNESS = 2.0, 0.01
_PINOCCHIO_DEFAULT_RGBA = (0.9, 0.9, 0.9, 1.0)


# -- recording meshcat commands -------------------------------------------------------------------
class _Recorder:
    """Stands in for meshcat's ``ViewerWindow``: keeps every command, msgpack-encoded."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower(), force_float_precision="single"))


def _visualizer(recorder: _Recorder):
    import meshcat

    return meshcat.Visualizer(window=recorder)


# -- the robot's geometry --------------------------------------------------------------------------
@dataclass
class Part:
    """A piece of geometry fixed to joint ``joint`` of the robot's model (0 = the world).

    placement: 4 x 4 pose [m] in the joint frame; obj: the meshcat object (geometry + material).
    """

    joint: int
    name: str
    placement: np.ndarray
    obj: object


def _colour(rgba) -> int:
    r, g, b = (round(255 * float(np.clip(c, 0, 1))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def robot_parts(robot: Robot, meshes: str = "visual") -> list[Part]:
    """The robot's geometry: its URDF's ``meshes`` (``visual`` or ``collision``) when it has a
    URDF whose meshes load, else boxes and cylinders between joint frames."""
    if meshes not in ("visual", "collision"):
        raise IkoptError(f"meshes must be 'visual' or 'collision', not {meshes!r}")
    source = Path(robot.source) if robot.source else None
    if source is not None and source.suffix.lower() == ".urdf" and source.is_file():
        key = (str(source.resolve()), source.stat().st_mtime, meshes, tuple(robot.model.names))
        if key not in _URDF_CACHE:
            try:
                _URDF_CACHE[key] = _urdf_parts(robot, source, meshes)
            except (RuntimeError, ValueError, IkoptError) as exc:
                log.warning("robot %s: URDF geometry not loaded (%s); drawing links as boxes",
                            robot.name, exc)  # fmt: skip
                _URDF_CACHE[key] = []
        if _URDF_CACHE[key]:
            return list(_URDF_CACHE[key])
    return skeleton_parts(robot)


#: URDF geometry already loaded in this process (loading and simplifying the Panda's meshes
#: takes about 1.5 s), by (file, modification time, meshes, joint names).
_URDF_CACHE: dict[tuple, list[Part]] = {}


def _package_dirs(urdf: Path) -> list[str]:
    """Folders where ``package://NAME/...`` may resolve: every ancestor of the URDF's folder."""
    return [str(p) for p in urdf.resolve().parents]


def _urdf_parts(robot: Robot, urdf: Path, meshes: str) -> list[Part]:
    import meshcat.geometry as mg

    full = pin.buildModelFromUrdf(str(urdf))
    kind = pin.GeometryType.VISUAL if meshes == "visual" else pin.GeometryType.COLLISION
    geom = pin.buildGeomFromUrdf(full, str(urdf), kind, package_dirs=_package_dirs(urdf))
    locked = [full.getJointId(n) for n in full.names[1:] if n not in robot.model.names]
    model = full
    if locked:
        model, geom = pin.buildReducedModel(full, geom, locked, pin.neutral(full))
    if list(model.names) != list(robot.model.names):
        raise IkoptError(f"the URDF's joints {list(model.names)} differ from the model's")
    loaded = []
    for obj in geom.geometryObjects:
        shape = _shape(obj, mg)
        if shape is None:
            log.info("robot %s: geometry %s (%s) skipped", robot.name, obj.name,
                     type(obj.geometry).__name__)  # fmt: skip
            continue
        rgba = tuple(float(c) for c in obj.meshColor)
        colour = LINK_COLOUR if np.allclose(rgba, _PINOCCHIO_DEFAULT_RGBA) else _colour(rgba)
        loaded.append((obj, shape, colour, rgba[3]))
    meshes_total = sum(len(s[1]) for _, s, _, _ in loaded if isinstance(s, tuple))
    parts = []
    for obj, shape, colour, alpha in loaded:
        if isinstance(shape, tuple):
            vertices, faces = shape
            if meshes_total > MAX_TRIANGLES:
                budget = max(200, int(MAX_TRIANGLES * len(faces) / meshes_total))
                vertices, faces = simplify(vertices, faces, budget)
            shape = mg.TriangularMeshGeometry(vertices, faces)
        material = mg.MeshPhongMaterial(color=colour, opacity=alpha, flatShading=False)
        parts.append(
            Part(obj.parentJoint, obj.name, obj.placement.homogeneous, mg.Mesh(shape, material))
        )
    return parts


def _shape(obj, mg):
    """A meshcat geometry, or (vertices [m], faces) of a triangle mesh, for a GeometryObject."""
    import coal

    g = obj.geometry
    if isinstance(g, coal.BVHModelBase):
        vertices = np.asarray(g.vertices(), dtype=float)
        faces = np.array([[t[0], t[1], t[2]] for t in map(g.tri_indices, range(g.num_tris))])
        return (vertices, faces.reshape(-1, 3)) if len(faces) else None
    if isinstance(g, coal.Box):
        return mg.Box(list(2.0 * np.asarray(g.halfSide)))
    if isinstance(g, coal.Sphere):
        return mg.Sphere(float(g.radius))
    if isinstance(g, (coal.Cylinder, coal.Capsule)):
        return _z_cylinder(2.0 * float(g.halfLength), float(g.radius))
    return None


def _z_cylinder(height: float, radius: float):
    """A meshcat cylinder of ``height`` and ``radius`` [m] along z (three.js builds them
    along y: the intrinsic transform turns y into z)."""
    import meshcat.geometry as mg

    cylinder = mg.Cylinder(height, radius)
    turn = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
    cylinder.intrinsic_transform = lambda: turn
    return cylinder


def simplify(vertices: np.ndarray, faces: np.ndarray, max_faces: int):
    """Vertex-clustering simplification: vertices [m] merged on a cubic grid whose cell grows
    until at most ``max_faces`` triangles remain; degenerate and duplicate triangles dropped."""
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) <= max_faces:
        return vertices, faces
    extent = float(np.max(np.ptp(vertices, axis=0))) or 1.0
    lo, hi = extent * 1e-4, extent * 0.5
    best = None
    for _ in range(20):
        cell = np.sqrt(lo * hi)
        v, f = _cluster(vertices, faces, cell)
        if len(f) <= max_faces:
            best, hi = (v, f), cell
        else:
            lo = cell
        if best is not None and hi / lo < 1.05:
            break
    return best if best is not None else _cluster(vertices, faces, extent * 0.5)


def _cluster(vertices: np.ndarray, faces: np.ndarray, cell: float):
    cells = np.floor((vertices - vertices.min(axis=0)) / cell).astype(np.int64)
    size = cells.max(axis=0) + 1
    keys = cells[:, 0] + size[0] * (cells[:, 1] + size[1] * cells[:, 2])
    _, inverse = np.unique(keys, return_inverse=True)
    count = np.bincount(inverse)
    merged = np.stack([np.bincount(inverse, vertices[:, k]) for k in range(3)], axis=1)
    merged /= count[:, None]
    f = inverse[faces]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    f = f[keep]
    s = np.sort(f, axis=1)
    n = len(merged)
    _, first = np.unique((s[:, 0] * n + s[:, 1]) * n + s[:, 2], return_index=True)
    return merged, f[np.sort(first)]


def skeleton_parts(robot: Robot) -> list[Part]:
    """Boxes from every joint frame to its children's frames (and the end effector), a cylinder
    on every revolute axis, a cube on a body with mass but no link (a floating base); sized from
    the arm's total link length [m]. Massless joints without links (the x and y coordinates of
    a planar floating base) draw nothing."""
    import meshcat.geometry as mg

    model = robot.model
    segments: dict[int, list[np.ndarray]] = {j: [] for j in range(model.njoints)}
    for child in range(1, model.njoints):
        segments[model.parents[child]].append(model.jointPlacements[child].translation.copy())
    for frame in model.frames:
        if frame.type == pin.FrameType.OP_FRAME:
            segments[frame.parentJoint].append(frame.placement.translation.copy())
    total = sum(float(np.linalg.norm(p)) for seg in segments.values() for p in seg)
    width = max(0.01, 0.05 * total) if total > 0 else 0.05
    link = mg.MeshPhongMaterial(color=LINK_COLOUR)
    joint = mg.MeshPhongMaterial(color=JOINT_COLOUR)
    parts = []
    for j in range(1, model.njoints):
        for k, end in enumerate(segments[j]):
            length = float(np.linalg.norm(end))
            if length < 1e-9:
                continue
            pose = np.eye(4)
            pose[:3, :3] = _rotation_from_x(end / length)
            pose[:3, 3] = end / 2
            box = mg.Box([length, width, 0.6 * width])
            parts.append(Part(j, f"link{k}", pose, mg.Mesh(box, link)))
        shortname = model.joints[j].shortname()
        axis = {"X": 0, "Y": 1, "Z": 2}.get(shortname[-1], 2)
        if "JointModelR" in shortname:
            pose = np.eye(4)
            pose[:3, :3] = _rotation_from_x(np.eye(3)[axis])[:, [1, 2, 0]]
            cylinder = _z_cylinder(1.4 * width, 0.75 * width)
            parts.append(Part(j, "joint", pose, mg.Mesh(cylinder, joint)))
        bare = all(np.linalg.norm(p) < 1e-9 for p in segments[j])
        if bare and model.inertias[j].mass > 0:  # a body without links: a floating base
            box = mg.Box([2.0 * width] * 3)
            parts.append(Part(j, "body", np.eye(4), mg.Mesh(box, joint)))
    return parts


def _rotation_from_x(u: np.ndarray) -> np.ndarray:
    """A rotation whose first column is the unit vector ``u``."""
    helper = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    v = np.cross(helper, u)
    v /= np.linalg.norm(v)
    return np.column_stack([u, v, np.cross(u, v)])


# -- the page ---------------------------------------------------------------------------------------
def obstacle_parts(problem: Problem) -> list[Part]:
    """The obstacles of the problem's clearance constraints (world-fixed, ``joint`` 0):
    spheres, boxes, capsules (a cylinder and two end spheres) and half-spaces (a slab of
    ``HALF_SPACE_SIZE`` [m] whose top face is the plane), semi-transparent."""
    import meshcat.geometry as mg

    material = mg.MeshPhongMaterial(color=OBSTACLE_COLOUR, opacity=0.45, transparent=True)
    parts: list[Part] = []
    for constraint in problem.constraints:
        scene = getattr(constraint, "scene", None)
        for ob in getattr(scene, "obstacles", ()):
            for k, (geometry, pose) in enumerate(_obstacle_shapes(ob)):
                parts.append(Part(0, f"{ob.name}_{k}", pose, mg.Mesh(geometry, material)))
    return parts


def _obstacle_shapes(ob) -> list[tuple[object, np.ndarray]]:
    """(meshcat geometry, 4 x 4 world pose [m]) pieces drawing one obstacle."""
    import meshcat.geometry as mg

    if ob.kind == "sphere":
        return [(mg.Sphere(ob.radius), _translation(ob.centre))]
    if ob.kind == "box":
        pose = _translation(ob.centre)
        pose[:3, :3] = ob.rotation
        return [(mg.Box(2 * ob.half_extents), pose)]
    if ob.kind == "capsule":
        axis = ob.b - ob.a
        length = float(np.linalg.norm(axis))
        pose = _translation((ob.a + ob.b) / 2)
        pose[:3, :3] = _rotation_from_y(axis / length)  # meshcat cylinders lie along y
        ends = [(mg.Sphere(ob.radius), _translation(p)) for p in (ob.a, ob.b)]
        return [(mg.Cylinder(length, ob.radius), pose), *ends]
    if ob.kind == "half_space":
        pose = _translation(ob.normal * (ob.offset - HALF_SPACE_THICKNESS / 2))
        pose[:3, :3] = _rotation_from_y(ob.normal) @ np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]])
        size = [HALF_SPACE_SIZE, HALF_SPACE_SIZE, HALF_SPACE_THICKNESS]
        return [(mg.Box(size), pose)]
    raise IkoptError(f"obstacle {ob.name}: kind {ob.kind!r} cannot be drawn")


def _rotation_from_y(direction: np.ndarray) -> np.ndarray:
    """A rotation taking the y axis onto the unit ``direction`` (meshcat cylinders lie along y)."""
    return pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), direction).matrix()


def _node(name: str) -> str:
    return name.replace("/", "_") or "joint"


def _joint_poses(robot: Robot, joints: list[int], q: np.ndarray) -> np.ndarray:
    """World poses (nodes x joints x 4 x 4) of ``joints`` along ``q`` (nodes x nq) [rad]."""
    model, data = robot.model, robot.model.createData()
    out = np.empty((len(q), len(joints), 4, 4))
    for k, qk in enumerate(q):
        pin.forwardKinematics(model, data, qk)
        for i, j in enumerate(joints):
            out[k, i] = data.oMi[j].homogeneous
    return out


def _frames(nodes: int) -> np.ndarray:
    stride = max(1, int(np.ceil((nodes - 1) / (MAX_KEYFRAMES - 1))))
    frames = np.arange(0, nodes, stride)
    return frames if frames[-1] == nodes - 1 else np.append(frames, nodes - 1)


def _reference_points(problem: Problem, t: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """World points (len(t) x 3) [m] of the task's reference; coordinates the task leaves free
    (a planar task's height) at the task frame's position at the start."""
    return problem.task.reference_points(t, anchor=problem.task.point(problem.robot, q0))


def build_view(
    problem: Problem,
    trajectories: list[JointTrajectory] | tuple[JointTrajectory, ...],
    labels: list[str] | None = None,
    title: str = "",
    meshes: str = "visual",
) -> str:
    """The HTML text of the view of ``trajectories`` (each t [s], q [rad]) on ``problem``."""
    import meshcat.geometry as mg
    from meshcat.animation import Animation
    from meshcat.commands import SetAnimation

    if not trajectories:
        raise IkoptError("a view needs at least one trajectory")
    for k, traj in enumerate(trajectories, start=1):
        if not np.all(np.isfinite(traj.q)):
            raise IkoptError(f"trajectory {k} has non-finite joint positions")
    robot = problem.robot
    labels = list(labels or [f"optimum {k}" for k in range(1, len(trajectories) + 1)])
    recorder = _Recorder()
    vis = _visualizer(recorder)
    parts = robot_parts(robot, meshes)
    joints = sorted({p.joint for p in parts if p.joint > 0})
    names = {j: _node(robot.model.names[j]) for j in range(robot.model.njoints)}
    for k, part in enumerate(parts):
        node = vis["robot"][names[part.joint]][f"{k:02d}_{_node(part.name)}"]
        node.set_object(part.obj)
        node.set_transform(part.placement)
    for part in obstacle_parts(problem):
        node = vis["obstacles"][_node(part.name)]
        node.set_object(part.obj)
        node.set_transform(part.placement)

    first = trajectories[0]
    ref_t = np.linspace(0.0, problem.task.duration, 201)
    path = _reference_points(problem, ref_t, first.q[0]).astype(np.float32)
    node_points = _reference_points(problem, first.t, first.q[0]).astype(np.float32)
    line_material = mg.LineBasicMaterial(color=REFERENCE_COLOUR, linewidth=2)
    vis["reference"]["path"].set_object(mg.Line(mg.PointsGeometry(path.T), line_material))
    all_poses = [_joint_poses(robot, joints, traj.q) for traj in trajectories]
    points = np.concatenate([path, *[p[:, :, :3, 3].reshape(-1, 3) for p in all_poses]])
    scale = float(np.max(np.ptp(points, axis=0))) or 0.5
    dots = mg.PointsMaterial(size=0.012 * scale)
    rgb = np.array([(REFERENCE_COLOUR >> s & 0xFF) / 255 for s in (16, 8, 0)], dtype=np.float32)
    colours = np.tile(rgb[:, None], (1, len(node_points)))
    node_geometry = mg.PointsGeometry(node_points.T, color=colours)
    vis["reference"]["nodes"].set_object(mg.Points(node_geometry, dots))
    marker = mg.Mesh(mg.Sphere(0.015 * scale), mg.MeshPhongMaterial(color=MARKER_COLOUR))
    vis["reference"]["marker"].set_object(marker)
    _frame_scene(vis, points, robot.task_space)
    vis["/Background"].set_property("top_color", [0.97, 0.98, 1.0])
    vis["/Background"].set_property("bottom_color", [0.62, 0.68, 0.76])
    for i, j in enumerate(joints):
        vis["robot"][names[j]].set_transform(all_poses[0][0, i])
    vis["reference"]["marker"].set_transform(_translation(node_points[0]))
    scene = list(recorder.commands)

    animations = []
    for traj, poses in zip(trajectories, all_poses):
        frames = _frames(len(traj.t))
        fps = (len(traj.t) - 1) / float(traj.t[-1] - traj.t[0])
        anim = Animation(default_framerate=fps)
        marks = _reference_points(problem, traj.t, traj.q[0])
        for f in frames:
            frame = anim.at_frame(vis, int(f))
            for i, j in enumerate(joints):
                frame["robot"][names[j]].set_transform(poses[f, i])
            frame["reference"]["marker"].set_transform(_translation(marks[f]))
        recorder.commands.clear()
        recorder.send(SetAnimation(anim, play=True, repetitions=1e9))
        animations.append(recorder.commands[0])
    return _page(scene, animations, labels, title or problem.name)


def _translation(p) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = p
    return pose


def _frame_scene(vis, points: np.ndarray, space: TaskSpace) -> None:
    """Centre the view on ``points`` [m]: the scene (robot, reference, meshcat's grid and axes)
    is shifted so that the middle of the motion sits at meshcat's orbit centre, the origin (the
    camera's orbit target does not follow a translated ``/Cameras/default`` in this meshcat
    build); the camera is placed to see every point, obliquely for spatial arms, from above
    (tilted) for planar ones; the grid and axes are scaled to the arm."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.05)
    shift = _translation(-centre)
    vis.set_transform(shift)
    grid_scale = 0.25 * radius  # meshcat's grid: 20 m wide, 0.5 m cells
    vis["/Grid"].set_transform(shift @ np.diag([grid_scale] * 3 + [1.0]))
    vis["/Axes"].set_transform(shift @ np.diag([0.6 * radius] * 3 + [1.0]))
    direction = np.array([1.0, -0.9, 0.55]) if space is TaskSpace.XYZ else np.array([0, -0.45, 1])
    offset = 2.0 * radius * direction / np.linalg.norm(direction)
    # The camera's position is in meshcat's y-up frame: world (x, y, z) is (x, z, -y) there.
    rotated = [float(offset[0]), float(offset[2]), float(-offset[1])]
    vis["/Cameras/default/rotated/<object>"].set_property("position", rotated)


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; font-family: sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#ikopt-panel {{ position: absolute; left: 8px; top: 8px; padding: 6px 8px; font-size: 13px;
  background: rgba(255, 255, 255, 0.85); border-radius: 4px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="ikopt-panel"><b>{title}</b><br>
<label>trajectory <select id="ikopt-optimum">{options}</select></label></div>
<script>
{meshcat}
</script>
<script>
var ikoptScene = {scene};
var ikoptAnimations = {animations};
function ikoptBytes(text) {{
  var raw = atob(text), out = new Uint8Array(raw.length);
  for (var i = 0; i < raw.length; i++) out[i] = raw.charCodeAt(i);
  return out;
}}
var ikoptOptions = {{}};
location.hash.replace(/^#/, "").split("&").forEach(function (item) {{
  var kv = item.split("=");
  if (kv[0]) ikoptOptions[kv[0]] = kv.length > 1 ? decodeURIComponent(kv[1]) : "";
}});
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
ikoptScene.forEach(function (c) {{ viewer.handle_command_bytearray(ikoptBytes(c)); }});
function ikoptSelect(k, time) {{
  viewer.handle_command_bytearray(ikoptBytes(ikoptAnimations[k]));
  if (time !== undefined) {{
    viewer.animator.pause();
    viewer.animator.seek(time);
    viewer.animator.display_progress(time);
  }}
}}
var ikoptChoice = document.getElementById("ikopt-optimum");
ikoptChoice.onchange = function () {{ ikoptSelect(Number(ikoptChoice.value)); }};
var ikoptFirst = Math.min(Math.max(Number(ikoptOptions.optimum || 1), 1), ikoptAnimations.length) - 1;
ikoptChoice.value = String(ikoptFirst);
ikoptSelect(ikoptFirst, ikoptOptions.t === undefined ? undefined : Number(ikoptOptions.t));
(ikoptOptions.hide || "").split(",").forEach(function (name) {{
  if (name) viewer.set_property(["meshcat", name], "visible", false);
}});
if (ikoptOptions.controls === "0") {{
  document.getElementById("ikopt-panel").style.display = "none";
  viewer.gui.domElement.style.display = "none";
}} else {{
  viewer.gui.open();
}}
</script>
</body>
</html>
"""


def _page(scene: list[bytes], animations: list[bytes], labels: list[str], title: str) -> str:
    import meshcat

    script = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    options = "".join(
        f'<option value="{k}">{html.escape(label)}</option>' for k, label in enumerate(labels)
    )
    return _PAGE.format(
        title=html.escape(title),
        options=options,
        meshcat=script.read_text(encoding="utf-8").replace("</script", "<\\/script"),
        scene=json.dumps([_b64(c) for c in scene]),
        animations=json.dumps([_b64(a) for a in animations]),
    )


# -- result folders -----------------------------------------------------------------------------------
def _labels(objectives, unit: str, optima: bool = True) -> list[str]:
    """Selector labels: ``optimum k: objective v unit``, or ``trajectory: ...`` for a planner
    that reports no optima (local methods, replay)."""
    out = []
    for k, value in enumerate(objectives, start=1):
        name = f"optimum {k}" if optima else "trajectory"
        out.append(name + ("" if value is None else f": objective {value:.6g}{unit}"))
    return out


def _unit(problem: Problem) -> str:
    """The objective's unit when every cost shares one (else none is shown)."""
    units = {c.unit for _, c in problem.costs}
    return f" {units.pop()}" if len(units) == 1 else ""


def write_view(folder: Path, result, problem: Problem, strict: bool = False) -> Path | None:
    """Write ``view.html`` of a planner's result (every optimum, else its trajectory) into
    ``folder``; unless ``strict``, a failure is logged and skipped (the run's other files
    matter more than its view)."""
    trajectories = list(result.optima) or [result.trajectory]
    if result.optima:
        reports = result.details.get("optima") or []
        objectives = [r.get("objective") if isinstance(r, dict) else None for r in reports]
        objectives += [None] * (len(trajectories) - len(objectives))
    else:
        objectives = [result.evaluation.objective]
    title = f"{problem.name} - {result.planner}"
    try:
        labels = _labels(objectives, _unit(problem), bool(result.optima))
        text = build_view(problem, trajectories, labels, title)
    except Exception as exc:
        if strict:
            raise
        log.warning("%s: view.html not written (%s: %s)", problem.name, type(exc).__name__, exc)
        return None
    path = Path(folder) / VIEW_FILE
    path.write_text(text, encoding="utf-8")
    return path
