"""The ``replay`` planner: evaluate a given joint trajectory (CSV or NPZ) against a problem."""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ikopt.errors import IkoptError, ProblemError
from ikopt.evaluation import JointTrajectory, check_uniform, evaluate
from ikopt.planners.base import Planner, Result, Status
from ikopt.problem.problem import InitialKind, Problem
from ikopt.settings import Settings, field


@dataclass(frozen=True)
class ReplaySettings(Settings):
    trajectory: Path = field(doc="CSV (t, q..., [qd..., qdd...]) or NPZ (t, q[, qd, qdd])")
    use_file_derivatives: bool = field(
        True, doc="use the file's qd/qdd columns when present (else finite differences)"
    )
    tracking_tolerance: float = field(
        1e-3,
        unit="[m] and [rad]",
        doc="success needs tracking (position and orientation) within this, at the nodes and "
        "between them (the cubic spline through the nodes, ikopt.evaluation.Continuity)",
    )
    limit_tolerance: float = field(1e-6, doc="success needs limit violations within this")


def read_trajectory(path: Path, problem: Problem, use_derivatives: bool = True) -> JointTrajectory:
    """Read a trajectory file; velocity and acceleration columns are optional."""
    robot = problem.robot
    if path.suffix.lower() == ".npz":
        with np.load(path) as data:
            arrays = {k: np.asarray(data[k], dtype=float) for k in data.files}
    else:
        arrays = _read_csv(path, robot.nq, robot.nv)
    if "t" not in arrays or "q" not in arrays:
        raise IkoptError("the file needs t and q")
    t, q = arrays["t"].ravel(), np.atleast_2d(arrays["q"])
    if q.shape != (len(t), robot.nq):
        raise IkoptError(f"q has shape {q.shape}, expected ({len(t)}, {robot.nq})")
    if not np.all(np.isfinite(q)):
        raise IkoptError("q has non-finite values")
    check_uniform(t)
    if use_derivatives and "qd" in arrays and "qdd" in arrays:
        return JointTrajectory(t, q, np.atleast_2d(arrays["qd"]), np.atleast_2d(arrays["qdd"]))
    cyclic = problem.initial.kind is InitialKind.CYCLIC
    return JointTrajectory.from_positions(t, q, problem.initial.zero_velocity, cyclic)


def _read_csv(path: Path, nq: int, nv: int) -> dict[str, np.ndarray]:
    with path.open(newline="", encoding="utf-8") as stream:
        rows = [r for r in csv.reader(stream) if r and not r[0].startswith("#")]
    if len(rows) < 2:
        raise IkoptError("the CSV file has no data rows")
    header = [h.strip() for h in rows[0]]
    try:
        data = np.array([[float(v) for v in r] for r in rows[1:]])
    except ValueError as exc:
        raise IkoptError(f"non-numeric value in the CSV file ({exc})") from exc
    if data.shape[1] != len(header):
        raise IkoptError("rows and header have different lengths")
    cols = len(header)
    if cols not in (1 + nq, 1 + nq + 2 * nv):
        raise IkoptError(
            f"{cols} columns; expected t and {nq} positions (and {2 * nv} derivatives)"
        )
    out = {"t": data[:, 0], "q": data[:, 1 : 1 + nq]}
    if cols == 1 + nq + 2 * nv:
        out["qd"] = data[:, 1 + nq : 1 + nq + nv]
        out["qdd"] = data[:, 1 + nq + nv :]
    return out


class ReplayPlanner(Planner):
    """Evaluates the file named in the settings; its status says whether it tracks the task
    within ``tracking_tolerance`` (at the nodes, else ``infeasible``; between them, else
    ``discontinuous``) and respects the problem's limits within ``limit_tolerance``."""

    kind = "replay"
    settings_class = ReplaySettings

    def check(self, problem: Problem) -> None:
        self._read(problem)

    def _read(self, problem: Problem) -> JointTrajectory:
        """The trajectory file, checked against the problem (a bad one fails naming it)."""
        path = self.settings.trajectory
        if not path.is_file():
            problem.fail("planner.trajectory", str(path), "no such file")
        if path.suffix.lower() not in (".csv", ".npz"):
            problem.fail("planner.trajectory", str(path), "expected a .csv or .npz file")
        try:
            traj = read_trajectory(path, problem, self.settings.use_file_derivatives)
        except ProblemError:
            raise
        except IkoptError as exc:
            problem.fail("planner.trajectory", str(path), str(exc))
        T = problem.task.duration
        if abs(traj.t[0]) > 1e-9 or abs(traj.t[-1] - T) > 1e-6:
            problem.fail(
                "planner.trajectory", str(path),
                f"spans [{traj.t[0]:g}, {traj.t[-1]:g}] s, the task lasts [0, {T:g}] s",
            )  # fmt: skip
        return traj

    def plan(self, problem: Problem, progress=None) -> Result:
        start = time.perf_counter()
        path = self.settings.trajectory
        traj = self._read(problem)
        ev = evaluate(problem, traj)
        summary = ev.summary()
        tol = self.settings.tracking_tolerance
        ok_track = summary["max_tracking_norm"] <= tol
        ok_limits = summary["max_limit_violation"] <= self.settings.limit_tolerance
        status = Status.SUCCESS if ok_track and ok_limits else Status.INFEASIBLE
        message = ("tracks the task within tolerance at and between the nodes and respects the "
                   "limits")  # fmt: skip
        if not ok_track:
            message = (
                f"tracking error {summary['max_tracking_norm']:.3g} (m or rad) above tolerance"
            )
        elif ev.continuity.leaves_path(tol):
            status, message = Status.DISCONTINUOUS, ev.continuity.message(tol)
        elif not ok_limits:
            worst = max(ev.violations, key=ev.violations.get)
            message = f"limit {worst} violated by {ev.violations[worst]:.3g}"
        elif not ev.continuity.ok(tol):  # a step beyond the robot's velocity limit
            status, message = Status.DISCONTINUOUS, ev.continuity.message(tol)
        timings = {"evaluate": time.perf_counter() - start}
        return self.one_step_result(
            progress, status, traj, ev, message, timings, {"trajectory_file": str(path)}
        )
