"""Problem YAML files into :class:`~ikopt.problem.Problem`: robot (built-in, chain, URDF), task,
costs, constraints and boundary conditions."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ikopt import shipped
from ikopt.config import schema
from ikopt.config.parse import Reader, read_yaml
from ikopt.config.registry import make_cost
from ikopt.config.schema import TaskKind
from ikopt.config.task_spaces import TaskInput, TaskSpaceEntry, task_space
from ikopt.constraints import (
    Constraint,
    JointPositionLimit,
    JointPowerLimit,
    JointTorqueLimit,
    JointVelocityLimit,
    MotorCurrentLimit,
    MotorVoltageLimit,
)
from ikopt.costs import Cost
from ikopt.errors import ConfigError, ModelError, ProblemError
from ikopt.model.actuators import Actuator, ActuatorSet
from ikopt.model.builtin import load_builtin
from ikopt.model.chain import BaseKind, BodySpec, ChainSpec, LinkSpec, build_chain
from ikopt.model.robot import Robot, TaskSpace
from ikopt.model.urdf import load_urdf
from ikopt.problem.problem import (
    START_TOLERANCE,
    FinalCondition,
    InitialCondition,
    InitialKind,
    Problem,
    distance_phrase,
    reachable,
)
from ikopt.problem.timing import FixedTiming, FreeTiming, Timing
from ikopt.task import (
    Circle,
    Line,
    SplinePath,
    Task,
    Trajectory,
    read_waypoints,
    rotation,
)
from ikopt.task.profile import ConstantSpeedProfile, SmoothProfile
from ikopt.task.projection import BatchProjector


def load_problem(path: str | Path) -> Problem:
    """Read, check and build the problem in ``path`` (a file, or a built-in problem's name:
    :mod:`ikopt.shipped`)."""
    path = shipped.resolve(path, ("problems", "configs"))
    reader = Reader(str(path))
    spec = reader.dataclass(schema.ProblemYaml, read_yaml(path), "")
    return build_problem(spec, reader, path.parent)


def load_named_problem(name: Path, config: Path, reader: Reader) -> Problem:
    """The problem a run or study config names (``name`` relative to the config's folder); a
    missing file fails naming the config's ``problem`` key; a name that is no file there may be
    a built-in problem's (``problem: validation_line``)."""
    path = name if name.is_absolute() else config.parent / name
    if not path.is_file():
        path = shipped.builtin_path(name.as_posix(), ("problems",)) or path
    if not path.is_file():
        reader.fail("problem", str(name), f"no such file ({path})")
    return load_problem(path)


def build_problem(spec: schema.ProblemYaml, reader: Reader, base_dir: Path) -> Problem:
    robot = read_robot(spec.robot, reader, base_dir)
    costs = _costs(spec.cost, reader)
    needing = [c.name for _, c in costs if c.requires_actuators]
    if needing and robot.actuators is None:
        reader.fail("cost", needing, f"needs the actuators of robot {robot.name} (robot.actuators)")
    friction = any(c.friction for _, c in costs)
    constraints = _constraints(spec.constraints, robot, friction, reader)
    initial = _initial(spec.initial, robot, reader)
    task = _task(spec.task, robot, reader, initial, base_dir)
    seed = initial.configuration  # None: the problem finds one on the start point
    if seed is None and spec.task.start_configuration is not None:
        q = np.array(spec.task.start_configuration, dtype=float)  # on the start by definition
        if float(task.tracking_norm(task.error(robot, q, task.start_value))) <= START_TOLERANCE:
            seed = q
    if spec.scene is not None:
        from ikopt.config.scene import read_scene
        from ikopt.constraints import ObstacleClearance

        start_q = initial.configuration
        if start_q is None and spec.task.start_configuration is not None:
            start_q = np.array(spec.task.start_configuration, dtype=float)
        rot = lambda o, key: _rotation(o, key, reader)  # noqa: E731
        scene = read_scene(spec.scene, robot, task, start_q, reader, rot)
        constraints = (*constraints, ObstacleClearance(scene))
    if spec.final.configuration is not None:
        reader.check_angles("final.configuration", list(spec.final.configuration))
    return Problem(
        name=spec.name,
        robot=robot,
        task=task,
        costs=costs,
        constraints=constraints,
        initial=initial,
        final=_final(spec.final),
        timing=_timing(spec.timing, reader),
        source=reader.source,
        check_reach=spec.task.check_reach,
        description=spec.description,
        seed_configuration=seed,
    )


#: The largest magnitude of a geometric value of a task or a chain ([m], [m/s], [rad], [kg],
#: [kg m^2]): beyond it a profile's or a model's numbers overflow (1e308 m gave NaN starts).
MAX_GEOMETRY = 1e6


def _bounded(reader: Reader, key: str, value) -> None:
    """Refuse a geometric value (a number or nested lists of them) that is not finite or
    beyond :data:`MAX_GEOMETRY`."""
    if value is None:
        return
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)) or np.any(np.abs(array) > MAX_GEOMETRY):
        shown = array.tolist() if array.ndim else float(array)
        reader.fail(key, shown, f"expected finite values within ±{MAX_GEOMETRY:g}")


