"""Energy audit of a recorded robot motion (``ikopt improve``): how much less the same tool path,
at the same timing, could cost.

1. The recording (:func:`read_recording`): a CSV of ``t`` and joint positions (columns named
   by joint, or ``q_<joint>`` as in ikopt's own ``trajectory.csv`` export, or just the
   positions in the robot's joint order), a ROS 2 ``trajectory_msgs/JointTrajectory`` as JSON
   (``joint_names``, ``points`` with ``positions`` and ``time_from_start``; ikopt's
   ``joint_trajectory.json``), or a rosbag2 folder whose ``/joint_states`` topic
   (``sensor_msgs/msg/JointState``) holds the motion (the optional extra ``rosbags``). Its
   joint names are mapped onto the robot's, its samples put on a uniform grid at their median
   rate, and it is checked against the robot's position and velocity limits.
2. The task (:func:`fit_task`): the tool frame's path by forward kinematics (Pinocchio) in the
   chosen task space (``pose``, ``position``, ``axis``), fitted by least squares as a waypoint
   path (the C2 splines of :mod:`ikopt.task.waypoints`) with the recording's timing. Least
   squares over every sample averages encoder quantisation and jitter; the waypoints are
   doubled until the fit's deviation from the recorded path is within the tolerance (default
   0.1 mm and 1 mrad), and the deviation is reported.
3. The audit (:func:`improve`): on the fitted problem (kinetic-energy cost by default, the
   robot's joint, velocity and torque limits), the recorded motion itself (smoothed by a
   least-squares cubic spline in joint space onto the plan grid, the noise averaged out as in
   the path fit), the nearest local optimum (the :mod:`~ikopt.planners.nlp` planner started from
   the recording, its trust region keeping it continuous) and the global optimum (IBGKP); the
   savings table (kinetic-energy and torque integrals, and the electrical energy with an
   actuator model), a figure per joint over time, and the improved plans exported at the
   recording's rate for a controller (:mod:`ikopt.results.export`).
"""

from __future__ import annotations

import csv
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ikopt.errors import ConfigError, IkoptError
from ikopt.evaluation import Evaluation, JointTrajectory, evaluate
from ikopt.model.robot import Robot
from ikopt.problem.problem import InitialCondition, InitialKind, Problem
from ikopt.settings import Settings, positive
from ikopt.settings import field as setting

#: Default fit tolerances: position [m] and orientation [rad].
POSITION_TOLERANCE = 1e-4
ORIENTATION_TOLERANCE = 1e-3
#: The first fit's waypoint spacing [s]; halved until the fit is within tolerance.
FIRST_SPACING = 0.1
#: The fit is refined (waypoints doubled) until its deviation is within this fraction of the
#: tolerance, or doubling no longer halves it (the recording's noise floor).
FIT_MARGIN = 0.25
PLATEAU = 0.5
#: Fewest recorded samples per waypoint interval (finer fits would follow the noise).
MIN_SAMPLES_PER_WAYPOINT = 4
#: Knot spacing of the joint-space smoothing, in steps of the plan grid.
SMOOTHING_STEPS = 2
SPACES = ("pose", "position", "axis")
#: Slack [rad] and [rad/s] on the limit check of the recording.
LIMIT_SLACK = 1e-6


@dataclass(frozen=True)
class Recording:
    """A recorded joint motion on a uniform grid: t (M,) [s] from 0, q (M, nq) [rad] in the
    robot's joint order, rate [Hz], source (the file), ``resampled``: whether the file's own
    times were not uniform (then q was interpolated linearly onto the grid)."""

    t: np.ndarray
    q: np.ndarray
    rate: float
    source: str
    resampled: bool = False

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def _fail(where: str, key: str, value, reason: str):
    raise ConfigError(where, key, value, reason)


