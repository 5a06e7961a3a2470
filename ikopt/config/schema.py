"""The YAML schema of problems and run configs, as frozen dataclasses (units per key).

Only :mod:`ikopt.config.loader` reads these from raw YAML; everything below works on the objects
it builds (:class:`~ikopt.problem.Problem`, planner settings)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

from ikopt.config.parse import field, non_negative, positive
from ikopt.execution import ExecutorKind
from ikopt.model.actuators import Actuator, Smoothing
from ikopt.model.chain import BaseKind, JointType
from ikopt.model.robot import TaskSpace
from ikopt.problem.problem import InitialKind

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]
Vector = tuple[float, ...]
inf = math.inf
#: The longest task [s] a config may give: a day; beyond it a profile's accelerations underflow
#: and its squares overflow (1e308 s), and no grid fits.
MAX_DURATION = 86_400.0
#: The shortest task [s] a config may give (below it a profile's T^2 underflows to zero).
MIN_DURATION = 1e-6


@dataclass(frozen=True)
class BodyYaml:
    mass: float = field(unit="[kg]", check=non_negative, reason="a mass cannot be negative")
    com: float | Vec3 = field(
        0.0, unit="[m]", doc="centre of mass in the joint frame (scalar: along x)"
    )
    inertia: float | Vec3 | Mat3 = field(
        0.0, unit="[kg m^2]", doc="about the centre of mass: scalar (about z), diagonal or 3x3"
    )


@dataclass(frozen=True)
class LinkYaml:
    mass: float = field(unit="[kg]", check=non_negative, reason="a mass cannot be negative")
    joint: JointType = field(JointType.REVOLUTE_Z, doc="joint moving this link")
    length: float | None = field(
        None, unit="[m]", check=positive, reason="a length must be positive",
        doc="planar shorthand: next joint at (length, 0, 0)",
    )  # fmt: skip
    offset: Vec3 | None = field(None, unit="[m]", doc="next joint (or end effector) in this frame")
    rpy: Vec3 = field((0.0, 0.0, 0.0), unit="[rad]", doc="orientation of the next joint frame")
    com: float | Vec3 = field(0.0, unit="[m]", doc="centre of mass (scalar: along x)")
    inertia: float | Vec3 | Mat3 = field(
        0.0, unit="[kg m^2]", doc="about the centre of mass: scalar (about z), diagonal or 3x3"
    )
    lower: float = field(-inf, unit="[rad]")
    upper: float = field(inf, unit="[rad]")
    velocity: float = field(inf, unit="[rad/s]", check=positive, reason="must be positive")
    torque: float = field(inf, unit="[N m]", check=positive, reason="must be positive")
    power: float = field(inf, unit="[W]", check=positive, reason="must be positive")
    friction: float = field(
        0.0, unit="[N m s/rad]", check=non_negative, reason="cannot be negative"
    )
    name: str = field("", doc="joint name")


@dataclass(frozen=True)
class ChainYaml:
    links: tuple[LinkYaml, ...] = field(doc="links from the base outwards")
    name: str = field("chain")
    task_space: TaskSpace = field(TaskSpace.XY, doc="xy (planar) or xyz")
    gravity: Vec3 = field((0.0, 0.0, 0.0), unit="[m/s^2]")
    base: BaseKind = field(BaseKind.FIXED, doc="fixed or planar_floating")
    base_body: BodyYaml | None = field(None, doc="the floating base's body")
    reaction_wheel_inertia: float | None = field(
        None, unit="[kg m^2]", check=positive, reason="must be positive"
    )


class AngleUnit(Enum):
    RAD = "rad"
    DEG = "deg"


@dataclass(frozen=True)
class OrientationYaml:
    """An orientation: exactly one of a unit quaternion and roll-pitch-yaw angles."""

    quaternion: tuple[float, float, float, float] | None = field(
        None, unit="[-]", doc="unit quaternion (qx, qy, qz, qw)"
    )
    rpy: Vec3 | None = field(None, unit="[rad] or [deg]", doc="roll, pitch, yaw: Rz Ry Rx (URDF)")
    unit: AngleUnit = field(AngleUnit.RAD, doc="unit of rpy: rad or deg")
    relative: bool = field(
        False, doc="end orientations: a rotation in the start frame's own axes (R1 = R0 R)"
    )


@dataclass(frozen=True)
class ToolYaml:
    """A tool frame added to the robot's model: its placement relative to a frame."""

    name: str = field(doc="the new frame's name (a task's frame may name it)")
    parent: str | None = field(None, doc="the frame it is fixed to (default: the end effector)")
    translation: Vec3 = field((0.0, 0.0, 0.0), unit="[m]", doc="origin in the parent frame")
    orientation: OrientationYaml | None = field(None, doc="rotation from the parent frame")