def _vec3(value, key: str, reader: Reader, along_x: bool = True) -> tuple[float, float, float]:
    if isinstance(value, float):
        return (value, 0.0, 0.0) if along_x else (value, value, value)
    return tuple(value)


def _inertia(value, key: str, reader: Reader):
    if isinstance(value, float):
        if value < 0:
            reader.fail(key, value, "an inertia cannot be negative")
        return ((0.0, 0.0, 0.0), (0.0, value, 0.0), (0.0, 0.0, value))
    if len(value) == 3 and isinstance(value[0], float):
        if min(value) < 0:
            reader.fail(key, value, "principal inertias cannot be negative")
        return tuple(
            tuple(float(v) if i == j else 0.0 for j in range(3)) for i, v in enumerate(value)
        )
    matrix = np.array(value, dtype=float)
    if not np.allclose(matrix, matrix.T) or np.min(np.linalg.eigvalsh(matrix)) < -1e-12:
        reader.fail(key, value, "the inertia matrix must be symmetric positive semi-definite")
    return tuple(tuple(row) for row in value)


def _body(spec, key: str, reader: Reader) -> BodySpec:
    return BodySpec(
        mass=spec.mass,
        com=_vec3(spec.com, f"{key}.com", reader),
        inertia=_inertia(spec.inertia, f"{key}.inertia", reader),
    )


def _chain(spec: schema.ChainYaml, reader: Reader) -> ChainSpec:
    if not spec.links:
        reader.fail("robot.chain.links", [], "a chain needs at least one link")
    links = []
    for k, link in enumerate(spec.links):
        key = f"robot.chain.links[{k}]"
        if (link.length is None) == (link.offset is None):
            reader.fail(key, dataclasses.asdict(link), "give exactly one of length and offset")
        for name in ("mass", "length", "offset", "rpy", "com", "inertia"):
            _bounded(reader, f"{key}.{name}", getattr(link, name))
        if link.lower > link.upper:
            reader.fail(f"{key}.lower", link.lower, f"lower limit above upper limit {link.upper}")
        if link.joint.value.startswith("revolute"):
            reader.check_angles(f"{key}.lower", link.lower)
            reader.check_angles(f"{key}.upper", link.upper)
        offset = (link.length, 0.0, 0.0) if link.length is not None else link.offset
        links.append(
            LinkSpec(
                joint=link.joint, body=_body(link, key, reader), offset=offset, rpy=link.rpy,
                lower=link.lower, upper=link.upper, velocity=link.velocity, torque=link.torque,
                power=link.power, friction=link.friction, name=link.name,
            )
        )  # fmt: skip
    if spec.base_body is not None:
        for name in ("mass", "com", "inertia"):
            _bounded(reader, f"robot.chain.base_body.{name}", getattr(spec.base_body, name))
    if spec.base is BaseKind.PLANAR_FLOATING and spec.base_body is None:
        reader.fail("robot.chain.base_body", None, "a floating base needs its body")
    return ChainSpec(
        links=tuple(links),
        task_space=spec.task_space,
        gravity=spec.gravity,
        base=spec.base,
        base_body=None
        if spec.base_body is None
        else _body(spec.base_body, "robot.chain.base_body", reader),
        reaction_wheel_inertia=spec.reaction_wheel_inertia,
        name=spec.name,
    )


