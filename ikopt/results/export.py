"""Executable trajectories: one optimum of a result folder resampled at a controller's rate.

The optimum's joint positions at its nodes are interpolated per joint by a cubic spline
(``scipy.interpolate.CubicSpline``): it passes through every node, is C2 (positions, velocities
and accelerations continuous), and its end conditions follow the problem:

* start: clamped, qd(0) = 0, when the problem imposes zero initial velocity (the planners'
  ``initial.zero_velocity``); otherwise not-a-knot (the first two intervals share one cubic);
* end: not-a-knot (the problem prescribes nothing there: the velocity comes from the data);
* cyclic problems (q_N = q_0): periodic, so that the motion repeats with continuous velocity and
  acceleration across the seam.

Velocities and accelerations are the spline's exact derivatives, not the planners' backward
differences (which lag half a step). The effort is what the drives must give: Pinocchio's RNEA
tau(q, qd, qdd) plus the robot's viscous friction ``friction * qd``; torque and power limits are
checked on it (stricter than the planner's check when its cost ignores friction).

The problem is rebuilt from the result folder (see :mod:`ikopt.results.folder`); every limit it
enforces (joint position, velocity, torque, power, obstacle clearance) and the end-effector
tracking error (Pinocchio forward kinematics against the task's reference) are re-checked at
every resampled point; the worst value of each, when and at which joint, go to ``report.json``.

Files written by :func:`write_export`: ``trajectory.csv`` (t, q, qd, qdd, tau per joint),
``joint_trajectory.json`` (the fields of a ROS ``trajectory_msgs/JointTrajectory``: ``header``
with a zero stamp and an empty ``frame_id``, ``joint_names``, ``points`` with ``positions``,
``velocities``, ``accelerations``, ``effort`` and ``time_from_start`` {``sec``, ``nanosec``})
and ``report.json``.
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


@dataclass(frozen=True)
class Check:
    """The worst point of one checked quantity over the resampled trajectory.

    quantity: ``joint_position`` [rad], ``joint_velocity`` [rad/s], ``joint_torque`` [N m],
    ``joint_power`` [W], ``tracking_error`` [m] or, with obstacles, ``clearance`` [m]; value:
    the quantity there (signed, in its unit; the error norm for tracking; the smallest
    distance for clearance); limit: the bound it is compared with (signed: the nearer
    position bound, or the bound with the value's sign; the scene's margin for clearance),
    ``None`` when the problem does not limit it; excess: value beyond the limit (``|value| -
    |limit|``, the distance past the position bound, or ``margin - clearance``; negative =
    margin left), ``None`` without a limit; time [s] and joint of the worst point (``joint`` is
    ``None`` for tracking, ``robot geometry/obstacle`` for clearance); violated: excess above
    the tolerance.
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

    t (M,) [s]; q (M, n) [rad]; qd (M, n) [rad/s]; qdd (M, n) [rad/s^2]; tau (M, n) [N m]
    (RNEA + viscous friction); joint_names (n); rate [Hz]; optimum: 1-based index in the
    folder (of ``count``); start, end: the spline's end conditions (``clamped``,
    ``not-a-knot``, ``periodic``); node_error: max |q(t_k) - q_k| over the optimum's nodes
    [rad]; checks: the worst point of every limited quantity and of the tracking error;
    tolerances: ``limit`` (in each limit's unit) and ``tracking`` [m].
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
    tau: np.ndarray
    joint_names: tuple[str, ...]
    start: str
    end: str
    node_error: float
    checks: tuple[Check, ...]
    tolerances: dict[str, float]

    @property
    def ok(self) -> bool:
        """Whether no check is violated."""
        return not any(c.violated for c in self.checks)

    @property
    def violations(self) -> tuple[Check, ...]:
        return tuple(c for c in self.checks if c.violated)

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
                "method": "cubic spline through the nodes (scipy CubicSpline), C2",
                "start": self.start,
                "end": self.end,
            },
            "effort": "pinocchio rnea(q, qd, qdd) + friction * qd [N m]",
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


def spline(problem: Problem, t: np.ndarray, q: np.ndarray):
    """The C2 cubic spline through (t [s], q [rad]) with the problem's end conditions, and the
    names of its start and end conditions."""
    from scipy.interpolate import CubicSpline

    n = q.shape[1]
    if problem.initial.kind is InitialKind.CYCLIC:
        if np.max(np.abs(q[-1] - q[0])) <= CYCLIC_TOLERANCE:
            q = q.copy()
            q[-1] = q[0]
            return CubicSpline(t, q, bc_type="periodic"), "periodic", "periodic"
        log.warning("cyclic problem, but q_N and q_0 differ by %.3g rad: not-a-knot ends",
                    float(np.max(np.abs(q[-1] - q[0]))))  # fmt: skip
    if problem.initial.zero_velocity and problem.initial.kind is not InitialKind.CYCLIC:
        return CubicSpline(t, q, bc_type=((1, np.zeros(n)), "not-a-knot")), "clamped", "not-a-knot"
    return CubicSpline(t, q, bc_type="not-a-knot"), "not-a-knot", "not-a-knot"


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
    tau = np.array([robot.inverse_dynamics(a, b, c, friction=True) for a, b, c in zip(q, qd, qdd)])
    checks = _checks(problem, t, q, qd, tau, limit_tolerance, tracking_tolerance)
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
        tau=tau,
        joint_names=tuple(robot.joint_names),
        start=start,
        end=end,
        node_error=node_error,
        checks=checks,
        tolerances={"limit": limit_tolerance, "tracking_m": tracking_tolerance},
    )


