"""The ``nlp`` planner: the problem's transcription (the NLP of IBGKP's final level) solved once
from a given joint motion, for the local optimum nearest to it (a recorded program, a previous
plan, a hand-made guess).

Ipopt alone, started from a smooth motion, can converge to a point whose nodes all track the
task but lie on different branches of the self-motion manifold: on the validation line a start
whose largest joint step between nodes is 0.055 rad ends at 5575 J s with a 74 rad step between
two nodes 10 ms apart (tests/test_continuity.py). The safeguard is a moving trust region
(:meth:`~ikopt.transcription.nlp.Transcription.solve_near`, ``trust_radius``): every solve keeps
each joint position within the radius of the previous solution, so the solution moves
continuously from the start to the nearest real optimum (0.0498 J s from that start). Whatever
the solve returns, a motion that is not continuous between the nodes has status
``discontinuous``, never success (:class:`~ikopt.evaluation.Continuity`).

With free timing the fixed-law optimum is solved once more with the timing free. A timed start
(a trajectory that carries its ``path_parameter``, e.g. a free-timing plan) skips the fixed-law
solve: the timed NLP is solved once, directly from its positions, path parameters and (a free
duration) its duration t[-1], on its own grid.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ikopt.errors import IkoptError
from ikopt.evaluation import CONTINUITY_TOLERANCE, JointTrajectory, evaluate
from ikopt.planners.base import Planner, Result, Status
from ikopt.planners.ibgkp import outcome_status
from ikopt.planners.minimum_time import as_outcome, frozen_solve
from ikopt.planners.replay import read_trajectory
from ikopt.planners.sizes import MAX_NLP_NODES, MAX_NLP_VARIABLES, check_count
from ikopt.problem.problem import InitialKind, Problem
from ikopt.settings import Settings, field, positive
from ikopt.transcription.nlp import IpoptOptions, Transcription
from ikopt.transcription.spline import interpolate
from ikopt.transcription.timed import TimedTranscription


@dataclass(frozen=True)
class NlpSettings(Settings):
    start: Path | None = field(
        None, doc="the start: a CSV (t, q...) or NPZ (t, q) joint motion over the task's "
        "duration (from Python: NlpPlanner(settings, start=trajectory))",
    )  # fmt: skip
    dt: float = field(0.01, unit="[s]", check=positive, reason="must be positive",
                      doc="step of the NLP's grid (the start is interpolated onto it)")  # fmt: skip
    trust_radius: float | None = field(
        0.5, unit="[rad]", check=positive, reason="must be positive",
        doc="moving trust region: each solve keeps every joint within this of the previous "
        "solution (None: one plain Ipopt solve, which may jump between branches)",
    )  # fmt: skip
    rounds: int = field(50, check=positive, reason="must be positive",
                        doc="trust-region solves at most")  # fmt: skip
    continuity_tolerance: float = field(
        CONTINUITY_TOLERANCE, unit="[m] and [rad]", check=positive, reason="must be positive",
        doc="success needs the tracking between the nodes within this",
    )  # fmt: skip
    tol: float = field(1e-10, check=positive, reason="must be positive", doc="Ipopt tol")
    max_iter: int = field(500, check=positive, reason="must be positive", doc="Ipopt max_iter")


class NlpPlanner(Planner):
    """One local NLP solve from the start motion (``settings.start``, or ``start`` given here:
    a :class:`~ikopt.evaluation.JointTrajectory` over the task's duration; with free timing
    and a free duration a timed start, one carrying ``path_parameter``, may span its own).

    Studies may pass ``cost`` (replaces the problem's objective) and ``extra`` costs whose
    integrals are constrained by ``extra_upper`` (in their units, e.g. [J s]), as with
    :class:`~ikopt.planners.ibgkp.IbgkpPlanner`."""

    kind = "nlp"
    settings_class = NlpSettings
    free_timing = True  # solved once more with the timing free, from its fixed-law solution

    def __init__(
        self,
        settings=None,
        seed: int = 0,
        start: JointTrajectory | None = None,
        cost=None,
        extra=(),
        extra_upper=None,
    ):
        super().__init__(settings, seed)
        self.start = start
        self.cost = cost
        self.extra = tuple(extra)
        self.extra_upper = None if extra_upper is None else list(extra_upper)

    def intervals(self, problem: Problem, start: JointTrajectory | None = None) -> int:
        """The NLP's steps: a timed start's own (:meth:`timed`), else the task's duration over
        ``dt``."""
        if start is not None and self.timed(problem, start):
            return len(start.t) - 1
        return max(2, round(problem.task.duration / self.settings.dt))

    @staticmethod
    def timed(problem: Problem, start: JointTrajectory) -> bool:
        """Whether ``start`` is a timed start on ``problem``: free timing with its redundancy
        free, and the start carries its path parameters."""
        return (problem.timing.free and problem.timing.redundancy != "frozen"
                and start.path_parameter is not None)  # fmt: skip

    def check(self, problem: Problem) -> None:
        s = self.settings
        start = self._start(problem)
        n = self.intervals(problem, start)
        check_count(s, "dt", n + 1, MAX_NLP_NODES, "nodes of the NLP")
        check_count(s, "dt", (n + 1) * problem.robot.nq, MAX_NLP_VARIABLES, "variables of the NLP")

    def _options(self) -> IpoptOptions:
        return IpoptOptions(tol=self.settings.tol, max_iter=self.settings.max_iter)

    def _start(self, problem: Problem) -> JointTrajectory:
        """The start motion, checked against the problem (a bad one fails naming it)."""
        traj = self.start
        if traj is None:
            path = self.settings.start
            if path is None:
                problem.fail("planner.start", None, "the nlp planner needs a start motion")
            if not path.is_file():
                problem.fail("planner.start", str(path), "no such file")
            try:
                traj = read_trajectory(path, problem, use_derivatives=False)
            except IkoptError as exc:
                problem.fail("planner.start", str(path), str(exc))
        q = np.asarray(traj.q)
        if q.ndim != 2 or q.shape[1] != problem.robot.nq or not np.all(np.isfinite(q)):
            problem.fail("planner.start", getattr(q, "shape", None),
                         f"expected finite joint positions (nodes, {problem.robot.nq})")  # fmt: skip
        T = problem.task.duration
        timed = self.timed(problem, traj)
        if timed and np.shape(traj.path_parameter) != (len(traj.t),):
            problem.fail("planner.start", np.shape(traj.path_parameter),
                         f"expected one path parameter per node ({len(traj.t)},)")  # fmt: skip
        own_span = timed and problem.timing.free_duration and traj.t[-1] > 0
        if abs(traj.t[0]) > 1e-9 or (not own_span and abs(traj.t[-1] - T) > 1e-6):
            problem.fail("planner.start", f"[{traj.t[0]:g}, {traj.t[-1]:g}] s",
                         f"the start must span the task's [0, {T:g}] s")  # fmt: skip
        return traj

    def _solve_timed(self, problem: Problem, start: JointTrajectory, timings: dict):
        """The timed NLP on the timed start's grid, solved once from its positions and path
        parameters (interpolated onto the grid's times if its nodes are not there) and, with a
        free duration, its duration t[-1] [s]."""
        t0 = time.perf_counter()
        trans = TimedTranscription(problem, self.intervals(problem, start), cost=self.cost,
                                   extra=self.extra, options=self._options())  # fmt: skip
        timings["build_free_timing"] = time.perf_counter() - t0
        T = float(start.t[-1]) if trans.free_duration else None
        t_start, t_grid = np.asarray(start.t, dtype=float), trans.times(T)
        Q, s = np.asarray(start.q, dtype=float), np.asarray(start.path_parameter, dtype=float)
        if not np.allclose(t_start, t_grid, rtol=0, atol=1e-12):
            cyclic = problem.initial.kind is InitialKind.CYCLIC
            Q, s = interpolate(Q, t_start, t_grid, cyclic), np.interp(t_grid, t_start, s)
        t0 = time.perf_counter()
        outcome = trans.solve(Q, self.extra_upper, timing=s, duration=T)
        timings["free_timing"] = time.perf_counter() - t0
        return trans, outcome, Q

    def _solve_fixed(self, problem: Problem, start: JointTrajectory, timings: dict):
        """The fixed-law NLP on the ``dt`` grid from the start interpolated onto it (the moving
        trust region unless ``trust_radius`` is None): (transcription, outcome, guess, solves)."""
        s: NlpSettings = self.settings
        t0 = time.perf_counter()
        trans = Transcription(problem, self.intervals(problem), cost=self.cost,
                              extra=self.extra, options=self._options())  # fmt: skip
        timings["build"] = time.perf_counter() - t0
        cyclic = problem.initial.kind is InitialKind.CYCLIC
        guess = interpolate(np.asarray(start.q, dtype=float), np.asarray(start.t), trans.t, cyclic)
        t0 = time.perf_counter()
        if s.trust_radius is None:
            outcome, rounds = trans.solve(guess, self.extra_upper), 1
        else:
            outcome, rounds = trans.solve_near(guess, s.trust_radius, s.rounds, self.extra_upper)
        timings["solve"] = time.perf_counter() - t0
        return trans, outcome, guess, rounds

    def plan(self, problem: Problem, progress=None) -> Result:
        s: NlpSettings = self.settings
        timings = {}
        start = self._start(problem)
        cyclic = problem.initial.kind is InitialKind.CYCLIC
        fixed_law_objective = None
        timed = self.timed(problem, start)
        if timed:  # no fixed-law solve: the timed NLP from the start
            trans, outcome, guess = self._solve_timed(problem, start, timings)
            rounds = 1
        else:
            trans, outcome, guess, rounds = self._solve_fixed(problem, start, timings)
        if problem.timing.free and not timed:
            # the timing freed, warm-started from the fixed-law solution
            t0 = time.perf_counter()
            trans = TimedTranscription(problem, trans.intervals, cost=self.cost,
                                       extra=self.extra, options=self._options())  # fmt: skip
            timings["build_free_timing"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            fixed_law_objective = outcome.objective
            if problem.timing.redundancy == "frozen":  # minimum time along its joint path
                start = JointTrajectory.from_positions(trans.t, outcome.Q,
                                                       problem.initial.zero_velocity)  # fmt: skip
                outcome = as_outcome(problem, frozen_solve(problem, start, trans.intervals,
                                                           problem.timing, trans.options))  # fmt: skip
            else:
                outcome = trans.solve(outcome.Q, self.extra_upper)
            rounds += 1
            timings["free_timing"] = time.perf_counter() - t0
        traj = JointTrajectory.from_positions(trans.times(outcome.duration), outcome.Q,
                                              problem.initial.zero_velocity, cyclic)  # fmt: skip
        if outcome.timing is not None:
            traj = dataclasses.replace(traj, path_parameter=outcome.timing)
        ev = evaluate(problem, traj)
        tol = s.continuity_tolerance
        status = outcome_status(outcome, ev.continuity.ok(tol))
        message = f"objective {outcome.objective:.6g} ({outcome.status}, {rounds} solves)"
        if status is Status.DISCONTINUOUS:
            message += "; " + ev.continuity.message(tol)
        return self.one_step_result(
            progress, status, traj, ev, message, timings, iterations=outcome.iterations,
            details={
                "ipopt_status": outcome.status,
                "objective": outcome.objective,
                "solves": rounds,
                "trust_radius_rad": s.trust_radius,
                "max_constraint_violation": outcome.violation,
                "start_max_joint_step_rad": float(np.abs(np.diff(guess, axis=0)).max()),
                "start": None if self.start is not None else str(s.start),
                **({} if outcome.timing is None else {"timing": {
                    **trans.describe_timing(outcome.timing, outcome.duration),
                    "fixed_law_objective": fixed_law_objective}}),
            },
        )  # fmt: skip