def read_robot(spec: str | schema.RobotYaml, reader: Reader, base_dir: Path) -> Robot:
    if isinstance(spec, str):
        spec = schema.RobotYaml(builtin=spec)
    given = [k for k in ("builtin", "chain", "urdf") if getattr(spec, k) is not None]
    if len(given) != 1:
        reader.fail("robot", given, "give exactly one of builtin, chain and urdf")
    try:
        if spec.builtin is not None:
            robot = load_builtin(spec.builtin)
        elif spec.chain is not None:
            robot = build_chain(_chain(spec.chain, reader), source=reader.source)
        else:
            urdf = spec.urdf if spec.urdf.is_absolute() else base_dir / spec.urdf
            if not urdf.is_file():
                reader.fail("robot.urdf", str(spec.urdf), f"no such file ({urdf})")
            if spec.ee_frame is None:
                reader.fail("robot.ee_frame", None, "a URDF robot needs its end-effector frame")
            robot = load_urdf(
                urdf, spec.ee_frame, spec.task_space or TaskSpace.XYZ,
                locked=spec.locked_joints, gravity=spec.gravity,
            )  # fmt: skip
    except ModelError as exc:
        key = "robot." + given[0]
        shown = str(getattr(spec, given[0])) if given[0] != "chain" else "..."
        reader.fail(key, shown, str(exc))
    if spec.gravity is not None and spec.urdf is None:
        import pinocchio as pin

        robot.model.gravity = pin.Motion(np.array(spec.gravity), np.zeros(3))
        robot.invalidate_functions()
    if spec.friction is not None:
        friction = _per_joint(spec.friction, robot.nv, "robot.friction", reader)
        if np.any(friction < 0):
            reader.fail("robot.friction", spec.friction, "friction cannot be negative")
        robot.friction = np.where(robot.actuated, friction, 0.0)
    for k, tool in enumerate(spec.tools):
        _add_tool(robot, tool, f"robot.tools[{k}]", reader)
    if spec.floating_base is not None:
        robot = _spacecraft(robot, spec, reader)
    elif spec.wheels:
        reader.fail("robot.wheels", f"{len(spec.wheels)} wheels",
                    "reaction wheels need a floating_base")  # fmt: skip
    if spec.actuators is not None:
        robot.actuators = _actuators(spec.actuators, robot, reader)
    return robot


def _spacecraft(arm: Robot, spec: schema.RobotYaml, reader: Reader) -> Robot:
    """``arm`` mounted on the free-floating base ``spec.floating_base`` with ``spec.wheels``."""
    from ikopt.model.spacecraft import FloatingBase, ReactionWheel, build_spacecraft

    fb, key = spec.floating_base, "robot.floating_base"
    if spec.gravity is not None and any(spec.gravity):
        reader.fail("robot.gravity", list(spec.gravity), "a floating base is in zero gravity")
    for name in ("mass", "inertia", "com", "linear_momentum", "angular_momentum"):
        _bounded(reader, f"{key}.{name}", getattr(fb, name))
    _bounded(reader, f"{key}.mount.translation", fb.mount.translation)
    inertia = np.array(_inertia(fb.inertia, f"{key}.inertia", reader), dtype=float)
    if isinstance(fb.inertia, float):
        inertia = np.eye(3) * fb.inertia
    if np.min(np.linalg.eigvalsh(inertia)) <= 0:
        reader.fail(f"{key}.inertia", fb.inertia,
                    "a floating base needs a positive inertia about every axis [kg m^2]")  # fmt: skip
    R = np.eye(3)
    if fb.mount.orientation is not None:
        R = _rotation(fb.mount.orientation, f"{key}.mount.orientation", reader)
    base = FloatingBase(
        mass=fb.mass, inertia=tuple(tuple(r) for r in inertia.tolist()), com=tuple(fb.com),
        mount_translation=tuple(fb.mount.translation), mount_rotation=tuple(map(tuple, R)),
        momentum=(*fb.linear_momentum, *fb.angular_momentum),
    )  # fmt: skip
    wheels = []
    for k, w in enumerate(spec.wheels):
        _bounded(reader, f"robot.wheels[{k}].axis", w.axis)
        if np.linalg.norm(w.axis) < 1e-9:
            reader.fail(f"robot.wheels[{k}].axis", list(w.axis), "expected a nonzero 3-vector [-]")
        wheels.append(ReactionWheel(tuple(w.axis), w.inertia, w.speed, w.torque, w.name))
    seen: set[str] = set()
    for k, w in enumerate(wheels):
        if w.name and (w.name in seen or arm.model.existJointName(w.name)):
            reader.fail(f"robot.wheels[{k}].name", w.name, "a joint of that name already exists")
        seen.add(w.name)
    try:
        return build_spacecraft(arm, base, tuple(wheels))
    except ModelError as exc:
        reader.fail(key, "...", str(exc))