def read_recording(path: str | Path, robot: Robot) -> Recording:
    """The recording at ``path`` (module docstring, step 1), in ``robot``'s joint order."""
    path = Path(path)
    where = str(path)
    if not path.exists():
        _fail(where, "<file>", where, "no such file or folder")
    if path.is_dir() or path.suffix.lower() in (".mcap", ".db3"):
        t, names, q = _read_rosbag(path)
    elif path.suffix.lower() == ".json":
        t, names, q = _read_json(path)
    elif path.suffix.lower() == ".csv":
        t, names, q = _read_csv(path)
    else:
        _fail(where, "<file>", where, "expected a .csv, a JointTrajectory .json or a rosbag2")
    q = _map_joints(where, names, q, robot)
    return _uniform(where, np.asarray(t, dtype=float), q)


#: A header cell's unit suffix, " [rad]" (its text the group).
_UNIT = re.compile(r"\s*\[([^\]]*)\]\s*$")


def _read_csv(path: Path) -> tuple[np.ndarray, list[str] | None, np.ndarray]:
    where = str(path)
    with path.open(newline="", encoding="utf-8") as stream:
        rows = [r for r in csv.reader(stream) if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 4:
        _fail(where, "<rows>", len(rows) - 1, "a recording needs a header and at least 3 rows")
    cells = [h.strip() for h in rows[0]]
    header = [_UNIT.sub("", h) for h in cells]  # ikopt's export writes units: "t [s]", "q_j [rad]"
    if header[0].lower() not in ("t", "time", "t_s"):
        _fail(where, "<header>", cells[0], "the first column must be the time t [s]")
    unit = _UNIT.search(cells[0])
    if unit and unit.group(1) != "s":
        _fail(where, "<header>", cells[0], "the time must be in seconds (t [s])")
    try:
        data = np.array([[float(v) for v in r] for r in rows[1:]])
    except ValueError as exc:
        _fail(where, "<rows>", "", f"not a number ({exc})")
    if data.ndim != 2 or data.shape[1] != len(header):
        _fail(where, "<rows>", "", "rows and header have different lengths")
    cols = header[1:]
    if any(c.startswith("q_") for c in cols):  # ikopt's export: t, q_<joint>..., qd_..., ...
        keep = [k for k, c in enumerate(cols) if c.startswith("q_")]
        return data[:, 0], [cols[k][2:] for k in keep], data[:, [1 + k for k in keep]]
    return data[:, 0], cols, data[:, 1:]


def _read_json(path: Path) -> tuple[np.ndarray, list[str] | None, np.ndarray]:
    where = str(path)
    try:
        msg = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        _fail(where, "<file>", where, f"not JSON ({exc})")
    if not isinstance(msg, dict) or "points" not in msg or "joint_names" not in msg:
        _fail(where, "<file>", where, "expected a JointTrajectory (joint_names, points)")
    points = msg["points"]
    if not isinstance(points, list) or len(points) < 3:
        _fail(where, "points", len(points) if isinstance(points, list) else points,
              "a recording needs at least 3 points")  # fmt: skip
    t, q = [], []
    for k, p in enumerate(points):
        try:
            stamp = p["time_from_start"]
            t.append(float(stamp["sec"]) + 1e-9 * float(stamp["nanosec"]))
            q.append([float(v) for v in p["positions"]])
        except (KeyError, TypeError, ValueError):
            _fail(where, f"points[{k}]", "", "needs positions and time_from_start {sec, nanosec}")
    if len({len(r) for r in q}) != 1:
        _fail(where, "points", "", "every point needs the same number of positions")
    return np.array(t), [str(n) for n in msg["joint_names"]], np.array(q)


def _read_rosbag(path: Path) -> tuple[np.ndarray, list[str] | None, np.ndarray]:
    """The ``/joint_states`` messages of a rosbag2: header stamps [s], names, positions."""
    where = str(path)
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        _fail(where, "<file>", where, "reading a rosbag2 needs the extra: pip install ikopt[rosbags]")
    from rosbags.typesys import Stores, get_typestore

    t, q, names = [], [], None
    try:
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            conns = [c for c in reader.connections if c.topic == "/joint_states"]
            if not conns:
                _fail(where, "/joint_states", "", "the bag has no /joint_states topic")
            for conn, _stamp, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                if names is None:
                    names = list(msg.name)
                if list(msg.name) != names:
                    _fail(where, "/joint_states.name", list(msg.name),
                          f"the joint names changed (first {names})")  # fmt: skip
                t.append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
                q.append(np.asarray(msg.position, dtype=float))
    except ConfigError:
        raise
    except Exception as exc:  # rosbags' own errors: one line naming the bag
        _fail(where, "<file>", where, f"not a readable rosbag2 ({type(exc).__name__}: {exc})")
    if len(t) < 3:
        _fail(where, "/joint_states", len(t), "a recording needs at least 3 messages")
    return np.array(t), names, np.array(q)


def _map_joints(where: str, names, q: np.ndarray, robot: Robot) -> np.ndarray:
    """The recording's columns in the robot's joint order: by name (extra joints, e.g. gripper
    fingers, dropped), or in order when the names are not the robot's and the count is nq."""
    if robot.nq != robot.nv:
        _fail(where, "robot", robot.name, "a recording needs one coordinate per joint")
    joints = list(robot.joint_names)
    if names is not None and set(joints) <= set(names):
        return q[:, [list(names).index(j) for j in joints]]
    if q.shape[1] == robot.nq and (names is None or not set(names) & set(joints)):
        return q
    missing = [j for j in joints if names is None or j not in names]
    _fail(where, "joint names", list(names or []),
          f"robot {robot.name} needs {joints}; missing {missing}")  # fmt: skip


def _uniform(where: str, t: np.ndarray, q: np.ndarray) -> Recording:
    if not np.all(np.isfinite(t)) or not np.all(np.isfinite(q)):
        _fail(where, "<values>", "", "non-finite times or positions")
    if np.any(np.diff(t) <= 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0])
        _fail(where, f"t[{k + 1}]", float(t[k + 1]), f"times must increase (t[{k}] = {t[k]:g})")
    t = t - t[0]
    step = float(np.median(np.diff(t)))
    count = max(2, round(t[-1] / step))
    grid = np.linspace(0.0, t[-1], count + 1)
    uniform = np.allclose(np.diff(t), t[-1] / (len(t) - 1), rtol=1e-6, atol=1e-9)
    if uniform:
        return Recording(t=np.linspace(0.0, t[-1], len(t)), q=q, rate=(len(t) - 1) / t[-1],
                         source=where)  # fmt: skip
    Q = np.column_stack([np.interp(grid, t, q[:, j]) for j in range(q.shape[1])])
    return Recording(t=grid, q=Q, rate=count / t[-1], source=where, resampled=True)