@dataclass(frozen=True)
class MountYaml:
    """Where the arm's root sits on a floating base: its placement in the base frame."""

    translation: Vec3 = field((0.0, 0.0, 0.0), unit="[m]", doc="the arm's root in the base frame")
    orientation: OrientationYaml | None = field(None, doc="the arm's root rotation (base frame)")


@dataclass(frozen=True)
class FloatingBaseYaml:
    """A spacecraft's free-floating base (6-D, attitude on SO(3)) carrying the arm; no gravity."""

    mass: float = field(unit="[kg]", check=positive, reason="a floating base's mass must be "
                        "positive [kg]")  # fmt: skip
    inertia: float | Vec3 | Mat3 = field(
        unit="[kg m^2]", doc="about the centre of mass: scalar (every axis), diagonal or 3x3"
    )
    com: Vec3 = field((0.0, 0.0, 0.0), unit="[m]", doc="centre of mass in the base frame")
    mount: MountYaml = field(MountYaml(), doc="the arm's root in the base frame")
    linear_momentum: Vec3 = field((0.0, 0.0, 0.0), unit="[N s]",
                                  doc="the system's conserved linear momentum (inertial)")  # fmt: skip
    angular_momentum: Vec3 = field(
        (0.0, 0.0, 0.0), unit="[N m s]",
        doc="the system's conserved angular momentum about the inertial origin",
    )  # fmt: skip


@dataclass(frozen=True)
class WheelYaml:
    """A reaction wheel on a floating base: a rotor about a fixed axis of the base."""

    axis: Vec3 = field(unit="[-]", doc="spin axis in the base frame (normalised)")
    inertia: float = field(unit="[kg m^2]", check=positive, reason="must be positive [kg m^2]",
                           doc="the rotor's inertia about its axis")  # fmt: skip
    speed: float = field(inf, unit="[rad/s]", check=positive, reason="must be positive [rad/s]",
                         doc="speed limit")  # fmt: skip
    torque: float = field(inf, unit="[N m]", check=positive, reason="must be positive [N m]",
                          doc="torque limit")  # fmt: skip
    name: str = field("", doc="the wheel's joint name (default wheel1, wheel2, ...)")


@dataclass(frozen=True)
class RobotYaml:
    builtin: str | None = field(
        None, doc="planar3r, planar3r_floating, panda, ur5, ur10, z1, xarm7, "
        "panda_spacecraft, panda_spacecraft_wheels"
    )
    chain: ChainYaml | None = field(None)
    urdf: Path | None = field(None, doc="URDF file, relative to the problem file")
    ee_frame: str | None = field(None, doc="end-effector frame (URDF)")
    task_space: TaskSpace | None = field(None, doc="xy or xyz (URDF default xyz)")
    locked_joints: tuple[str, ...] = field((), doc="URDF joints frozen at zero")
    gravity: Vec3 | None = field(None, unit="[m/s^2]", doc="override the model's gravity")
    friction: float | Vector | None = field(
        None, unit="[N m s/rad]", doc="viscous friction per joint (scalar: all joints)"
    )
    actuators: tuple[Actuator, ...] | Actuator | None = field(
        None, doc="motor and gearbox per actuated joint (one mapping: the same on every joint)"
    )
    tools: tuple[ToolYaml, ...] = field((), doc="tool frames added to the model")
    floating_base: FloatingBaseYaml | None = field(
        None, doc="mount the arm on a free-floating spacecraft base (zero gravity)"
    )
    wheels: tuple[WheelYaml, ...] = field((), doc="reaction wheels on the floating base")


class TaskKind(Enum):
    LINE = "line"  # smooth rest-to-rest segment (eq. 3-34)
    CIRCLE = "circle"  # closed circle with the smooth profile
    CONSTANT_SPEED_LINE = "constant_speed_line"  # eq. 3-35
    WAYPOINTS = "waypoints"  # time-stamped poses from a CSV file, splined