def _actuators(spec, robot: Robot, reader: Reader) -> ActuatorSet:
    """One actuator per actuated joint (a single mapping: the same on every joint)."""
    if isinstance(spec, Actuator):
        return ActuatorSet.uniform(robot.n_actuated, spec)
    if len(spec) != robot.n_actuated:
        reader.fail(
            "robot.actuators", f"{len(spec)} actuators",
            f"expected {robot.n_actuated} (one per actuated joint of {robot.name})",
        )  # fmt: skip
    return ActuatorSet(spec)


def _add_tool(robot: Robot, tool: schema.ToolYaml, key: str, reader: Reader) -> None:
    """Add a tool frame to the robot's model (its cached functions are rebuilt)."""
    import pinocchio as pin

    if tool.parent is not None and not robot.model.existFrame(tool.parent):
        reader.fail(f"{key}.parent", tool.parent, f"no frame named {tool.parent!r} in the model")
    if not np.all(np.isfinite(tool.translation)):
        reader.fail(f"{key}.translation", list(tool.translation), "expected finite numbers")
    R = np.eye(3)
    if tool.orientation is not None:
        if tool.orientation.relative:
            reader.fail(
                f"{key}.orientation.relative",
                True,
                "a tool orientation is always relative to its parent (no relative key)",
            )
        R = _rotation(tool.orientation, f"{key}.orientation", reader)
    try:
        robot.add_tool_frame(tool.name, tool.parent, pin.SE3(R, np.array(tool.translation)))
    except ModelError as exc:
        reader.fail(f"{key}.name", tool.name, str(exc))


def _per_joint(value, n: int, key: str, reader: Reader) -> np.ndarray:
    if isinstance(value, float):
        return np.full(n, value)
    if len(value) != n:
        reader.fail(key, value, f"expected {n} values (one per joint)")
    return np.array(value, dtype=float)


def _actuated_limit(value, robot: Robot, robot_values: np.ndarray, key: str, reader: Reader):
    """A per-velocity-coordinate bound: scalar, list over actuated joints or all, or 'robot'."""
    if value is None:
        return np.full(robot.nv, np.inf)
    if isinstance(value, str):
        if value != "robot":
            reader.fail(key, value, "expected a number, a list or 'robot'")
        return robot_values.copy()
    act = robot.actuated
    if isinstance(value, float):
        out = np.where(act, value, np.inf)
    elif len(value) == robot.nv:
        out = np.array(value, dtype=float)
    elif len(value) == int(act.sum()):
        out = np.full(robot.nv, np.inf)
        out[act] = value
    else:
        reader.fail(key, value, f"expected {int(act.sum())} values (one per actuated joint)")
    if np.any(out <= 0):
        reader.fail(key, value, "bounds must be positive")
    return out


def _constraints(
    spec: schema.ConstraintsYaml, robot: Robot, friction: bool, reader: Reader
) -> tuple[Constraint, ...]:
    """The declared limits as constraint objects (torque and power with friction when a cost
    includes it); a limit that bounds no joint is left out."""
    out: list[Constraint] = []
    box = _position_box(spec, robot, reader)
    if box is not None:
        out.append(JointPositionLimit(*box))
    for cls, value, robot_values in (
        (JointVelocityLimit, spec.joint_velocity, robot.limits.velocity),
        (JointTorqueLimit, spec.joint_torque, robot.limits.torque),
        (JointPowerLimit, spec.joint_power, robot.limits.power),
    ):
        limit = _actuated_limit(value, robot, robot_values, f"constraints.{cls.name}", reader)
        if np.any(np.isfinite(limit)):
            out.append(cls(limit) if cls is JointVelocityLimit else cls(limit, friction))
    out += _motor_constraints(spec, robot, reader)
    return tuple(out)


def _motor_constraints(spec: schema.ConstraintsYaml, robot: Robot, reader: Reader) -> list:
    """Motor current and voltage limits ('robot': the actuators' ratings)."""
    out: list[Constraint] = []
    for cls, value, rating in (
        (MotorCurrentLimit, spec.motor_current, "max_current"),
        (MotorVoltageLimit, spec.motor_voltage, "max_voltage"),
    ):
        if value is None:
            continue
        key = f"constraints.{cls.name}"
        if robot.actuators is None:
            reader.fail(key, value, f"robot {robot.name} has no actuators (robot.actuators)")
        ratings = np.full(robot.nv, np.inf)
        ratings[robot.actuated] = getattr(robot.actuators, rating)
        limit = _actuated_limit(value, robot, ratings, key, reader)
        if not np.any(np.isfinite(limit)):
            reader.fail(key, value, f"no actuator has a finite {rating}")
        out.append(cls(limit))
    return out