def check_limits(rec: Recording, robot: Robot) -> dict:
    """The recording against the robot's limits: the worst position excess [rad] (negative:
    margin) and velocity excess [rad/s] (finite differences), where and at which joint."""
    lim = robot.limits
    out = {}
    excess = np.maximum(lim.lower - rec.q, rec.q - lim.upper)
    excess = np.where(np.isfinite(excess), excess, -np.inf)
    k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    out["position"] = {"excess_rad": float(excess[k, j]), "time_s": float(rec.t[k]),
                       "joint": robot.joint_names[j]}  # fmt: skip
    qd = np.gradient(rec.q, rec.t, axis=0)
    vexcess = np.where(np.isfinite(lim.velocity), np.abs(qd) - lim.velocity, -np.inf)
    k, j = np.unravel_index(int(np.argmax(vexcess)), vexcess.shape)
    out["velocity"] = {"excess_rad_s": float(vexcess[k, j]), "time_s": float(rec.t[k]),
                       "joint": robot.joint_names[j]}  # fmt: skip
    out["within_limits"] = bool(out["position"]["excess_rad"] <= LIMIT_SLACK
                                and out["velocity"]["excess_rad_s"] <= LIMIT_SLACK)  # fmt: skip
    return out


# -- the path ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class PathFit:
    """The fitted task: ``task``, its ``waypoints`` (count), and the fit's largest deviation
    from the recorded tool path: ``position_m`` [m] and ``orientation_rad`` [rad] (None when
    the space has none), with the ``tolerance`` (position [m], orientation [rad])."""

    task: Any
    waypoints: int
    position_m: float
    orientation_rad: float | None
    tolerance: tuple[float, float]

    def describe(self) -> dict:
        return {"waypoints": self.waypoints, "max_deviation_m": self.position_m,
                "max_deviation_rad": self.orientation_rad,
                "tolerance_m": self.tolerance[0], "tolerance_rad": self.tolerance[1]}  # fmt: skip