@dataclass(frozen=True)
class TaskYaml:
    kind: TaskKind = field(doc="line, circle, constant_speed_line or waypoints")
    duration: float | None = field(
        None, unit="[s]", check=lambda T: MIN_DURATION <= T <= MAX_DURATION,
        reason=f"must be at least {MIN_DURATION:g} s and at most {MAX_DURATION:g} s",
        doc="required except for waypoints (their file gives the times)",
    )  # fmt: skip
    start: Vector | None = field(None, unit="[m]", doc="start point (or give start_configuration)")
    start_configuration: Vector | None = field(None, unit="[rad]", doc="start point = fk(this)")
    check_reach: bool = field(
        True, doc="refuse a path that leaves the arm's reach (false: a singularity study, where "
        "local methods are to run into the boundary and report it)",
    )  # fmt: skip
    end: Vector | None = field(None, unit="[m]", doc="line end point")
    direction: float | Vector | None = field(
        None, unit="[rad] or [-]", doc="line direction: angle in the x-y plane or a vector"
    )
    length: float | None = field(None, unit="[m]", check=positive, reason="must be positive")
    diameter: float | None = field(None, unit="[m]", check=positive, reason="must be positive")
    centre_direction: Vector | None = field(None, doc="circle: unit vector start -> centre")
    normal: Vec3 | None = field(None, doc="circle plane normal (3-D tasks)")
    speed: float | None = field(None, unit="[m/s]", check=positive, reason="must be positive")
    space: str = field(
        "position",
        doc="position (the robot's task axes [m]), pose (6-D), position_axis (position and one "
        "tool axis, 5-D), planar (x, y [m], yaw [rad]) or a name given to "
        "ikopt.register_task_space",
    )
    frame: str | None = field(None, doc="the frame that tracks the task (default: end effector)")
    orientation: OrientationYaml | None = field(
        None, doc="start orientation (default: that of the start configuration)"
    )
    end_orientation: OrientationYaml | None = field(
        None, doc="line: slerp to this on the line's profile (default: constant orientation)"
    )
    axis: Vec3 = field((0.0, 0.0, 1.0), unit="[-]", doc="position_axis: the tool axis in the frame")
    waypoints: Path | None = field(
        None, doc="waypoints: CSV t, x, y, z and qx, qy, qz, qw or roll, pitch, yaw [s, m, -, rad]"
    )


@dataclass(frozen=True)
class CostYaml:
    kind: str = field(
        doc="a cost name: kinetic_energy, torque, torque_friction, electrical_energy, ..."
    )
    weight: float = field(1.0, unit="[-]", check=positive, reason="must be positive")
    smoothing: Smoothing | None = field(
        None, doc="widths of a motor cost's smooth approximations (velocity [rad/s], power [W])"
    )


@dataclass(frozen=True)
class PositionLimitsYaml:
    lower: Vector = field(unit="[rad]")
    upper: Vector = field(unit="[rad]")


@dataclass(frozen=True)
class ConstraintsYaml:
    joint_position: bool | PositionLimitsYaml = field(
        False, unit="[rad]", doc="true: the robot's limits; or {lower, upper}"
    )
    joint_velocity: float | Vector | str | None = field(
        None, unit="[rad/s]", doc="|qd| bound: scalar, per joint, or 'robot'"
    )
    joint_torque: float | Vector | str | None = field(
        None, unit="[N m]", doc="|tau| bound: scalar, per joint, or 'robot'"
    )
    joint_power: float | Vector | str | None = field(
        None, unit="[W]", doc="|tau_i qd_i| bound: scalar, per joint, or 'robot'"
    )
    motor_current: float | Vector | str | None = field(
        None,
        unit="[A]",
        doc="|i| bound: scalar, per joint, or 'robot' (the actuators' max_current)",
    )
    motor_voltage: float | Vector | str | None = field(
        None,
        unit="[V]",
        doc="|V| bound: scalar, per joint, or 'robot' (the actuators' max_voltage)",
    )


class ObstacleKind(Enum):
    SPHERE = "sphere"
    CAPSULE = "capsule"
    BOX = "box"
    HALF_SPACE = "half_space"