def _position_box(spec: schema.ConstraintsYaml, robot: Robot, reader: Reader):
    lower = upper = None
    pos = spec.joint_position
    if pos is True:
        lower, upper = robot.limits.lower.copy(), robot.limits.upper.copy()
    elif isinstance(pos, schema.PositionLimitsYaml):
        act = robot.actuated
        lower, upper = [], []
        for name, values in (("lower", pos.lower), ("upper", pos.upper)):
            key = f"constraints.joint_position.{name}"
            if len(values) == robot.nq:
                arr = np.array(values)
            elif robot.nq == robot.nv and len(values) == int(act.sum()):
                arr = np.where(act, np.nan, 0.0)
                arr[act] = values
                arr[~act] = -np.inf if name == "lower" else np.inf
            else:
                reader.fail(key, list(values), f"expected {robot.nq} values")
            reader.check_angles(key, list(values))
            (lower if name == "lower" else upper).append(arr)
        lower, upper = lower[0], upper[0]
        bad = np.flatnonzero(lower > upper)
        if bad.size:
            i = int(bad[0])
            reader.fail(
                "constraints.joint_position.lower", list(pos.lower),
                f"lower limit {lower[i]} above upper limit {upper[i]} for joint {i + 1}",
            )  # fmt: skip
    return None if lower is None else (lower, upper)


def _initial(spec: schema.InitialYaml, robot: Robot, reader: Reader) -> InitialCondition:
    q0 = None
    if spec.configuration is not None:
        if len(spec.configuration) != robot.nq:
            reader.fail(
                "initial.configuration", list(spec.configuration), f"expected {robot.nq} values"
            )
        q0 = np.array(spec.configuration, dtype=float)
        reader.check_angles("initial.configuration", list(spec.configuration))
    if spec.kind is InitialKind.FIXED and q0 is None:
        reader.fail("initial.configuration", None, "a fixed initial condition needs it")
    return InitialCondition(kind=spec.kind, configuration=q0, zero_velocity=spec.zero_velocity)


def _final(spec: schema.FinalYaml) -> FinalCondition:
    """The end condition as given (the problem checks it against the robot, the start, the
    path's end and the joint box, its errors naming ``final.configuration`` in this file)."""
    q = spec.configuration
    return FinalCondition(None if q is None else np.array(q, dtype=float))


def _timing(spec: schema.TimingYaml, reader: Reader) -> Timing:
    """The time law: fixed (the task's own) or free (:class:`FreeTiming`); the free kind's keys
    are refused with a fixed one. The problem checks the rest against the path."""
    keys = ("rest", "max_speed", "max_acceleration", "max_duration", "time_weight", "max_jerk")
    if spec.kind is schema.TimingKind.FIXED:
        for key in keys:
            value = getattr(spec, key)
            if value is not None:
                reader.fail(f"timing.{key}", value, "only with timing.kind: free")
        for key, default in (("duration", schema.TimingDuration.FIXED),
                             ("objective", schema.TimingObjective.COST),
                             ("redundancy", schema.TimingRedundancy.FREE)):  # fmt: skip
            if getattr(spec, key) is not default:
                reader.fail(f"timing.{key}", getattr(spec, key).value,
                            "only with timing.kind: free")  # fmt: skip
        return FixedTiming()
    try:  # the keys' combinations (FreeTiming's rules), named in this file
        return FreeTiming(**{k: getattr(spec, k) for k in keys}, duration=spec.duration.value,
                          objective=spec.objective.value,
                          redundancy=spec.redundancy.value)  # fmt: skip
    except ProblemError as exc:
        reader.fail(f"timing.{exc.key}", exc.value, exc.reason)