def _basis(tw: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(M, K): the clamped cubic spline through waypoint values at ``tw`` (K,) [s], evaluated
    at ``t`` (M,), as a linear map of the values (the splines of :mod:`ikopt.task.waypoints`)."""
    from scipy.interpolate import CubicSpline

    K = len(tw)
    zero = np.zeros(K)
    return CubicSpline(tw, np.eye(K), axis=0, bc_type=((1, zero), (1, zero)))(t)


def _task(space: str, robot: Robot, frame, tw, P, R, axis):
    """The task of ``space`` through the waypoints (tw [s], P (K, 3) [m], R (K, 3, 3))."""
    from ikopt.task import PoseTask, PositionTask
    from ikopt.task.position_axis_task import PositionAxisTask
    from ikopt.task.waypoints import SplineOrientation, SplinePath, Waypoints

    if space == "position":  # on the robot's own task space (x, y for a planar arm)
        rows = robot.task_space.rows
        w = Waypoints(t=tw, p=P[:, rows], R=R, source="recording")
        return PositionTask(SplinePath(w), axes=rows, frame=frame)
    w = Waypoints(t=tw, p=P, R=R, source="recording")
    if space == "axis":
        return PositionAxisTask(SplinePath(w), SplineOrientation(w), tuple(axis), frame)
    return PoseTask(SplinePath(w), SplineOrientation(w), frame)


def fit_task(
    robot: Robot,
    rec: Recording,
    space: str = "pose",
    frame: str | None = None,
    tolerance: tuple[float, float] = (POSITION_TOLERANCE, ORIENTATION_TOLERANCE),
    axis=(0.0, 0.0, 1.0),
) -> PathFit:
    """The waypoint task fitted to the tool frame's recorded path (module docstring, step 2);
    raises :class:`ConfigError` when no fit within ``tolerance`` exists (a path the splines
    cannot follow: one that does not start and end at rest, or finer than the samples)."""
    from ikopt.task import rotation

    if space not in SPACES:
        _fail(rec.source, "space", space, f"expected one of {', '.join(SPACES)}")
    placements = [robot.frame_placement(q, frame) for q in rec.q]
    p = np.array([m.translation for m in placements])
    Rr = np.array([m.rotation for m in placements])
    T, M = rec.duration, len(rec.t)
    K = max(4, math.ceil(T / FIRST_SPACING) + 1)
    best, best_worst = None, np.inf
    while True:
        tw = np.linspace(0.0, T, K)
        B = _basis(tw, rec.t)
        P = np.linalg.lstsq(B, p, rcond=None)[0]
        base = Rr[int(np.argmin(np.abs(rec.t - tw[K // 2])))]
        for _ in range(2):  # the chart of the middle waypoint's rotation, as the spline takes it
            r = rotation.log3(np.swapaxes(base, -1, -2)[None] @ Rr)
            rw = np.linalg.lstsq(B, r, rcond=None)[0]
            R = base[None] @ np.array([rotation.exp3(v) for v in rw])
            base = R[K // 2]
        task = _task(space, robot, frame, tw, P, R, axis)
        err = task.tracking_errors(task.difference(task.reference(rec.t).value,
                                                   task.values(robot, rec.q)))  # fmt: skip
        pos = float(err["position_m"].max())
        ori = [float(v.max()) for k, v in err.items() if k != "position_m"]
        fit = PathFit(task, K, pos, ori[0] if ori else None, tuple(tolerance))
        worst = max(pos / tolerance[0], (ori[0] / tolerance[1]) if ori else 0.0)
        if worst >= best_worst:  # finer fits follow the noise: keep the coarser one
            break
        best, best_worst, before = fit, worst, best_worst
        plateau = worst > PLATEAU * before  # doubling no longer halves it: the noise floor
        if worst <= FIT_MARGIN or plateau or (M - 1) / (2 * K - 2) < MIN_SAMPLES_PER_WAYPOINT:
            break
        K = 2 * K - 1
    if not (best.position_m <= tolerance[0]
            and (best.orientation_rad is None or best.orientation_rad <= tolerance[1])):
        _fail(rec.source, "<path fit>", f"{best.position_m:.3g} m, {best.orientation_rad} rad",
              f"no waypoint fit within {tolerance[0]:g} m and {tolerance[1]:g} rad "
              f"(best with {best.waypoints} waypoints)")  # fmt: skip
    return best


def audit_problem(robot: Robot, rec: Recording, fit: PathFit, costs=None) -> Problem:
    """The problem of the audit: the fitted task, ``costs`` (default kinetic energy), the
    robot's finite joint, velocity and torque limits, a free start at rest (the fitted path
    starts at rest), the recording's first configuration as the seed."""
    from ikopt.constraints import JointPositionLimit, JointTorqueLimit, JointVelocityLimit
    from ikopt.costs import KineticEnergy

    lim = robot.limits
    constraints = []
    if np.any(np.isfinite(lim.lower)) or np.any(np.isfinite(lim.upper)):
        constraints.append(JointPositionLimit(lim.lower, lim.upper))
    if np.any(np.isfinite(lim.velocity)):
        constraints.append(JointVelocityLimit(lim.velocity))
    if np.any(np.isfinite(lim.torque)):
        constraints.append(JointTorqueLimit(lim.torque))
    return Problem(
        name=f"improve_{Path(rec.source).stem}",
        robot=robot,
        task=fit.task,
        costs=costs or [KineticEnergy()],
        constraints=tuple(constraints),
        initial=InitialCondition(InitialKind.FREE, rec.q[0].copy(), True),
    )