@dataclass(frozen=True)
class ObstacleYaml:
    """One obstacle, fixed in the world frame; the keys its kind needs."""

    kind: ObstacleKind = field(doc="sphere, capsule, box or half_space")
    name: str = field("", doc="label in reports (default: kind and index)")
    centre: Vec3 | None = field(None, unit="[m]", doc="sphere, box: centre")
    radius: float | None = field(None, unit="[m]", doc="sphere, capsule")
    a: Vec3 | None = field(None, unit="[m]", doc="capsule: one end of the axis")
    b: Vec3 | None = field(None, unit="[m]", doc="capsule: the other end")
    half_extents: Vec3 | None = field(None, unit="[m]", doc="box: half its size along its axes")
    orientation: OrientationYaml | None = field(None, doc="box: rotation from the world")
    smoothing: float = field(0.001, unit="[m]", check=non_negative, reason="cannot be negative",
                             doc="box: eps of the smoothed distance (its error bound)")  # fmt: skip
    normal: Vec3 | None = field(
        None, unit="[-]", doc="half_space: outward normal (into free space)"
    )
    offset: float | None = field(
        None, unit="[m]", doc="half_space: the solid is normal . x <= offset"
    )


@dataclass(frozen=True)
class PrimitiveYaml:
    """A robot collision sphere (no b) or capsule on one frame."""

    frame: str = field(doc="the frame (link) it is fixed to")
    a: Vec3 = field(unit="[m]", doc="centre, or one end of the axis, in the frame")
    radius: float = field(unit="[m]")
    b: Vec3 | None = field(None, unit="[m]", doc="capsule: the other end of the axis")
    name: str = field("", doc="label in reports (default: the frame)")


@dataclass(frozen=True)
class SceneYaml:
    obstacles: tuple[ObstacleYaml, ...] = field(doc="the obstacles")
    robot: str | tuple[PrimitiveYaml, ...] = field(
        doc="the robot's collision primitives, or 'fitted': a bounding capsule per URDF mesh"
    )
    margin: float = field(0.0, unit="[m]", doc="clearance every primitive keeps")
    tolerance: float = field(
        0.005, unit="[m]", check=positive, reason="must be positive",
        doc="ball-chain bound of capsule-box and capsule-capsule distances",
    )  # fmt: skip
    self_collision: bool = field(
        False, doc="also keep the margin between primitives on non-adjacent links"
    )


@dataclass(frozen=True)
class InitialYaml:
    kind: InitialKind = field(InitialKind.FREE, doc="free, fixed or cyclic")
    configuration: Vector | None = field(None, unit="[rad]", doc="q0 (fixed), or a seed")
    zero_velocity: bool = field(True, doc="qd(0) = 0 (eq. 4-7)")


@dataclass(frozen=True)
class FinalYaml:
    configuration: Vector | None = field(
        None, unit="[rad]",
        doc="q(T), a fixed end configuration (its task value must be the path's end); "
        "absent: a free end",
    )  # fmt: skip


class TimingKind(Enum):
    FIXED = "fixed"
    FREE = "free"


class TimingDuration(Enum):
    FIXED = "fixed"
    FREE = "free"


class TimingRedundancy(Enum):
    FREE = "free"
    FROZEN = "frozen"


class TimingObjective(Enum):
    COST = "cost"
    TIME = "time"
    COST_PLUS_TIME = "cost_plus_time"


@dataclass(frozen=True)
class TimingYaml:
    kind: TimingKind = field(
        TimingKind.FIXED,
        doc="fixed: the task's own time law; free: the path parameter at every node optimised "
        "with the task's duration",
    )
    rest: bool | None = field(
        None, doc="free: path speed zero at both ends (default: unless the problem is cyclic)"
    )
    max_speed: float | None = field(
        None, unit="[m/s]", check=positive, reason="must be positive",
        doc="free: path speed bound (arc length per second; [-] for waypoint splines)",
    )  # fmt: skip
    max_acceleration: float | None = field(
        None, unit="[m/s^2]", check=positive, reason="must be positive",
        doc="free: path acceleration bound",
    )  # fmt: skip
    duration: TimingDuration = field(
        TimingDuration.FIXED,
        doc="free: fixed (T the task's duration) or free (T a decision variable; the task's "
        "duration is the first guess)",
    )
    max_duration: float | None = field(
        None, unit="[s]", check=lambda T: MIN_DURATION <= T <= MAX_DURATION,
        reason=f"must be at least {MIN_DURATION:g} s and at most {MAX_DURATION:g} s",
        doc="duration free: T <= this (with objective cost: required, the bounded mode)",
    )  # fmt: skip
    objective: TimingObjective = field(
        TimingObjective.COST,
        doc="duration free: cost (the problem's), time (minimum time T) or cost_plus_time "
        "(cost + time_weight T)",
    )
    time_weight: float | None = field(
        None, unit="[cost unit/s]", check=positive, reason="must be positive",
        doc="cost_plus_time: w of cost + w T, in the cost's unit per second ([J] for [J s])",
    )  # fmt: skip
    max_jerk: float | None = field(
        None, unit="[rad/s^3]", check=positive, reason="must be positive",
        doc="free: bound on every joint's jerk (third difference of the positions)",
    )  # fmt: skip
    redundancy: TimingRedundancy = field(
        TimingRedundancy.FREE,
        doc="objective time: free (the joints optimised with the timing) or frozen (the "
        "plan's fixed-law joint path kept, only its timing free)",
    )