@dataclass(frozen=True)
class _Limits:
    """The problem's joint limits from its constraint objects (``inf`` where none)."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray
    power: np.ndarray

    @staticmethod
    def of(problem: Problem) -> _Limits:
        robot = problem.robot
        box = problem.position_bounds()
        inf_q, inf_v = np.full(robot.nq, np.inf), np.full(robot.nv, np.inf)
        lower, upper = box if box is not None else (-inf_q, inf_q)

        def bound(name):
            c = problem.constraint(name)
            return inf_v if c is None else np.asarray(c.limit, dtype=float)

        return _Limits(lower, upper, *(bound(n) for n in ("joint_velocity", "joint_torque",
                                                           "joint_power")))  # fmt: skip


def _checks(problem: Problem, t, q, qd, tau, limit_tol: float, track_tol: float):
    robot, lim = problem.robot, _Limits.of(problem)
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
    error = task.tracking_norm(task.difference(task.reference(t).value, task.values(robot, q)))
    k = int(np.argmax(error))
    out.append(Check("tracking_error", float(error[k]), track_tol, float(error[k] - track_tol),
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
            "effort": exported.tau[k].tolist(),
            "time_from_start": time_from_start(float(tk)),
        }
        for k, tk in enumerate(exported.t)
    ]
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": list(exported.joint_names),
        "points": points,
    }


def csv_text(exported: ExportedTrajectory) -> str:
    """``trajectory.csv``: t [s], then q [rad], qd [rad/s], qdd [rad/s^2], tau [N m] per joint."""
    names = exported.joint_names
    stream = io.StringIO()
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(["t", *(f"{p}_{n}" for p in ("q", "qd", "qdd", "tau") for n in names)])
    table = np.column_stack([exported.t, exported.q, exported.qd, exported.qdd, exported.tau])
    for row in table:
        writer.writerow([repr(float(v)) for v in row])
    return stream.getvalue()


def default_out_dir(exported: ExportedTrajectory) -> Path:
    rate = f"{exported.rate:g}".replace(".", "p")
    return exported.source / f"export_{rate}hz_optimum{exported.optimum}"


def write_export(exported: ExportedTrajectory, out_dir: str | Path | None = None) -> Path:
    """Write ``trajectory.csv``, ``joint_trajectory.json`` and ``report.json`` into ``out_dir``
    (default: ``export_<rate>hz_optimum<K>`` inside the result folder); returns the folder."""
    from ikopt.report.writer import atomic_write_text, jsonable

    out = Path(out_dir) if out_dir is not None else default_out_dir(exported)
    if out.exists() and not out.is_dir():
        raise ConfigError("command line", "--out", str(out), "exists and is not a folder")
    atomic_write_text(out / "trajectory.csv", csv_text(exported))
    atomic_write_text(out / "joint_trajectory.json", json.dumps(joint_trajectory_message(exported)))
    atomic_write_text(out / "report.json", json.dumps(jsonable(exported.report()), indent=2))
    for name in ("trajectory.csv", "joint_trajectory.json", "report.json"):
        (out / name).chmod(0o644)
    return out


def summary_lines(exported: ExportedTrajectory) -> list[str]:
    """Human-readable lines of the checks (what ``ikopt export`` prints)."""
    units = {"joint_position": "rad", "joint_velocity": "rad/s", "joint_torque": "N m",
             "joint_power": "W", "tracking_error": "m", "clearance": "m"}  # fmt: skip
    lines = [
        f"{exported.problem_name}: optimum {exported.optimum} of {exported.count} resampled at "
        f"{exported.rate:g} Hz ({len(exported.t)} points over {exported.t[-1]:g} s), cubic "
        f"spline: start {exported.start}, end {exported.end}; through the nodes within "
        f"{exported.node_error:.2g} rad"
    ]
    for c in exported.checks:
        unit = units[c.quantity]
        where = f"t = {c.time:.6g} s" + ("" if c.joint is None else f", {c.joint}")
        if c.limit is None:
            lines.append(f"  {c.quantity:<15} worst {c.value:.6g} {unit} at {where} (no limit)")
            continue
        state = "VIOLATED" if c.violated else "ok"
        if c.quantity == "tracking_error":
            lines.append(f"  {c.quantity:<15} max {c.value:.3g} {unit} at {where} "
                         f"(tolerance {c.limit:g} {unit}): {state}")  # fmt: skip
            continue
        past = f"exceeds by {c.excess:.3g}" if c.excess > 0 else f"margin {-c.excess:.3g}"
        lines.append(f"  {c.quantity:<15} worst {c.value:.6g} {unit} at {where} "
                     f"(limit {c.limit:.6g} {unit}, {past} {unit}): {state}")  # fmt: skip
    return lines