def smoothed(rec: Recording, problem: Problem, dt: float) -> JointTrajectory:
    """The recorded motion on the plan grid (step ``dt`` [s]) by a least-squares cubic spline
    in joint space (knots every ``SMOOTHING_STEPS`` steps): the noise averaged, the motion
    kept; differences as every planner's (:meth:`JointTrajectory.from_positions`)."""
    from scipy.interpolate import make_lsq_spline

    T = rec.duration
    n = max(2, round(T / dt))
    grid = np.linspace(0.0, T, n + 1)
    inner = np.linspace(0.0, T, max(2, n // SMOOTHING_STEPS) + 1)[1:-1]
    if len(rec.t) < len(inner) + 8:  # a sparse recording: interpolate instead
        from ikopt.transcription.spline import cubic_spline

        Q = cubic_spline(rec.t, rec.q, grid, periodic=False)
    else:
        knots = np.concatenate([[0.0] * 4, inner, [T] * 4])
        Q = make_lsq_spline(rec.t, rec.q, knots, k=3)(grid)
    return JointTrajectory.from_positions(grid, Q, problem.initial.zero_velocity)


# -- the audit ---------------------------------------------------------------------------------
@dataclass
class Improvement:
    """The audit of one recording: the ``recording``, its limit ``check``, the ``fit``, the
    ``problem``, the ``recorded`` motion's evaluation on the plan grid, the ``nearest`` local
    optimum and the ``best`` (global, IBGKP) :class:`~ikopt.planners.Result`, and ``rows``:
    the savings table (:meth:`table`)."""

    recording: Recording
    check: dict
    fit: PathFit
    problem: Problem
    recorded: Evaluation
    nearest: Any
    best: Any
    rows: list[dict] = field(default_factory=list)

    def table(self) -> str:
        """The savings table in Markdown."""
        electrical = any(r.get("electrical_energy_J") is not None for r in self.rows)
        head = ["motion", "status", "kinetic-energy integral [J s]", "saving",
                "torque integral [N^2 m^2 s]", "saving"]  # fmt: skip
        if electrical:
            head += ["electrical energy [J]", "saving"]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for r in self.rows:
            cells = [r["motion"], r["status"], f"{r['kinetic_energy_integral_Js']:.4f}",
                     _pct(r["saving_kinetic_energy"]), f"{r['torque_integral_N2m2s']:.4g}",
                     _pct(r["saving_torque"])]  # fmt: skip
            if electrical:
                e = r.get("electrical_energy_J")
                cells += ["-" if e is None else f"{e:.4g}", _pct(r.get("saving_electrical"))]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines)

    def summary(self) -> dict:
        rec = self.recording
        return {
            "recording": rec.source,
            "samples": len(rec.t),
            "rate_hz": rec.rate,
            "duration_s": rec.duration,
            "resampled": rec.resampled,
            "limits": self.check,
            "path_fit": self.fit.describe(),
            "savings": self.rows,
        }


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def _row(name: str, status: str, ev: Evaluation, ref: Evaluation | None) -> dict:
    def saving(a, b):
        return None if b is None or b == 0 else 1.0 - a / b

    e = ev.summary().get("electrical", {}).get("electrical_energy_J")
    e_ref = None if ref is None else ref.summary().get("electrical", {}).get("electrical_energy_J")
    return {
        "motion": name,
        "status": status,
        "objective": ev.objective,
        "kinetic_energy_integral_Js": ev.kinetic_energy_integral,
        "torque_integral_N2m2s": ev.torque_integral,
        "electrical_energy_J": e,
        "saving_kinetic_energy": None if ref is None else saving(
            ev.kinetic_energy_integral, ref.kinetic_energy_integral),
        "saving_torque": None if ref is None else saving(ev.torque_integral, ref.torque_integral),
        "saving_electrical": None if e is None or e_ref is None else saving(e, e_ref),
    }  # fmt: skip


def improve(
    recording: str | Path | Recording,
    robot: str | Robot,
    frame: str | None = None,
    space: str = "pose",
    dt: float = 0.01,
    tolerance: tuple[float, float] = (POSITION_TOLERANCE, ORIENTATION_TOLERANCE),
    axis=(0.0, 0.0, 1.0),
    costs=None,
    ibgkp: dict | None = None,
    nlp: dict | None = None,
    seed: int = 0,
) -> Improvement:
    """Audit a recorded motion (module docstring): ``recording`` a file (or a
    :class:`Recording`), ``robot`` a :class:`~ikopt.model.robot.Robot` or what ``ikopt info``
    takes (a robot name, a robot or problem YAML: its tool frames too), ``frame`` the
    tool frame (default the robot's end effector), ``space`` pose, position or axis (``axis``
    [-] in the tool frame), ``dt`` [s] the plan grid, ``tolerance`` the fit's (m, rad),
    ``ibgkp``/``nlp`` settings of the two planners (fields of their settings classes)."""
    from ikopt.config.loader import load_robot_argument
    from ikopt.planners import NlpPlanner, NlpSettings, plan

    if not (isinstance(dt, (int, float)) and dt > 0 and math.isfinite(dt)):
        raise IkoptError(f"improve: dt = {dt!r}: must be a positive number [s]")
    if len(tolerance) != 2 or not all(isinstance(v, (int, float)) and v > 0 for v in tolerance):
        raise IkoptError(f"improve: tolerance = {tolerance!r}: must be two positive numbers "
                         "[m] [rad]")  # fmt: skip
    robot = load_robot_argument(str(robot)) if isinstance(robot, (str, Path)) else robot
    rec = recording if isinstance(recording, Recording) else read_recording(recording, robot)
    check = check_limits(rec, robot)
    fit = fit_task(robot, rec, space, frame, tolerance, axis)
    problem = audit_problem(robot, rec, fit, costs)
    recorded_traj = smoothed(rec, problem, dt)
    recorded = evaluate(problem, recorded_traj)
    near = plan(problem, NlpPlanner(NlpSettings(dt=dt, **(nlp or {})), start=recorded_traj))
    best = plan(problem, "ibgkp", seed=seed, **{"final_dt": dt, **(ibgkp or {})})
    rows = [
        _row("recorded", "continuous" if recorded.continuity.ok() else "discontinuous",
             recorded, None),
        _row("nearest local optimum", near.status.value, near.evaluation, recorded),
        _row("global optimum (IBGKP)", best.status.value, best.evaluation, recorded),
    ]  # fmt: skip
    return Improvement(rec, check, fit, problem, recorded, near, best, rows)


# -- the run-config form ----------------------------------------------------------------------
@dataclass(frozen=True)
class ImproveSettings(Settings):
    """The ``improve:`` section of a run config (the same as the command's options)."""

    recording: Path = setting(doc="CSV, JointTrajectory JSON or rosbag2 (relative to the config)")
    robot: str = setting(doc="a robot name, or a robot or problem YAML (relative to the config)")
    frame: str | None = setting(None, doc="the tool frame (default the robot's end effector)")
    space: str = setting("pose", check=lambda s: s in SPACES, reason="expected pose, position "
                       "or axis", doc="task space of the fitted path")  # fmt: skip
    axis: tuple[float, float, float] = setting((0.0, 0.0, 1.0), unit="[-]",
                                             doc="space axis: the tool axis")  # fmt: skip
    dt: float = setting(0.01, unit="[s]", check=positive, reason="must be positive",
                      doc="the plans' grid step")  # fmt: skip
    position_tolerance: float = setting(POSITION_TOLERANCE, unit="[m]", check=positive,
                                      reason="must be positive", doc="path fit")  # fmt: skip
    orientation_tolerance: float = setting(ORIENTATION_TOLERANCE, unit="[rad]", check=positive,
                                         reason="must be positive", doc="path fit")  # fmt: skip
    rate: float | None = setting(None, unit="[Hz]", check=positive, reason="must be positive",
                               doc="export rate (default the recording's)")  # fmt: skip
    ibgkp: dict[str, Any] | None = setting(None, doc="IBGKP settings (IbgkpSettings fields)")
    seed: int = setting(0, doc="IBGKP's seed")
    out: Path | None = setting(None, doc="the output folder (relative to the config)")


def load_improve(path: str | Path) -> ImproveSettings:
    """The :class:`ImproveSettings` of a run config's ``improve:`` section; relative paths are
    taken from the config's folder."""
    import dataclasses

    from ikopt.config.parse import Reader, read_yaml

    path = Path(path)
    data = read_yaml(path)
    reader = Reader(str(path))
    unknown = sorted(set(data) - {"improve"})
    if unknown:
        reader.fail(unknown[0], data[unknown[0]], "unknown key (known: improve)")
    settings = reader.dataclass(ImproveSettings, data.get("improve"), "improve")
    paths = {k: path.parent / v for k in ("recording", "out")
             if isinstance(v := getattr(settings, k), Path) and not v.is_absolute()}  # fmt: skip
    robot = Path(settings.robot)
    if robot.suffix.lower() in (".yaml", ".yml", ".urdf") and not robot.is_absolute():
        paths["robot"] = str(path.parent / robot)
    return dataclasses.replace(settings, **paths)


def improve_from(settings: ImproveSettings) -> Improvement:
    """:func:`improve` with the settings of a run config."""
    tol = (settings.position_tolerance, settings.orientation_tolerance)
    return improve(settings.recording, settings.robot, settings.frame, settings.space,
                   settings.dt, tol, settings.axis, ibgkp=settings.ibgkp,
                   seed=settings.seed)  # fmt: skip


# -- files ------------------------------------------------------------------------------------
def figure(imp: Improvement, path: Path) -> None:
    """Per joint over time: the recorded motion, the nearest and the global optimum [rad]; and
    the running kinetic-energy integral of each [J s]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robot = imp.problem.robot
    nq = robot.nq
    cols = 2
    rows = math.ceil((nq + 1) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(10, 2.2 * rows), squeeze=False)
    # the nearest optimum dashed over the global one: often the same motion
    motions = (("recorded", imp.recorded, "k", "-"), ("global", imp.best.evaluation, "C1", "-"),
               ("nearest", imp.nearest.evaluation, "C0", "--"))  # fmt: skip
    for j in range(nq):
        ax = axes.flat[j]
        for name, ev, color, style in motions:
            ax.plot(ev.trajectory.t, ev.trajectory.q[:, j], color=color, ls=style, label=name)
        ax.set_title(robot.joint_names[j], fontsize=9)
        ax.set_ylabel("q [rad]")
    ax = axes.flat[nq]
    for name, ev, color, style in motions:
        ax.plot(ev.trajectory.t, ev.cumulative(ev.kinetic_energy), color=color, ls=style,
                label=name)
    ax.set_title("running kinetic-energy integral", fontsize=9)
    ax.set_ylabel("[J s]")
    ax.legend(fontsize=8)
    for ax in axes.flat[nq + 1 :]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_improvement(imp: Improvement, out: str | Path, rate: float | None = None) -> Path:
    """Write the audit into the new folder ``out``: ``improve.json``, ``savings.md``,
    ``savings.png``, the result folders ``nearest/`` and ``global/`` and their exports at
    ``rate`` [Hz] (default the recording's) in ``export/``. Refuses a folder that exists; written
    into a hidden staging sibling and renamed into place whole (:func:`ikopt.files.staged_folder`)."""
    import dataclasses

    from ikopt.files import staged_folder
    from ikopt.report.writer import atomic_write_text, jsonable
    from ikopt.results.export import export_result, write_export

    out = Path(out)
    if out.exists():
        raise ConfigError("command line", "--out", str(out), "exists (give a new folder)")
    rate = rate or imp.recording.rate
    exports = {}
    with staged_folder(out, "improve") as staging:  # the whole folder or nothing
        for name, res in (("nearest", imp.nearest), ("global", imp.best)):
            folder = res.save(staging / name)
            exported = export_result(folder, rate, 1, problem=imp.problem)
            exported = dataclasses.replace(exported, source=out / name)  # its final place
            write_export(exported, folder / "export")
            exports[name] = {"folder": str(out / name / "export"), "ok": exported.ok}
        figure(imp, staging / "savings.png")
        atomic_write_text(staging / "savings.md", imp.table() + "\n")
        atomic_write_text(staging / "improve.json",
                          json.dumps(jsonable({**imp.summary(), "exports": exports}), indent=2))
    return out


def summary_lines(imp: Improvement) -> list[str]:
    """What ``ikopt improve`` prints."""
    rec, fit, check = imp.recording, imp.fit, imp.check
    ori = "" if fit.orientation_rad is None else f" and {fit.orientation_rad:.3g} rad"
    lines = [
        f"{rec.source}: {len(rec.t)} samples at {rec.rate:g} Hz over {rec.duration:g} s"
        + (" (resampled onto a uniform grid)" if rec.resampled else ""),
        f"  limits: {'within' if check['within_limits'] else 'OUTSIDE'} the robot's "
        f"(position margin {-check['position']['excess_rad']:.3g} rad at "
        f"{check['position']['joint']}, velocity margin "
        f"{-check['velocity']['excess_rad_s']:.3g} rad/s at {check['velocity']['joint']})",
        f"  path fit: {fit.waypoints} waypoints, the recording within {fit.position_m:.3g} m"
        f"{ori} of its fitted path",
        "",
        imp.table(),
    ]
    return lines