@dataclass(frozen=True)
class ProblemYaml:
    name: str = field(doc="problem label")
    robot: str | RobotYaml = field(doc="built-in name or a robot mapping")
    task: TaskYaml = field()
    cost: str | CostYaml | tuple[CostYaml, ...] = field(
        "kinetic_energy", doc="a cost kind, or weighted terms"
    )
    constraints: ConstraintsYaml = field(ConstraintsYaml())
    initial: InitialYaml = field(InitialYaml())
    final: FinalYaml = field(FinalYaml())
    timing: TimingYaml = field(TimingYaml(), doc="the time law along the path")
    scene: SceneYaml | None = field(None, doc="obstacles and the robot's collision primitives")
    description: str = field("")


@dataclass(frozen=True)
class OutputYaml:
    dir: Path | None = field(None, doc="result folder (default results/<config name>)")
    figures: bool = field(True, doc="write the energy and joint figures")


@dataclass(frozen=True)
class ExecutorYaml:
    """Where a study's tasks (or IBGKP's multi-start) run: ``processes`` (local processes, the
    default; their number is the config's ``processes``, IBGKP's ``planner.processes``),
    ``inprocess`` (serial) or ``dask`` (a Dask distributed scheduler at ``address``;
    ``--scheduler ADDRESS`` on the command line)."""

    kind: ExecutorKind = field(ExecutorKind.PROCESSES, doc="processes | inprocess | dask")
    address: str | None = field(None, doc="the Dask scheduler, tcp://HOST:PORT")
    timeout: float = field(10.0, unit="[s]", check=positive, reason="must be positive",
                           doc="to reach the scheduler")  # fmt: skip


@dataclass(frozen=True)
class RunYaml:
    problem: Path = field(doc="problem YAML, relative to this file")
    planner: dict[str, Any] = field(doc="kind and the planner's settings")
    output: OutputYaml = field(OutputYaml())
    seed: int = field(0, doc="random seed")
    executor: ExecutorYaml | None = field(
        None, doc="where IBGKP's multi-start runs (default: planner.processes local processes)"
    )
    description: str = field("")


class ParetoMethodYaml(Enum):
    EPSILON = "epsilon"
    WEIGHTED = "weighted"
    BOTH = "both"


@dataclass(frozen=True)
class ParetoYaml:
    problem: Path = field(doc="problem YAML, relative to this file (its cost is replaced)")
    objectives: tuple[str, str] = field(doc="the two cost names, f1 and f2")
    smoothing: Smoothing | None = field(
        None, doc="widths of the motor costs' smooth approximations (velocity [rad/s], power [W])"
    )
    points: int = field(10, doc="epsilon levels per direction (and weights), k >= 2")
    method: ParetoMethodYaml = field(ParetoMethodYaml.BOTH, doc="epsilon, weighted or both")
    planner: dict[str, Any] | None = field(None, doc="IBGKP settings for every solve")
    reference_point: tuple[float, float] | None = field(
        None, doc="hypervolume reference [f1 unit, f2 unit] (default: nadir + 10% of the span)"
    )
    processes: int = field(0, check=non_negative, reason="cannot be negative",
                           doc="sweeps in parallel (0 = all cores)")  # fmt: skip
    executor: ExecutorYaml = field(ExecutorYaml(), doc="where the sweeps run")
    output: OutputYaml = field(OutputYaml())
    seed: int = field(0)
    description: str = field("")


@dataclass(frozen=True)
class FeasibilityYaml:
    """The feasibility check of a campaign: IBGKP from each problem's start with the stop rule
    of the local methods, |tau_i qd_i| <= power_limit at every node and joint, as a constraint."""

    power_limit: float = field(
        100.0, unit="[W]", check=positive, reason="must be positive",
        doc="per-joint power |tau_i qd_i| of the singularity rule (thesis §6.3.3)",
    )  # fmt: skip