def _task(spec: schema.TaskYaml, robot: Robot, reader: Reader, initial, base_dir: Path) -> Task:
    """The task the YAML describes: its space (``space``, a name of
    :data:`~ikopt.config.task_spaces.TASK_SPACES`: the robot's default position axes unless it
    says otherwise), its frame (the end effector unless ``frame`` names another) and its
    reference."""
    for name in ("start", "start_configuration", "end", "direction", "length", "diameter",
                 "centre_direction", "normal", "speed", "axis"):  # fmt: skip
        _bounded(reader, f"task.{name}", getattr(spec, name))
    frame = spec.frame
    if frame is not None and not robot.model.existFrame(frame):
        reader.fail("task.frame", frame, f"no frame named {frame!r} in the model of {robot.name}")
    space = task_space(spec.space, reader)
    axes = tuple(space.axes(robot))
    if spec.kind is TaskKind.WAYPOINTS:
        return _waypoint_task(spec, robot, reader, initial, base_dir, space, axes)
    if spec.waypoints is not None:
        reader.fail("task.waypoints", str(spec.waypoints), "only for kind: waypoints")
    if spec.duration is None:
        reader.fail("task.duration", None, "required key is missing")
    trajectory = _trajectory(spec, robot, axes, reader, initial)
    if not space.orientation:
        if spec.orientation is not None or spec.end_orientation is not None:
            reader.fail("task.space", spec.space, f"a {spec.space} task takes no orientation")
        return space.build(TaskInput(trajectory, axes, frame, spec, reader))
    R0 = _start_orientation(spec, robot, reader, initial)
    R1 = None
    if spec.end_orientation is not None:
        if spec.kind is not TaskKind.LINE:
            reader.fail("task.end_orientation", "...", "only a line turns its orientation")
        R1 = _rotation(spec.end_orientation, "task.end_orientation", reader)
        if spec.end_orientation.relative:
            R1 = R0 @ R1
    task = space.build(TaskInput(trajectory, axes, frame, spec, reader, R0, R1))
    _check_start(task, robot, initial, reader)
    return task


def _rotation(spec: schema.OrientationYaml, key: str, reader: Reader) -> np.ndarray:
    """The rotation matrix of an orientation mapping (a quaternion, or rpy in its unit)."""
    if (spec.quaternion is None) == (spec.rpy is None):
        reader.fail(key, "...", "give exactly one of quaternion and rpy")
    try:
        if spec.quaternion is not None:
            return rotation.quaternion_matrix(spec.quaternion)
        rpy = np.array(spec.rpy, dtype=float)
        if spec.unit is schema.AngleUnit.RAD:
            reader.check_angles(f"{key}.rpy", list(spec.rpy))
        return rotation.rpy_matrix(np.radians(rpy) if spec.unit is schema.AngleUnit.DEG else rpy)
    except ValueError as exc:
        name = "quaternion" if spec.quaternion is not None else "rpy"
        reader.fail(f"{key}.{name}", list(spec.quaternion or spec.rpy), str(exc))


def _start_orientation(spec: schema.TaskYaml, robot: Robot, reader: Reader, initial) -> np.ndarray:
    """R(0): the orientation given, else that of the start (or initial) configuration."""
    if spec.orientation is not None:
        if spec.orientation.relative:
            reader.fail("task.orientation.relative", True, "only end orientations are relative")
        return _rotation(spec.orientation, "task.orientation", reader)
    q = _start_configuration(spec, initial)
    if q is None:
        reader.fail(
            "task.orientation", None,
            f"a {spec.space} task needs its start orientation (or a start configuration)",
        )  # fmt: skip
    return robot.frame_placement(q, spec.frame).rotation.copy()


def _start_configuration(spec: schema.TaskYaml, initial) -> np.ndarray | None:
    if spec.start_configuration is not None:
        return np.array(spec.start_configuration, dtype=float)
    return initial.configuration


def _check_start(task: Task, robot: Robot, initial, reader: Reader) -> None:
    """A given initial configuration must put the task's frame on the task's start value."""
    if initial.configuration is None:
        return
    parts = task.tracking_errors(task.error(robot, initial.configuration, task.start_value))
    off = float(parts.get("orientation_rad", 0.0))
    if off > START_TOLERANCE:
        reader.fail(
            "initial.configuration", initial.configuration.tolist(),
            f"its frame's orientation is {off:.4g} rad off the task's start orientation",
        )  # fmt: skip


