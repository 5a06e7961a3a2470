"""Executable trajectories: one optimum of a result folder resampled at a controller's rate.

The optimum's joint positions at its nodes are interpolated per joint by a cubic spline
(``scipy.interpolate.CubicSpline``): it passes through every node, is C2 (positions, velocities
and accelerations continuous), and its end conditions follow the problem:

* start: clamped, qd(0) = 0, when the problem imposes zero initial velocity (the planners'
  ``initial.zero_velocity``); otherwise not-a-knot (the first two intervals share one cubic);
* end: at rest, qd(T) = qdd(T) = 0, when the plan ends at rest: its task's reference stops at
  t = T (zero velocity and acceleration, as every smooth profile and waypoint path does) and the
  problem is not cyclic. A cubic has one free coefficient per end, so the last interval gets one
  more knot (its midpoint): the spline stays C2 and passes through every node. Otherwise the end
  is not-a-knot and the report says why the motion does not end at rest;
* cyclic problems (q_N = q_0): periodic, so that the motion repeats with continuous velocity and
  acceleration across the seam.

Velocities and accelerations are the spline's exact derivatives, not the planners' backward
differences (which lag half a step). Two torques are written, separately: the rigid-body torque,
Pinocchio's RNEA tau(q, qd, qdd) [N m] (what a model without joint friction needs, such as a
simulator's plant or a controller that compensates friction itself), and the robot's viscous
joint friction ``friction * qd`` [N m]. Their sum is what the drives must give: torque and power
limits are checked on it (stricter than the planner's check when its cost ignores friction). The
JointTrajectory ``effort`` is the rigid-body torque.

The problem is rebuilt from the result folder (see :mod:`ikopt.results.folder`); every limit it
enforces (joint position, velocity, torque, power, obstacle clearance) and the end-effector
tracking error (Pinocchio forward kinematics against the task's reference) are re-checked at
every resampled point; the worst value of each, when and at which joint, go to ``report.json``.

Files written by :func:`write_export`: ``trajectory.csv`` (``t [s]``, then per joint
``q_J [rad]``, ``qd_J [rad/s]``, ``qdd_J [rad/s^2]``, ``tau_rigid_body_J [N m]`` and
``tau_friction_J [N m]``; a prismatic joint's in [m], [m/s], [m/s^2] and [N]; a free-timing
optimum's path parameter ``s [m]`` and its rate ``ds/dt [m/s]`` last, [s] and [-] on waypoint
splines: the samples follow the optimised node times, s(t) the monotone spline the tracking is
checked against),
``joint_trajectory.json`` (the fields of a ROS ``trajectory_msgs/JointTrajectory``: ``header``
with a zero stamp and an empty ``frame_id``, ``joint_names``, ``points`` with ``positions``,
``velocities``, ``accelerations``, ``effort`` (the rigid-body torque) and ``time_from_start``
{``sec``, ``nanosec``}) and ``report.json``.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ikopt.errors import ConfigError, IkoptError
from ikopt.evaluation import reference_between
from ikopt.model.robot import JointLimits
from ikopt.problem.problem import InitialKind, Problem

if TYPE_CHECKING:  # scipy.interpolate is imported on use: start-up stays short
    pass

log = logging.getLogger(__name__)

#: Most samples [-] an export may hold (a day at 1 kHz is 86.4 million: refuse such typos).
MAX_SAMPLES = 10_000_000

#: Default tolerances: a limit counts as violated when exceeded by more than LIMIT_TOLERANCE
#: (in the limit's unit), the tracking when its error exceeds TRACKING_TOLERANCE [m].
LIMIT_TOLERANCE = 1e-6
TRACKING_TOLERANCE = 1e-4

#: Cyclic problems whose end and start configurations differ by more than this [rad] are
#: interpolated without the periodic end condition.
CYCLIC_TOLERANCE = 1e-6

#: The task's reference counts as stopped at t = T when its velocity and acceleration norms
#: there are at most this (in the task's units: [m/s], [rad/s], [m/s^2], [rad/s^2]).
REST_TOLERANCE = 1e-9

#: The units of a joint's position, velocity, acceleration and effort, by joint kind.
REVOLUTE_UNITS = ("rad", "rad/s", "rad/s^2", "N m")
PRISMATIC_UNITS = ("m", "m/s", "m/s^2", "N")


@dataclass(frozen=True)
class Check:
    """The worst point of one checked quantity over the resampled trajectory.

    quantity: ``joint_position`` [rad], ``joint_velocity`` [rad/s], ``joint_torque`` [N m]
    (rigid-body plus friction), ``joint_power`` [W], ``tracking_position`` [m] (the norm of the
    position error) or, for tasks with an orientation, ``tracking_orientation`` [rad] (the
    rotation angle of the orientation error) or, with obstacles, ``clearance`` [m] (the smallest
    distance; its limit the scene's margin, its excess ``margin - clearance``, its joint
    ``robot geometry/obstacle``); value: the quantity there (signed, in its
    unit; the error norm for tracking); limit: the bound it is compared with (signed: the
    nearer position bound, or the bound with the value's sign), ``None`` when the problem does
    not limit it; excess: value beyond the limit (``|value| - |limit|``, or the distance past
    the position bound; negative = margin left), ``None`` without a limit; time [s] and joint of
    the worst point (``joint`` is ``None`` for tracking); violated: excess above the tolerance.
    """

    quantity: str
    value: float
    limit: float | None
    excess: float | None
    time: float
    joint: str | None
    violated: bool

    def describe(self) -> dict:
        return {
            "quantity": self.quantity,
            "value": self.value,
            "limit": self.limit,
            "excess": self.excess,
            "time_s": self.time,
            "joint": self.joint,
            "violated": self.violated,
        }


@dataclass(frozen=True)
class ExportedTrajectory:
    """An optimum resampled at ``rate``.

    t (M,) [s]; q (M, n) [rad]; qd (M, n) [rad/s]; qdd (M, n) [rad/s^2]; tau_rigid_body
    (M, n) [N m]: Pinocchio's RNEA tau(q, qd, qdd); tau_friction (M, n) [N m]: the robot's
    viscous joint friction ``friction * qd`` (their sum is :attr:`tau`); joint_names (n);
    rate [Hz]; optimum: 1-based index in the folder (of ``count``); start, end: the spline's
    end conditions (``clamped``, ``rest`` (qd = qdd = 0), ``not-a-knot``, ``periodic``);
    end_note: why the motion does not end at rest ("" when it does); node_error: max
    |q(t_k) - q_k| over the optimum's nodes [rad]; checks: the worst point of every limited
    quantity and of the tracking errors; tolerances: ``limit`` (in each limit's unit) and
    ``tracking`` ([m] for positions, [rad] for orientations). A free-timing optimum also has
    path_parameter (M,) (s(t) at the samples, in ``path_unit``: [m] of arc length, [s] on
    waypoint splines) and path_rate (M,) (ds/dt [m/s], [-] on waypoint splines), sampled from
    :func:`ikopt.evaluation.path_parameter_spline` (None on the task's own law).
    """

    source: Path
    problem_name: str
    optimum: int
    count: int
    rate: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau_rigid_body: np.ndarray
    tau_friction: np.ndarray
    joint_names: tuple[str, ...]
    joint_units: tuple[tuple[str, str, str, str], ...]
    start: str
    end: str
    end_note: str
    node_error: float
    checks: tuple[Check, ...]
    tolerances: dict[str, float]
    path_parameter: np.ndarray | None = None
    path_rate: np.ndarray | None = None
    path_unit: str = ""

    @property
    def tau(self) -> np.ndarray:
        """What the drives must give, rigid-body plus friction torque (M, n) [N m]."""
        return self.tau_rigid_body + self.tau_friction

    @property
    def ends_at_rest(self) -> bool:
        """Whether the exported motion ends with qd(T) = qdd(T) = 0."""
        return self.end == "rest"

    @property
    def ok(self) -> bool:
        """Whether no check is violated."""
        return not any(c.violated for c in self.checks)

    @property
    def violations(self) -> tuple[Check, ...]:
        return tuple(c for c in self.checks if c.violated)

    @property
    def rate_unit(self) -> str:
        """The path speed's unit: [m/s] for arc length, [-] for a waypoint spline's time."""
        return "-" if self.path_unit == "s" else f"{self.path_unit}/s"

    def timing_report(self) -> dict:
        """How the samples are timed: the task's own law, or free timing with the path
        parameter's columns and their units."""
        if self.path_parameter is None:
            return {"kind": "fixed"}
        return {"kind": "free", "parameter_unit": self.path_unit, "rate_unit": self.rate_unit,
                "columns": list(timing_columns(self)),
                "s_end": float(self.path_parameter[-1]),
                "peak_rate": float(self.path_rate.max()),
                "interpolation": "monotone cubic Hermite through the nodes' s_k (PCHIP slopes, "
                "zero at a start at rest)"}  # fmt: skip

    def report(self) -> dict:
        """The content of ``report.json``."""
        return {
            "result": str(self.source),
            "problem": self.problem_name,
            "optimum": self.optimum,
            "optima": self.count,
            "rate_hz": self.rate,
            "samples": len(self.t),
            "duration_s": float(self.t[-1]),
            "interpolation": {
                "method": "C2 cubic spline through the nodes (scipy CubicSpline; with a rest end "
                "make_interp_spline, one more knot in the last interval)",
                "start": self.start,
                "end": self.end,
                "ends_at_rest": self.ends_at_rest,
                "end_note": self.end_note,
            },
            "torques": {
                "tau_rigid_body": "pinocchio rnea(q, qd, qdd) [N m]",
                "tau_friction": "viscous joint friction: friction * qd [N m]",
                "checked": "tau_rigid_body + tau_friction (what the drives must give)",
                "joint_trajectory_effort": "tau_rigid_body",
            },
            "timing": self.timing_report(),
            "node_error_rad": self.node_error,
            "tolerances": self.tolerances,
            "checks": [c.describe() for c in self.checks],
            "ok": self.ok,
        }


def time_grid(duration: float, rate: float) -> np.ndarray:
    """Times k / rate [s] from 0 to ``duration`` [s], and ``duration`` itself when it is not on
    the grid (a last, shorter step)."""
    count = math.floor(duration * rate + 1e-9)
    t = np.arange(count + 1) / rate
    if duration - t[-1] > 1e-9:
        t = np.append(t, duration)
    return t


def rest_end_note(problem: Problem) -> str:
    """Why a plan of ``problem`` does not end at rest, or "" when it does: not cyclic, and the
    task's reference stops at t = T (velocity and acceleration norms at most
    :data:`REST_TOLERANCE`)."""
    if problem.initial.kind is InitialKind.CYCLIC:
        return "a cyclic problem: the motion repeats (periodic spline)"
    task = problem.task
    ref = task.reference(np.array([task.duration]))
    speed = float(np.linalg.norm(ref.velocity[0]))
    acceleration = float(np.linalg.norm(ref.acceleration[0]))
    if speed > REST_TOLERANCE or acceleration > REST_TOLERANCE:
        return (f"the task's reference still moves at t = T (velocity norm {speed:.3g}, "
                f"acceleration norm {acceleration:.3g} in its units): the end is not-a-knot")  # fmt: skip
    return ""


def spline(problem: Problem, t: np.ndarray, q: np.ndarray):
    """The C2 cubic spline through (t [s], q [rad]) with the problem's end conditions, and the
    names of its start and end conditions (see the module's docstring)."""
    from scipy.interpolate import CubicSpline

    n = q.shape[1]
    if problem.initial.kind is InitialKind.CYCLIC:
        if np.max(np.abs(q[-1] - q[0])) <= CYCLIC_TOLERANCE:
            q = q.copy()
            q[-1] = q[0]
            return CubicSpline(t, q, bc_type="periodic"), "periodic", "periodic"
        log.warning("cyclic problem, but q_N and q_0 differ by %.3g rad: not-a-knot ends",
                    float(np.max(np.abs(q[-1] - q[0]))))  # fmt: skip
    clamped = problem.initial.zero_velocity and problem.initial.kind is not InitialKind.CYCLIC
    start = "clamped" if clamped else "not-a-knot"
    if not rest_end_note(problem) and len(t) >= 4:
        return _spline_to_rest(t, q, clamped), start, "rest"
    if clamped:
        return CubicSpline(t, q, bc_type=((1, np.zeros(n)), "not-a-knot")), start, "not-a-knot"
    return CubicSpline(t, q, bc_type="not-a-knot"), start, "not-a-knot"


def _spline_to_rest(t: np.ndarray, q: np.ndarray, clamped: bool):
    """The C2 cubic B-spline through every node (t [s], q [rad]) with qd(T) = qdd(T) = 0, and
    qd(0) = 0 when ``clamped`` (else not-a-knot at the start: no knot at t_1). The two end
    conditions need one more coefficient than a cubic through the nodes has: one more knot, at
    the middle of the last interval."""
    from scipy.interpolate import make_interp_spline

    zero = np.zeros(q.shape[1])
    first = t[1:-1] if clamped else t[2:-1]
    interior = np.concatenate([first, [(t[-2] + t[-1]) / 2]])
    knots = np.concatenate([np.full(4, t[0]), interior, np.full(4, t[-1])])
    left = [(1, zero)] if clamped else None
    return make_interp_spline(t, q, k=3, t=knots, bc_type=(left, [(1, zero), (2, zero)]), axis=0)


def check_rate(rate: float) -> float:
    if not isinstance(rate, (int, float)) or not math.isfinite(rate) or rate <= 0:
        raise ConfigError("command line", "--rate", rate, "must be a positive number [Hz]")
    return float(rate)


def export_result(
    result_dir: str | Path,
    rate: float,
    optimum: int = 1,
    limit_tolerance: float = LIMIT_TOLERANCE,
    tracking_tolerance: float = TRACKING_TOLERANCE,
    problem: Problem | None = None,
) -> ExportedTrajectory:
    """Resample optimum ``optimum`` (1 = the best) of the result folder ``result_dir`` at
    ``rate`` [Hz] and check it against its problem (rebuilt from the folder, or ``problem``).

    Raises :class:`ConfigError` for a rate that is not positive, an optimum out of range, a
    folder that is not a result folder or whose problem cannot be rebuilt.
    """
    from ikopt.results.folder import load_result_folder

    rate = check_rate(rate)
    loaded = load_result_folder(result_dir, rebuild=problem is None)
    problem = problem or loaded.problem
    count = len(loaded.trajectories)
    if (
        isinstance(optimum, bool)
        or not isinstance(optimum, (int, np.integer))
        or not (1 <= optimum <= count)
    ):
        raise ConfigError(
            "command line", "--optimum", optimum,
            f"out of range: {loaded.path} holds {count} optim{'um' if count == 1 else 'a'} "
            f"(1..{count})",
        )  # fmt: skip
    robot = problem.robot
    if robot.nq != robot.nv or len(robot.joint_names) != robot.nq:
        raise IkoptError(
            f"robot {robot.name}: exporting needs one coordinate per joint (nq = {robot.nq}, "
            f"nv = {robot.nv}, {len(robot.joint_names)} joints)"
        )
    traj = loaded.trajectories[optimum - 1]
    duration = float(traj.t[-1])
    samples = math.floor(duration * rate + 1e-9) + 2
    if samples > MAX_SAMPLES:
        raise ConfigError("command line", "--rate", rate,
                          f"{samples} samples over {duration:g} s: more than {MAX_SAMPLES}")  # fmt: skip
    fit, start, end = spline(problem, traj.t, traj.q)
    t = time_grid(duration, rate)
    q, qd, qdd = fit(t), fit(t, 1), fit(t, 2)
    node_error = float(np.max(np.abs(fit(traj.t) - traj.q)))
    rigid = np.array([robot.inverse_dynamics(a, b, c) for a, b, c in zip(q, qd, qdd)])
    friction = robot.friction * qd
    reference = _reference_values(problem, traj, t)
    timing = _sampled_timing(problem, traj, t)
    checks = _checks(problem, t, q, qd, rigid + friction, limit_tolerance, tracking_tolerance,
                     reference)
    return ExportedTrajectory(
        source=loaded.path,
        problem_name=problem.name,
        optimum=int(optimum),
        count=count,
        rate=rate,
        t=t,
        q=q,
        qd=qd,
        qdd=qdd,
        tau_rigid_body=rigid,
        tau_friction=friction,
        joint_names=tuple(robot.joint_names),
        joint_units=joint_units(robot),
        start=start,
        end=end,
        end_note="" if end == "rest" else (rest_end_note(problem)
                                            or "fewer than 4 nodes: the end is not-a-knot"),
        node_error=node_error,
        checks=checks,
        tolerances={"limit": limit_tolerance, "tracking": tracking_tolerance},
        **timing,
    )


def _sampled_timing(problem: Problem, traj, t: np.ndarray) -> dict:
    """A free-timing optimum's s(t) and ds/dt at the samples ``t`` [s] and the parameter's unit
    (:func:`ikopt.evaluation.path_parameter_spline`, the spline the tracking check uses), or
    nothing on the task's own law."""
    if traj.path_parameter is None:
        return {}
    from ikopt.evaluation import path_parameter_spline
    from ikopt.task.path import GeometricPath

    fit = path_parameter_spline(problem, traj.t, traj.path_parameter)
    return {"path_parameter": fit(t), "path_rate": fit(t, 1),
            "path_unit": GeometricPath(problem.task).unit}  # fmt: skip


def joint_units(robot) -> tuple[tuple[str, str, str, str], ...]:
    """Per joint (in velocity order), the units of its position, velocity, acceleration and
    effort: a prismatic joint's [m], [m/s], [m/s^2], [N]; any other's [rad], [rad/s],
    [rad/s^2], [N m]."""
    units = []
    for joint in robot.model.joints[1:]:
        kind = joint.shortname()
        prismatic = "Prismatic" in kind or kind.startswith("JointModelP")
        units += [PRISMATIC_UNITS if prismatic else REVOLUTE_UNITS] * joint.nv
    return tuple(units)


def _problem_limits(problem: Problem) -> JointLimits:
    """The problem's joint limits from its constraint objects (``inf`` where none)."""
    robot = problem.robot
    box = problem.position_bounds()
    inf_q, inf_v = np.full(robot.nq, np.inf), np.full(robot.nv, np.inf)
    lower, upper = box if box is not None else (-inf_q, inf_q)

    def bound(name):
        c = problem.constraint(name)
        return inf_v if c is None else np.asarray(c.limit, dtype=float)

    return JointLimits(lower, upper, *(bound(n) for n in ("joint_velocity", "joint_torque",
                                                           "joint_power")))  # fmt: skip


def _reference_values(problem: Problem, traj, t) -> np.ndarray:
    """The reference's task values at the resampled times ``t`` [s] (the task's own law, or for
    a free-timing optimum p(s(t)): :func:`ikopt.evaluation.reference_between`)."""
    return reference_between(problem, traj.t, traj.path_parameter, t)


def _checks(problem: Problem, t, q, qd, tau, limit_tol: float, track_tol: float,
            reference=None):
    """Every limit and the tracking checked at the samples t [s]; ``reference``: the task's
    reference values at t (None: the task's own time law)."""
    robot, lim = problem.robot, _problem_limits(problem)
    if reference is None:
        reference = problem.task.reference(t).value
    names = robot.joint_names
    out = []
    lower = np.full(robot.nq, -np.inf) if lim.lower is None else np.asarray(lim.lower, float)
    upper = np.full(robot.nq, np.inf) if lim.upper is None else np.asarray(lim.upper, float)
    if np.any(np.isfinite(lower)) or np.any(np.isfinite(upper)):
        below, above = lower - q, q - upper
        excess = np.maximum(below, above)
        k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
        bound = lower[j] if below[k, j] >= above[k, j] else upper[j]
        out.append(_check("joint_position", q[k, j], bound, excess[k, j], t[k], names[j],
                          limit_tol))  # fmt: skip
    else:
        out.append(_worst("joint_position", q, t, names))
    power = tau * qd
    for quantity, series, bound in (
        ("joint_velocity", qd, lim.velocity),
        ("joint_torque", tau, lim.torque),
        ("joint_power", power, lim.power),
    ):
        bound = np.asarray(bound, dtype=float)
        if np.any(np.isfinite(bound)):
            excess = np.where(np.isfinite(bound), np.abs(series) - bound, -np.inf)
            k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
            signed = math.copysign(bound[j], series[k, j])
            out.append(_check(quantity, series[k, j], signed, excess[k, j], t[k], names[j],
                              limit_tol))  # fmt: skip
        else:
            out.append(_worst(quantity, series, t, names))
    task = problem.task
    parts = task.tracking_errors(task.difference(reference, task.values(robot, q)))
    for part, quantity in (("position_m", "tracking_position"),
                           ("orientation_rad", "tracking_orientation")):  # fmt: skip
        if part in parts:
            error = parts[part]
            k = int(np.argmax(error))
            out.append(Check(quantity, float(error[k]), track_tol, float(error[k] - track_tol),
                             float(t[k]), None, bool(error[k] > track_tol)))  # fmt: skip
    clearance = problem.constraint("clearance")
    if clearance is not None:
        out.append(_clearance_check(clearance, robot, t, q, limit_tol))
    return tuple(out)


def _clearance_check(clearance, robot, t, q, tol) -> Check:
    """The smallest clearance [m] of the constraint's rows over the resampled points against
    their lower bound (the scene's margin): a clearance between 0 and the margin is violated."""
    D = clearance.configuration_values(robot, q)
    excess = clearance.bounds()[0] - D
    k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    prim, obs = clearance.scene.pairs()[j]
    return _check("clearance", D[k, j], clearance.bounds()[0][j], excess[k, j], t[k],
                  f"{prim}/{obs}", tol)  # fmt: skip


def _check(quantity, value, limit, excess, time, joint, tol) -> Check:
    return Check(quantity, float(value), float(limit), float(excess), float(time), joint,
                 bool(excess > tol))  # fmt: skip


def _worst(quantity, series, t, names) -> Check:
    k, j = np.unravel_index(int(np.argmax(np.abs(series))), series.shape)
    return Check(quantity, float(series[k, j]), None, None, float(t[k]), names[j], False)


# -- files -------------------------------------------------------------------------------------------
def time_from_start(t: float) -> dict:
    """``{sec, nanosec}`` of ``t`` [s]: integers, 0 <= nanosec < 10^9, to the nearest ns."""
    sec, nanosec = divmod(round(t * 1e9), 10**9)
    return {"sec": int(sec), "nanosec": int(nanosec)}


def joint_trajectory_message(exported: ExportedTrajectory) -> dict:
    """A ``trajectory_msgs/JointTrajectory`` as a JSON-ready mapping (ROS 2 field names)."""
    points = [
        {
            "positions": exported.q[k].tolist(),
            "velocities": exported.qd[k].tolist(),
            "accelerations": exported.qdd[k].tolist(),
            "effort": exported.tau_rigid_body[k].tolist(),
            "time_from_start": time_from_start(float(tk)),
        }
        for k, tk in enumerate(exported.t)
    ]
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": list(exported.joint_names),
        "points": points,
    }


#: The CSV's column groups after ``t [s]``: (prefix, which of the joint's units).
CSV_COLUMNS = (("q", 0), ("qd", 1), ("qdd", 2), ("tau_rigid_body", 3), ("tau_friction", 3))


def timing_columns(exported: ExportedTrajectory) -> tuple[str, ...]:
    """A free-timing export's path columns, ``s [UNIT]`` and ``ds/dt [UNIT]`` (none on the
    task's own law)."""
    if exported.path_parameter is None:
        return ()
    return (f"s [{exported.path_unit}]", f"ds/dt [{exported.rate_unit}]")


def csv_header(exported: ExportedTrajectory) -> list[str]:
    """``t [s]``, then ``PREFIX_JOINT [UNIT]`` for every group of :data:`CSV_COLUMNS` and
    joint, then a free-timing export's :func:`timing_columns`."""
    return ["t [s]", *(f"{prefix}_{name} [{units[which]}]" for prefix, which in CSV_COLUMNS
                       for name, units in zip(exported.joint_names, exported.joint_units)),
            *timing_columns(exported)]  # fmt: skip


def csv_text(exported: ExportedTrajectory) -> str:
    """``trajectory.csv``: the :func:`csv_header` row, then one row per sample, full
    precision."""
    stream = io.StringIO()
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(csv_header(exported))
    timed = () if exported.path_parameter is None else (exported.path_parameter,
                                                         exported.path_rate)  # fmt: skip
    table = np.column_stack([exported.t, exported.q, exported.qd, exported.qdd,
                             exported.tau_rigid_body, exported.tau_friction, *timed])  # fmt: skip
    for row in table:
        writer.writerow([repr(float(v)) for v in row])
    return stream.getvalue()


def default_out_dir(exported: ExportedTrajectory) -> Path:
    rate = f"{exported.rate:g}".replace(".", "p")
    return exported.source / f"export_{rate}hz_optimum{exported.optimum}"


def write_export(
    exported: ExportedTrajectory, out_dir: str | Path | None = None, overwrite: bool = False
) -> Path:
    """Write ``trajectory.csv``, ``joint_trajectory.json`` and ``report.json`` into the export
    folder ``out_dir`` (default: ``export_<rate>hz_optimum<K>`` inside the result folder),
    written whole in a staging folder and swapped in (:func:`ikopt.files.staged_folder`: an
    older export is replaced, another folder only with ``overwrite``, never the result folder
    itself nor one of its files); returns the folder."""
    from ikopt.files import staged_folder
    from ikopt.report.writer import jsonable

    out = Path(out_dir) if out_dir is not None else default_out_dir(exported)
    with staged_folder(out, "export", overwrite, protect=(exported.source,)) as staging:
        (staging / "trajectory.csv").write_text(csv_text(exported), encoding="utf-8")
        (staging / "joint_trajectory.json").write_text(
            json.dumps(joint_trajectory_message(exported)), encoding="utf-8"
        )
        (staging / "report.json").write_text(
            json.dumps(jsonable(exported.report()), indent=2), encoding="utf-8"
        )
    return out


def summary_lines(exported: ExportedTrajectory) -> list[str]:
    """Human-readable lines of the checks (what ``ikopt export`` prints)."""
    units = {"joint_position": "rad", "joint_velocity": "rad/s", "joint_torque": "N m",
             "joint_power": "W", "tracking_position": "m", "tracking_orientation": "rad",
             "clearance": "m"}  # fmt: skip
    lines = [
        f"{exported.problem_name}: optimum {exported.optimum} of {exported.count} resampled at "
        f"{exported.rate:g} Hz ({len(exported.t)} points over {exported.t[-1]:g} s), cubic "
        f"spline: start {exported.start}, end {exported.end}; through the nodes within "
        f"{exported.node_error:.2g} rad",
        "  ends at rest (qd = qdd = 0 at t = T)" if exported.ends_at_rest
        else f"  does NOT end at rest: {exported.end_note}",
    ]
    if exported.path_parameter is not None:
        lines.append(f"  free timing: s from 0 to {exported.path_parameter[-1]:.6g} "
                     f"{exported.path_unit}, peak ds/dt {exported.path_rate.max():.4g} "
                     f"{exported.rate_unit} (columns {', '.join(timing_columns(exported))})")  # fmt: skip
    for c in exported.checks:
        unit = units[c.quantity]
        where = f"t = {c.time:.6g} s" + ("" if c.joint is None else f", {c.joint}")
        if c.limit is None:
            lines.append(f"  {c.quantity:<15} worst {c.value:.6g} {unit} at {where} (no limit)")
            continue
        state = "VIOLATED" if c.violated else "ok"
        if c.quantity.startswith("tracking_"):
            lines.append(f"  {c.quantity:<15} max {c.value:.3g} {unit} at {where} "
                         f"(tolerance {c.limit:g} {unit}): {state}")  # fmt: skip
            continue
        past = f"exceeds by {c.excess:.3g}" if c.excess > 0 else f"margin {-c.excess:.3g}"
        lines.append(f"  {c.quantity:<15} worst {c.value:.6g} {unit} at {where} "
                     f"(limit {c.limit:.6g} {unit}, {past} {unit}): {state}")  # fmt: skip
    return lines