@dataclass(frozen=True)
class CampaignYaml:
    problems: tuple[Path, ...] = field(
        doc="problem YAMLs or folders of them, relative to this file"
    )
    methods: dict[str, Any] = field(doc="label -> local planner settings (method, dt, ...)")
    baseline: str = field("lsv", doc="the label the percentages are taken against")
    global_optimum: dict[str, Any] | None = field(
        None, doc="IBGKP settings: also solve every task globally from its start (gap per method)"
    )
    feasibility: FeasibilityYaml | None = field(
        None, doc="also solve every task by IBGKP (global_optimum's settings) with the "
        "singularity rule as a constraint: whether any trajectory from that start keeps it",
    )  # fmt: skip
    processes: int = field(0, check=non_negative, reason="cannot be negative",
                           doc="global solves in parallel (0 = all cores)")  # fmt: skip
    executor: ExecutorYaml = field(ExecutorYaml(), doc="where the tasks run")
    output: OutputYaml = field(OutputYaml())
    seed: int = field(0)
    description: str = field("")


@dataclass(frozen=True)
class KiYaml:
    """The configuration index of eq. 5-15, KI = a w_d + b k (written by ``ikopt workspace``)."""

    dynamic_manipulability: float = field(
        unit="[1/w_d]", doc="a: coefficient of the dynamic manipulability w_d (eq. 3-18, SI values)"
    )
    condition_number: float = field(unit="[-]", doc="b: coefficient of the condition number k")
    description: str = field("", doc="where the coefficients come from")


@dataclass(frozen=True)
class WorkspaceYaml:
    """A straight-path workspace study (thesis §5.3-5.5): from one start point and each initial
    configuration, constant-speed lines in ``directions`` directions 2 pi / directions apart,
    each run with each method until a stop rule fires (or ``max_duration``)."""

    configurations: dict[str, Vector] = field(
        unit="[rad]", doc="label -> initial configuration q0 (fk(q0) must be the start point)"
    )
    methods: tuple[str, ...] = field(
        doc="lsv, lmke, lse (fixed base); lsv_attitude, lse_attitude, lmke_wheel (floating base)"
    )
    start: Vector | None = field(
        None, unit="[m]",
        doc="the common start point x0 of every line (omitted: each configuration's own "
            "end-effector point)",
    )  # fmt: skip
    robot: str | RobotYaml = field("planar3r", doc="built-in name or a robot mapping")
    directions: int = field(
        512, check=positive, reason="must be positive",
        doc="number of lines D: 2 pi / D apart, the first along +x (planar task); a Fibonacci "
            "lattice over the sphere (spatial task)",
    )  # fmt: skip
    speed: float = field(0.05, unit="[m/s]", check=positive, reason="must be positive",
                         doc="constant end-effector speed (eq. 3-35)")  # fmt: skip
    dt: float = field(0.001, unit="[s]", check=positive, reason="must be positive")
    max_duration: float = field(
        20.0, unit="[s]", check=positive, reason="must be positive",
        doc="a line that no rule stops ends here (speed x max_duration = longest line [m])",
    )  # fmt: skip
    joint_speed_limit: float = field(2.0, unit="[rad/s]", check=positive,
                                     reason="must be positive", doc="stop rule (ERRATA.md)")  # fmt: skip
    tracking_error_limit: float = field(0.03, unit="[m]", check=positive,
                                        reason="must be positive", doc="stop rule (ERRATA.md)")  # fmt: skip
    log_every: int = field(10, check=positive, reason="must be positive",
                           doc="log every k-th node [steps] (10 = every 10 ms at dt 0.001 s)")  # fmt: skip
    lines_per_batch: int = field(
        128, check=non_negative, reason="cannot be negative",
        doc="lines per engine batch (0 = all of a workspace in one batch)",
    )  # fmt: skip
    damping: float = field(0.0, unit="[m/rad]", check=non_negative, reason="cannot be negative",
                           doc="damped least squares (0 = the thesis's methods)")  # fmt: skip
    feedback_gain: float = field(0.0, unit="[1/s]", check=non_negative,
                                 reason="cannot be negative", doc="0 = open loop (thesis)")  # fmt: skip
    ki_method: str = field(
        "lmke", doc="method whose canonical coefficients give ki.yaml (eq. 5-15)"
    )
    save_points: bool = field(False, doc="also write every logged node (points_<workspace>.npz)")
    processes: int = field(0, check=non_negative, reason="cannot be negative",
                           doc="batches in parallel processes (0 = all cores)")  # fmt: skip
    executor: ExecutorYaml = field(ExecutorYaml(), doc="where the batches run")
    output: OutputYaml = field(OutputYaml())
    description: str = field("")