def _waypoint_task(
    spec, robot: Robot, reader: Reader, initial, base_dir: Path, space: TaskSpaceEntry, axes
) -> Task:
    """A task along a waypoint file (``ikopt.task.waypoints``), every waypoint checked for
    reach."""
    if spec.waypoints is None:
        reader.fail("task.waypoints", None, "a waypoints task needs its CSV file")
    for key in ("start", "start_configuration", "end", "direction", "length", "duration",
                "orientation", "end_orientation"):  # fmt: skip
        if getattr(spec, key) is not None:
            reader.fail(f"task.{key}", getattr(spec, key), "the waypoint file gives the path")
    # resolved: the file is named the same way whichever folder the problem was read from
    # (a run config's ../problems/..., a result folder's rebuild), so the problem describes
    # itself the same way when ikopt export or simulate rebuilds it
    path = (spec.waypoints if spec.waypoints.is_absolute() else base_dir / spec.waypoints).resolve()
    waypoints = read_waypoints(path)
    trajectory = SplinePath(waypoints)
    task = space.build(TaskInput(trajectory, axes, spec.frame, spec, reader, waypoints=waypoints))
    if initial.configuration is not None:
        off = float(task.tracking_norm(task.error(robot, initial.configuration, task.start_value)))
        if off > START_TOLERANCE:
            reader.fail(
                "initial.configuration", initial.configuration.tolist(),
                f"its frame is {off:.4g} (m or rad) off the first waypoint",
            )  # fmt: skip
    _check_waypoints(task, robot, waypoints, str(path), initial.configuration)
    return task


#: Waypoints followed one after another by the reach check; the others are projected in one
#: batch from the nearest of those before them.
REACH_ANCHORS = 200
#: Configurations per batched projection of the reach check.
REACH_BATCH = 4096


def _check_waypoints(task: Task, robot: Robot, waypoints, source: str, guess) -> None:
    """Every waypoint's task value must be reachable, reported for the first that is not as
    ``FILE: row K = [x, y, z]: out of reach``. Up to :data:`REACH_ANCHORS` evenly spaced
    waypoints are followed in order (Gauss-Newton from the previous one's configuration, else
    a search from random configurations); every other waypoint is projected in batches from
    its anchor's configuration, and one that does not converge so is followed from its own
    predecessor like an anchor (the work stays bounded for a dense file of many rows)."""
    values = task.reference(waypoints.t).value
    count = len(values)
    anchors = np.unique(np.linspace(0, count - 1, min(count, REACH_ANCHORS)).round().astype(int))
    q = None if guess is None else np.asarray(guess, dtype=float)
    follow = BatchProjector(robot, task, 1)
    options = {"regularization": 1e-9, "max_step": 0.5, "tol": START_TOLERANCE * 1e-3}

    def reached(k: int, q_from) -> np.ndarray:
        if q_from is not None:
            q_next, err = follow(q_from[None], values[k], iterations=30, **options)
            if err[0] <= START_TOLERANCE:
                return q_next[0]
        found, closest = reachable(robot, task, values[k])
        if found is None:
            raise ConfigError(
                source, f"row {k + 1}", np.round(values[k][:3], 6).tolist(),
                f"out of reach of {robot.name} ({distance_phrase(task, closest)})",
            )  # fmt: skip
        return found

    configs = np.empty((count, robot.nq))
    for k in anchors:
        q = configs[k] = reached(int(k), q)
    rest = np.setdiff1d(np.arange(count), anchors)
    if not rest.size:
        return
    owner = anchors[np.searchsorted(anchors, rest, side="right") - 1]
    batch = BatchProjector(robot, task, min(REACH_BATCH, rest.size))
    failed: list[int] = []
    for lo in range(0, rest.size, batch.batch):
        rows = rest[lo : lo + batch.batch]
        pad = batch.batch - len(rows)  # the last batch padded with its last row
        take = np.concatenate([rows, np.repeat(rows[-1:], pad)])
        start = configs[np.concatenate([owner[lo : lo + batch.batch], np.repeat(owner[-1:], pad)])]
        Q, err = batch(start, values[take], iterations=30, **options)
        configs[rows] = Q[: len(rows)]
        failed += rows[err[: len(rows)] > START_TOLERANCE].tolist()
    for k in failed:  # in row order: the first unreachable waypoint is the one reported
        configs[k] = reached(k, configs[k - 1])


def _trajectory(spec: schema.TaskYaml, robot: Robot, axes, reader: Reader, initial) -> Trajectory:
    m = len(axes)

    def fk(q):
        return robot.frame_placement(q, spec.frame).translation[list(axes)]

    if spec.start is not None and spec.start_configuration is not None:
        reader.fail("task.start", list(spec.start), "give start or start_configuration, not both")
    if spec.start is not None:
        if len(spec.start) != m:
            reader.fail("task.start", list(spec.start), f"expected {m} coordinates")
        start = np.array(spec.start, dtype=float)
    elif spec.start_configuration is not None:
        if len(spec.start_configuration) != robot.nq:
            reader.fail(
                "task.start_configuration", list(spec.start_configuration),
                f"expected {robot.nq} values",
            )  # fmt: skip
        reader.check_angles("task.start_configuration", list(spec.start_configuration))
        start = fk(np.array(spec.start_configuration, dtype=float))
    elif initial.configuration is not None:
        start = fk(initial.configuration)
    else:
        reader.fail("task.start", None, "give the start point or a start configuration")
    if initial.configuration is not None:
        off = float(np.linalg.norm(fk(initial.configuration) - start))
        if off > START_TOLERANCE:
            reader.fail(
                "initial.configuration", initial.configuration.tolist(),
                f"its end effector is {off:.4g} m off the task's start point {start.tolist()}",
            )  # fmt: skip
    T = spec.duration
    if spec.kind is TaskKind.CIRCLE:
        if spec.diameter is None:
            reader.fail("task.diameter", None, "a circle needs its diameter")
        towards = spec.centre_direction or ((-1.0, 0.0) if m == 2 else (-1.0, 0.0, 0.0))
        if len(towards) != m or np.linalg.norm(towards) == 0:
            reader.fail("task.centre_direction", list(towards), f"expected a nonzero {m}-vector")
        towards = np.array(towards) / np.linalg.norm(towards)
        profile = SmoothProfile(length=np.pi * spec.diameter, duration=T)
        normal = None if spec.normal is None else np.array(spec.normal)
        if m == 3 and normal is not None and abs(float(normal @ towards)) > 1e-9:
            reader.fail("task.normal", list(spec.normal), "must be orthogonal to centre_direction")
        if m == 3 and normal is None:
            normal = np.array([0.0, 0.0, 1.0])
            if abs(towards[2]) > 1e-9:
                reader.fail("task.normal", None, "give the plane normal for this circle")
        return Circle(
            start=start, centre=start + spec.diameter / 2 * towards, profile=profile, normal=normal
        )
    direction, length = _line_geometry(spec, start, m, reader)
    if spec.kind is TaskKind.CONSTANT_SPEED_LINE:
        if spec.speed is None:
            reader.fail("task.speed", None, "a constant-speed line needs its speed")
        return Line(start=start, direction=direction, profile=ConstantSpeedProfile(spec.speed, T))
    return Line(start=start, direction=direction, profile=SmoothProfile(length=length, duration=T))


def _line_geometry(spec: schema.TaskYaml, start: np.ndarray, m: int, reader: Reader):
    if spec.end is not None:
        if len(spec.end) != m:
            reader.fail("task.end", list(spec.end), f"expected {m} coordinates")
        delta = np.array(spec.end) - start
        length = float(np.linalg.norm(delta))
        if length == 0:
            reader.fail("task.end", list(spec.end), "the end point equals the start point")
        return delta / length, length
    if spec.direction is None:
        reader.fail("task.direction", None, "a line needs end, or direction and length")
    if isinstance(spec.direction, float):
        if m != 2:
            reader.fail("task.direction", spec.direction, "an angle is only for planar tasks")
        u = np.array([np.cos(spec.direction), np.sin(spec.direction)])
    else:
        u = np.array(spec.direction, dtype=float)
        if len(u) != m or np.linalg.norm(u) == 0:
            reader.fail("task.direction", list(spec.direction), f"expected a nonzero {m}-vector")
        u = u / np.linalg.norm(u)
    if spec.kind is TaskKind.CONSTANT_SPEED_LINE:
        return u, None
    if spec.length is None:
        reader.fail("task.length", None, "a line given by direction needs its length")
    return u, spec.length


def _costs(spec, reader: Reader) -> tuple[tuple[float, Cost], ...]:
    if isinstance(spec, str):
        return ((1.0, make_cost(spec, reader, "cost")),)
    if isinstance(spec, schema.CostYaml):
        spec = (spec,)
    if not spec:
        reader.fail("cost", [], "give at least one cost term")
    return tuple(
        (c.weight, make_cost(c.kind, reader, f"cost[{k}].kind", c.smoothing))
        for k, c in enumerate(spec)
    )
