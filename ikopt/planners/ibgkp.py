"""IBGKP, the interpolation-based global kinematic planner (thesis §4.3; appendix A.1).

1. GKP candidates (:mod:`ikopt.planners.candidates`): start configurations over the whole
   self-motion manifold, random SPD weights, weighted-pseudoinverse trajectories, ranking by the
   first level's objective plus the joint-limit penalty (eq. 4-17). With a fixed end
   configuration (:class:`~ikopt.problem.FinalCondition`) every level holds the last node at
   it (a variable bound), and the multi-start's guesses are bent onto it or have their last
   node set to it (``end_guess``).
2. Multi-start: the best ``n_runs`` candidates are solved on the first (coarse) grid with Ipopt
   and exact derivatives, in parallel processes or on any :mod:`ikopt.execution` executor (a
   Dask cluster). The candidates are drawn here from the planner's seed; each solve is a
   deterministic task (its guess and the shared transcription), so the optima depend neither on
   the executor nor on the number of workers.
3. Clustering: converged solutions are merged into distinct optima when their objectives agree
   within ``cluster_cost_rtol`` and their mean absolute joint difference is below
   ``cluster_joint_tol``, revolute joints compared modulo 2 pi, or when one is the other
   shifted by a constant joint offset that keeps the task (a flat family of optima,
   :func:`same_motion`).
4. Refinement: each distinct optimum is interpolated with cubic splines onto the next grid
   (periodic splines for cyclic problems) and solved again warm-started, level after level,
   down to the final step.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from dataclasses import field as dc_field
from dataclasses import replace as dc_replace
from enum import Enum
from typing import Any

import numpy as np

from ikopt.evaluation import JointTrajectory, continuity, evaluate
from ikopt.execution import Executor, InProcessExecutor, ProcessExecutor
from ikopt.execution.processes import can_fork
from ikopt.local.methods import random_spd
from ikopt.planners.base import Planner, Result, Status
from ikopt.planners.candidates import (
    blend_to_end,
    collision_penalty,
    joint_box,
    limit_penalty,
    project_onto_path,
    select,
    start_configurations,
    weighted_trajectories,
)
from ikopt.planners.minimum_time import as_outcome, frozen_solve
from ikopt.planners.sizes import (
    MAX_NLP_NODES,
    MAX_NLP_VARIABLES,
    MAX_STARTS,
    check_bytes,
    check_count,
    check_grid,
)
from ikopt.problem.problem import InitialKind, Problem
from ikopt.settings import Settings, field, non_negative, positive
from ikopt.transcription.nlp import IpoptOptions, SolveOutcome, Transcription
from ikopt.transcription.spline import interpolate
from ikopt.transcription.timed import TimedTranscription


class EndGuess(Enum):
    """How the first level's guesses reach a fixed end configuration: ``blend`` bends every
    candidate onto it and projects the picked ones back onto the path
    (:func:`~ikopt.planners.candidates.blend_to_end`); ``clip`` leaves the rollouts as they are,
    their last node set to it by the variable bounds (Ipopt pulls the rest); ``both`` (the
    default) gives half the multi-start's runs to each. Measured on two planar lines with 8 end
    configurations spread over the end's manifold, at 48 and at 6 runs (BENCHMARKS.md,
    scripts/bench/bench_end_guess.py): blend needs the fewest Ipopt iterations (9.6-11.2 per
    first-level solve, clip 13.4-29.1, both 11.8-16.7) and finds the lowest optimum on the ends
    near the rollouts' ends, but on 3 to 5 of the 8 ends per series it ends 1.08 to 34 times
    higher; clip found the lowest most often (6 to 8 of the 8) but missed by up to 78 times
    (6 runs, fixed start); both found the lowest on 5 to 7 of the 8, its misses within 1.12 to
    1.80 times: the default for that bounded worst case."""

    BLEND = "blend"
    CLIP = "clip"
    BOTH = "both"


@dataclass(frozen=True)
class IbgkpSettings(Settings):
    first_dt: float = field(0.08, unit="[s]", check=positive, reason="must be positive")
    final_dt: float = field(0.01, unit="[s]", check=positive, reason="must be positive")
    levels: tuple[int, ...] | None = field(
        None, doc="interval counts per level, coarse to fine (overrides first_dt/final_dt)"
    )
    initial_configurations: int = field(66, check=positive, reason="must be positive")
    candidates: int | None = field(
        None, check=positive, reason="must be positive",
        doc="candidate trajectories (default: n_parameters^2 of the first level)",
    )  # fmt: skip
    n_runs: int = field(48, check=positive, reason="must be positive", doc="multi-start size")
    stratified: bool = field(
        True,
        doc="pick the best candidates of every start configuration in turn (else the best overall)",
    )
    k_jl: float = field(0.01, check=non_negative, reason="cannot be negative", doc="eq. 4-17")
    candidate_substeps: int = field(4, check=positive, reason="must be positive")
    processes: int = field(0, check=non_negative, reason="cannot be negative",
                           doc="multi-start processes (0 = all cores)")  # fmt: skip
    max_optima: int = field(8, check=positive, reason="must be positive",
                            doc="distinct optima carried through the refinement")  # fmt: skip
    max_cost_ratio: float = field(
        10.0, check=positive, reason="must be positive",
        doc="first-level optima costlier than this times the best are not refined",
    )  # fmt: skip
    refine_from_first: bool = field(
        True,
        doc="also solve the final level from each optimum's first-level solution and report a "
        "different optimum found so too (the level-to-level chain can drift to a worse optimum "
        "when the cost surface changes with the grid)",
    )
    refine_drifted_only: bool = field(
        True,
        doc="with refine_from_first, re-solve only the optima whose chain has merged into "
        "another optimum's on some level (the drift that re-solve repairs); measured in "
        "BENCHMARKS.md: the re-solves of the others found no new optimum",
    )
    stop_repeated: bool = field(
        False,
        doc="stop, level after level, the chain of an optimum that has reached a better one's "
        "very point (within STOP_TOL): fewer solves, and with refine_from_first that chain's "
        "re-solve from the first level still reaches the final level; measured in "
        "BENCHMARKS.md: the same best optimum on 19 problems, but on the xArm7 one optimum "
        "more, so off by default",
    )
    parallel_refinement: bool = field(
        False,
        doc="solve each refinement level's chains, and the final level's re-solves from the "
        "first level, like the multi-start: on the planner's executor or in `processes` "
        "processes when that pays (the same plan; measured in BENCHMARKS.md)",
    )
    cluster_cost_rtol: float = field(1e-3, check=positive, reason="must be positive")
    cluster_joint_tol: float = field(0.02, unit="[rad]", check=positive, reason="must be positive")
    end_guess: EndGuess = field(
        EndGuess.BOTH, doc="with a fixed end configuration: blend the candidates onto it, clip "
        "their last node to it, or half the runs each (both; EndGuess)",
    )  # fmt: skip
    tol: float = field(1e-10, check=positive, reason="must be positive", doc="Ipopt tol")
    max_iter: int = field(500, check=positive, reason="must be positive", doc="Ipopt max_iter")

    def validate(self) -> None:
        if self.levels is not None:
            if not self.levels or any(n < 2 for n in self.levels):
                self.fail("levels", list(self.levels), "interval counts must be >= 2")
            if list(self.levels) != sorted(self.levels):
                self.fail("levels", list(self.levels), "must go from coarse to fine")
        elif self.first_dt < self.final_dt:
            self.fail("first_dt", self.first_dt, f"below final_dt {self.final_dt}")

    def level_intervals(self, duration: float) -> tuple[int, ...]:
        """Interval counts per level: the final count, halved until the step reaches first_dt."""
        if self.levels is not None:
            return tuple(self.levels)
        final = max(2, round(duration / self.final_dt))
        levels = [final]
        n = final
        coarsest = max(2, math.ceil(duration / self.first_dt - 1e-9))
        while n > coarsest:
            n = math.ceil(n / 2)
            levels.append(n)
        return tuple(reversed(levels))


@dataclass
class Optimum:
    """A distinct optimum followed through the levels; ``coarse`` is its first-level solution
    (times, positions), from which ``refine_from_first`` also solves the final level."""

    outcome: SolveOutcome
    history: list[dict] = dc_field(default_factory=list)
    coarse: tuple[np.ndarray, np.ndarray] | None = None
    drifted: bool = False  # its chain merged into another optimum's on some level
    repeated: bool = False  # its chain reached a better optimum's very point (STOP_TOL)


@dataclass
class _Candidates:
    """The GKP candidates of the first level: the start configurations (S, nq) [rad], the
    candidate count, their trajectories Q (count, nodes, nq) [rad], and ``best``, the indices of
    those the multi-start solves."""

    starts: np.ndarray
    count: int
    Q: np.ndarray
    best: np.ndarray


#: A merged chain whose positions are within this of a better chain's at every node and joint
#: [rad] is the same point (its next solves would repeat that chain's from the same guess):
#: with ``stop_repeated`` it is not solved again (BENCHMARKS.md: stopping every merged chain
#: instead, at the clustering's tolerances, lost an optimum on the Panda position line).
STOP_TOL = 1e-6

#: Below this estimated serial time [s] the multi-start stays in-process: forking a pool costs
#: more than it saves (measured on case 1a: 48 solves of 3 ms each ran faster in one process).
PARALLEL_THRESHOLD = 0.5


def _solve_guess(shared: tuple[Transcription, Any], guess: np.ndarray) -> SolveOutcome:
    """The multi-start's task: one Ipopt solve of the shared transcription from ``guess``."""
    trans, extra_upper = shared
    return trans.solve(guess, extra_upper)


def solve_many(
    trans: Transcription,
    guesses: list[np.ndarray],
    processes: int,
    progress=None,
    extra_upper=None,
    executor: Executor | None = None,
) -> list[SolveOutcome]:
    """Solve from each guess (outcomes in guess order). The first solve is timed here; the rest
    run on ``executor`` when one is given (the transcription sent once to every worker), else,
    when they would take longer than ``PARALLEL_THRESHOLD`` serially, on a
    :class:`~ikopt.execution.ProcessExecutor` of ``processes`` forked workers, else in this
    process. Task keys are the guesses' indices (``guess_000001``, ...)."""
    total = len(guesses)
    if total == 0:
        return []
    out = [trans.solve(guesses[0], extra_upper)]
    if progress is not None:
        progress(1, total)
    rest = {f"guess_{k:06d}": g for k, g in enumerate(guesses[1:], start=1)}
    if executor is None:
        parallel = processes > 1 and out[0].time * len(rest) > PARALLEL_THRESHOLD and can_fork()
        executor = (
            ProcessExecutor(processes, chunksize=max(1, len(rest) // (4 * processes)))
            if parallel
            else InProcessExecutor()
        )
    solved: dict[str, SolveOutcome] = {}
    for key, res in executor.run(_solve_guess, (trans, extra_upper), rest):
        solved[key] = res
        if progress is not None:
            progress(1 + len(solved), total)
    return out + [solved[k] for k in rest]


def cluster(
    outcomes: list[SolveOutcome], cost_rtol: float, joint_tol: float, same=None
) -> list[SolveOutcome]:
    """Distinct optima among converged outcomes, best first: two are one optimum when their
    objectives agree within ``cost_rtol`` and their joint trajectories are within
    ``joint_tol`` [rad] (mean absolute difference), or ``same(Q_a, Q_b)`` says so."""
    ok = sorted((o for o in outcomes if o.converged), key=lambda o: o.objective)
    distinct: list[SolveOutcome] = []
    for o in ok:
        duplicate = any(
            abs(o.objective - d.objective) <= cost_rtol * max(abs(d.objective), 1e-12)
            and (np.mean(np.abs(o.Q - d.Q)) < joint_tol or (same is not None and same(o.Q, d.Q)))
            for d in distinct
        )
        if not duplicate:
            distinct.append(o)
    return distinct


def same_motion(problem: Problem, joint_tol: float):
    """The predicate ``same(Q_a, Q_b)`` of one physical optimum seen twice (for
    :func:`cluster`, after the objectives agreed):

    * revolute joints 2 pi apart are the same joint position (arms with joint ranges beyond
      2 pi, such as the UR5's +-2 pi, reach one motion from several joint-space copies);
    * a flat family: Q_a = Q_b + delta with a constant offset delta, both and the motion halfway,
      Q_b + delta / 2, keeping the task at every node (an equal-cost continuum, e.g. the spin of
      a tool whose free axis is the last joint's: every member is the same motion).
    """
    task, robot = problem.task, problem.robot

    def same(Qa: np.ndarray, Qb: np.ndarray) -> bool:
        d = robot.angle_difference(Qb, Qa)
        if np.mean(np.abs(d)) < joint_tol:
            return True
        delta = d.mean(axis=0)
        if np.mean(np.abs(d - delta)) >= joint_tol:
            return False
        # a continuum: both ends and the motion halfway between them keep the task
        t = np.linspace(0.0, task.duration, len(Qb))
        ref = task.reference(t).value
        return all(
            np.max(task.tracking_norm(task.difference(ref, task.values(robot, X)))) < 1e-6
            for X in (Qa, Qb, Qb + delta / 2)
        )

    return same


def outcome_status(outcome: SolveOutcome, continuous: bool = True) -> Status:
    """The status of one NLP outcome: success when Ipopt converged within the violation
    tolerance and the motion is ``continuous`` between the nodes (else ``discontinuous``)."""
    if outcome.converged and outcome.violation <= 1e-6:
        return Status.SUCCESS if continuous else Status.DISCONTINUOUS
    if "Maximum_Iterations" in outcome.status:
        return Status.MAX_ITERATIONS
    if "Infeasible" in outcome.status or outcome.violation > 1e-6:
        return Status.INFEASIBLE
    return Status.FAILED


class IbgkpPlanner(Planner):
    """The global planner; every distinct optimum is reported in ``details['optima']``.

    Beyond the problem's own objective and constraints, studies may pass ``cost`` (replaces the
    problem's objective), ``extra`` costs whose integrals are constrained by ``extra_upper``
    (the epsilon-constraint method; ``inf`` leaves one free but still reported), and
    ``warm_starts``: trajectories added to the multi-start (interpolated to the first grid).
    ``executor`` (an :class:`~ikopt.execution.Executor`, e.g. a Dask one) runs the multi-start;
    without one it runs in ``settings.processes`` local processes when that pays.
    """

    kind = "ibgkp"
    settings_class = IbgkpSettings
    distributed = True
    free_timing = True  # the final refinement frees it (:meth:`_free_timing`)

    def check(self, problem: Problem) -> None:
        """Refuse grids and candidate sets too large to allocate, naming the setting."""
        s, robot = self.settings, problem.robot
        if s.levels is None:
            check_grid(s, "final_dt", problem.task.duration, minimum=2)
        levels = s.level_intervals(problem.task.duration)
        grid_key = "levels" if s.levels is not None else "final_dt"
        nodes = levels[-1] + 1
        check_count(s, grid_key, nodes, MAX_NLP_NODES, "nodes of the final grid")
        check_count(s, grid_key, nodes * robot.nq, MAX_NLP_VARIABLES, "variables of the final NLP")
        first = levels[0] + 1
        count = s.candidates or (robot.nq * first) ** 2
        # candidate rollouts log q, qd, qdd and tau at the first grid's nodes (float64)
        check_bytes(s, "candidates" if s.candidates else ("levels" if s.levels else "first_dt"),
                    count * first * 4 * robot.nv * 8.0, "the candidate trajectories")  # fmt: skip
        check_count(s, "n_runs", s.n_runs, MAX_STARTS, "multi-start runs")
        check_count(s, "initial_configurations", s.initial_configurations, MAX_STARTS,
                    "start configurations")  # fmt: skip

    def __init__(
        self,
        settings,
        seed: int = 0,
        cost=None,
        extra=(),
        extra_upper=None,
        warm_starts=(),
        executor: Executor | None = None,
    ) -> None:
        super().__init__(settings, seed)
        self.executor = executor
        self.cost = cost
        self.extra = tuple(extra)
        self.extra_upper = None if extra_upper is None else list(extra_upper)
        self.warm_starts = tuple(warm_starts)

    def plan(self, problem: Problem, progress=None) -> Result:
        s: IbgkpSettings = self.settings
        rng = np.random.default_rng(self.seed)
        timings: dict[str, float] = {}  # [s] per step, in the order the steps run
        levels = s.level_intervals(problem.task.duration)
        cyclic = problem.initial.kind is InitialKind.CYCLIC
        self._same = same_motion(problem, s.cluster_joint_tol)  # one optimum seen twice
        t0 = time.perf_counter()
        first = self.level_transcription(problem, levels[0])
        timings["build_level_0"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        candidates = self.gkp_candidates(problem, first, levels[0], rng)
        timings["candidates"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        processes = s.processes or os.cpu_count() or 1
        outcomes = self._multi_start(first, candidates, cyclic, processes, progress)
        timings["level_0"] = time.perf_counter() - t0
        distinct = self._first_level_optima(outcomes)
        optima = [Optimum(o, [self._record(levels[0], o)], (first.t, o.Q)) for o in distinct]
        trans = first
        for li, n in enumerate(levels[1:], start=1):
            t0 = time.perf_counter()
            nxt = self.level_transcription(problem, n)
            timings[f"build_level_{li}"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            last = li == len(levels) - 1
            resolve = s.refine_from_first and li >= 2 and last
            optima = self._refine_level(optima, trans, nxt, n, cyclic, resolve, last)
            timings[f"level_{li}"] = time.perf_counter() - t0
            trans = nxt
        keep = self._final_optima(optima, problem, trans.t)
        if problem.timing.free:  # the timing freed on the final grid, from the fixed-law optima
            t0 = time.perf_counter()
            trans = self._build_timed(problem, levels[-1])
            timings["build_free_timing"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            keep = self._free_timing(trans, keep)
            timings["free_timing"] = time.perf_counter() - t0
        reports, trajectories, evaluations = self._optimum_reports(problem, trans, keep, cyclic)
        timings["total"] = sum(v for k, v in timings.items())
        details = {
            "levels_intervals": list(levels),
            "levels_dt_s": [problem.task.duration / n for n in levels],
            "n_variables_per_level": [problem.robot.nq * (n if cyclic else n + 1) for n in levels],
            "initial_configurations": len(candidates.starts),
            "candidates": int(candidates.count),
            "multi_start_runs": len(candidates.best),
            "multi_start_converged": int(sum(o.converged for o in outcomes)),
            "multi_start_iterations": [int(o.iterations) for o in outcomes],
            "first_level_distinct_optima": len(distinct),
            "first_level_objectives": sorted(float(o.objective) for o in outcomes if o.converged),
            "processes": processes,
            "multi_start_executor": (
                {"kind": "local", "processes": processes}
                if self.executor is None
                else self.executor.describe()
            ),
            "optima": reports,
        }
        head = keep[0].outcome
        status = outcome_status(head, evaluations[0].continuity.ok())
        message = "" if status is not Status.DISCONTINUOUS else (
            "; best " + evaluations[0].continuity.message())
        if head.timing is not None:
            details["timing"] = {**trans.describe_timing(head.timing, head.duration),
                                 "fixed_law_objective": reports[0]["fixed_law_objective"]}  # fmt: skip
        return Result(
            planner=self.kind,
            status=status,
            trajectory=trajectories[0],
            evaluation=evaluations[0],
            iterations=sum(h["iterations"] for h in reports[0]["levels"]),
            message=f"{len(keep)} distinct optima; best objective {head.objective:.6g} "
            f"({head.status}, violation {head.violation:.2g}){message}",
            timings=timings,
            details=details,
            optima=trajectories,
        )

    def level_transcription(self, problem: Problem, intervals: int) -> Transcription:
        """The transcription of one level: ``intervals`` steps over the task's duration, this
        planner's cost and extra integrals, Ipopt at the settings' tol and max_iter."""
        s: IbgkpSettings = self.settings
        options = IpoptOptions(tol=s.tol, max_iter=s.max_iter)
        return Transcription(problem, intervals, cost=self.cost, extra=self.extra, options=options)

    def _build_timed(self, problem: Problem, intervals: int) -> TimedTranscription:
        """The final grid's transcription with the problem's free timing
        (:mod:`ikopt.transcription.timed`), Ipopt as on the levels."""
        s: IbgkpSettings = self.settings
        options = IpoptOptions(tol=s.tol, max_iter=s.max_iter)
        return TimedTranscription(
            problem, intervals, cost=self.cost, extra=self.extra, options=options
        )

    def _free_timing(self, timed: TimedTranscription, keep: list[Optimum]) -> list[Optimum]:
        """Each final optimum solved again with the timing free, warm-started from its
        fixed-law solution (s_k = the task's own law s(t_k)); best first again."""
        problem, frozen = timed.problem, timed.timing.redundancy == "frozen"
        for opt in keep:
            fixed = opt.outcome
            if frozen:  # minimum time along this optimum's joint path (TOPP-RA's problem)
                start = JointTrajectory.from_positions(timed.t, fixed.Q,
                                                       problem.initial.zero_velocity)  # fmt: skip
                opt.outcome = as_outcome(problem, frozen_solve(
                    problem, start, timed.intervals, timed.timing, timed.options))  # fmt: skip
            else:
                opt.outcome = timed.solve(fixed.Q, self.extra_upper)
            opt.history.append({**self._record(timed.intervals, opt.outcome), "timing": "free",
                                "fixed_law_objective": fixed.objective})  # fmt: skip
        keep.sort(key=lambda o: (not o.outcome.converged, o.outcome.objective))
        return keep

    def gkp_candidates(self, problem: Problem, first: Transcription, intervals: int, rng):
        """Step 1, GKP candidates: start configurations (the fixed one, or spread over the
        self-motion manifold), random SPD weights, weighted-pseudoinverse trajectories on the
        first grid (``intervals`` steps) [rad], scored and the multi-start's picked. With a
        fixed end configuration, per :meth:`_end_guesses`: blended, every candidate is bent onto
        it before it is scored and the picked ones are projected back onto the path (projecting
        every candidate would cost a Gauss-Newton solve per candidate and node; the score needs
        no tracking); clipped, they are scored and picked as they are."""
        s: IbgkpSettings = self.settings
        if problem.initial.kind is InitialKind.FIXED:
            starts = problem.initial.configuration[None]
        else:
            starts = start_configurations(problem, s.initial_configurations, rng)
        count = s.candidates or first.n_positions**2
        weights = random_spd(count, problem.robot.nv, rng)
        order = rng.permutation(count) % len(starts)
        Qc = weighted_trajectories(problem, starts[order], weights, intervals, s.candidate_substeps)
        Qs, picks = [], []
        for guess, runs in self._end_guesses(problem):
            Q = blend_to_end(problem, Qc) if guess is EndGuess.BLEND else Qc
            best = select(self._scores(problem, first, Q), order, runs, s.stratified)
            if guess is EndGuess.BLEND:
                Q[best] = project_onto_path(problem, Q[best], first.t)
            picks.append(best + count * len(Qs))
            Qs.append(Q)
        Q, best = (Qs[0], picks[0]) if len(Qs) == 1 else (np.concatenate(Qs), np.concatenate(picks))
        return _Candidates(starts=starts, count=count, Q=Q, best=best)

    def _end_guesses(self, problem: Problem) -> list[tuple[EndGuess, int]]:
        """(how the guesses reach the end, how many multi-start runs) pairs: all ``n_runs``
        candidates as they are for a free end; with a fixed end per ``end_guess``, ``both``
        giving the blended ones ceil(n_runs / 2) runs and the clipped ones the rest."""
        s: IbgkpSettings = self.settings
        if not problem.fixed_end or s.end_guess is EndGuess.CLIP:
            return [(EndGuess.CLIP, s.n_runs)]
        if s.end_guess is EndGuess.BLEND:
            return [(EndGuess.BLEND, s.n_runs)]
        half = (s.n_runs + 1) // 2
        return [(EndGuess.BLEND, half), (EndGuess.CLIP, s.n_runs - half)]

    def _scores(self, problem: Problem, first: Transcription, Qc: np.ndarray) -> np.ndarray:
        """Candidate scores: the first level's objective, plus 10 median |objective| per unit of
        relative excess over the integral bounds (``extra_upper``), plus the joint-limit penalty
        (eq. 4-17), plus the collision penalty (:func:`~ikopt.planners.candidates.collision_penalty`);
        inf for non-finite candidates."""
        count = len(Qc)
        finite = np.all(np.isfinite(Qc), axis=(1, 2))
        scores = np.full(count, np.inf)
        # every candidate in one call (one compiled loop per candidate count), the finite kept
        obj, extra_vals = (v[finite] for v in first.objectives(Qc))
        scores[finite] = obj
        if self.extra_upper is not None and len(obj):
            # rank candidates that break an integral bound behind those that keep it
            bound = np.asarray(self.extra_upper, dtype=float)
            excess = np.maximum(extra_vals - bound, 0.0) / np.maximum(np.abs(bound), 1e-12)
            excess = np.where(np.isfinite(bound), excess, 0.0).sum(axis=1)
            scores[finite] += 10.0 * np.median(np.abs(obj)) * excess
        if problem.position_bounds() is not None:
            lo, hi = joint_box(problem)
            scores = scores + limit_penalty(Qc[:, : first.free_nodes], lo, hi, self.settings.k_jl)
        if len(obj):
            scores = scores + collision_penalty(problem, Qc, 10.0 * float(np.median(np.abs(obj))))
        return np.where(np.isfinite(scores), scores, np.inf)

    def _multi_start(self, first, candidates: _Candidates, cyclic: bool, processes, progress):
        """Step 2, multi-start: Ipopt on the first level from the picked candidates and the
        warm starts (interpolated to the first grid), on the planner's executor or in
        ``processes`` processes."""
        guesses = [candidates.Q[i] for i in candidates.best]
        guesses += [interpolate(w.q, w.t, first.t, cyclic) for w in self.warm_starts]
        self.multi_start_guesses = guesses  # kept for benchmarks and inspection, not serialised
        return solve_many(first, guesses, processes, progress, self.extra_upper, self.executor)

    def _first_level_optima(self, outcomes: list[SolveOutcome]) -> list[SolveOutcome]:
        """Step 3, clustering: the first level's distinct optima, best first, at most
        ``max_optima`` and none costlier than ``max_cost_ratio`` times the best; without any
        converged solve, the least-violating one."""
        s: IbgkpSettings = self.settings
        distinct = cluster(outcomes, s.cluster_cost_rtol, s.cluster_joint_tol, self._same)
        if distinct:
            cap = s.max_cost_ratio * abs(distinct[0].objective)
            distinct = [d for d in distinct if d.objective <= cap][: s.max_optima]
        if not distinct:  # nothing converged: carry the least-violating point on
            distinct = [min(outcomes, key=lambda o: (o.violation, o.objective))]
        return distinct

    def _refine_level(
        self, optima, trans, nxt, n: int, cyclic: bool, resolve: bool, last: bool = True
    ):
        """Step 4, refinement onto the next level (``n`` intervals): each optimum interpolated
        from ``trans``'s grid onto ``nxt``'s and solved warm-started; with ``resolve`` (the
        final level), also solved from its first-level solution, new optima kept. With
        ``stop_repeated``, a chain that reached a better one's very point on an earlier level
        (``repeated``) is not solved again (its solves would repeat that one's); on the
        ``last`` level it is dropped, its re-solve from the first level (``resolve``) kept if
        new."""
        s: IbgkpSettings = self.settings
        found = []
        # with stop_repeated, a chain at a better one's very point stops: its outcome stays on
        # the level where it got there, and only its re-solve from the first level goes on
        stopped = [o for o in optima if o.repeated]
        active = [o for o in optima if not o.repeated]
        guesses = [interpolate(opt.outcome.Q, trans.t, nxt.t, cyclic) for opt in active]
        for opt, outcome in zip(active, self._solve_level(nxt, guesses), strict=True):
            opt.outcome = outcome
            opt.history.append(self._record(n, opt.outcome))
        self._mark_drift(active)
        # final level only; with two levels the chain's guess is the coarse one already
        again = [opt for opt in (active + stopped if resolve else ())
                 if opt.drifted or not s.refine_drifted_only]  # fmt: skip
        guesses = [interpolate(opt.coarse[1], opt.coarse[0], nxt.t, cyclic) for opt in again]
        for opt, other in zip(again, self._solve_level(nxt, guesses), strict=True):
            if other.converged:
                chain = opt.history if any(opt is o for o in stopped) else opt.history[:-1]
                found.append(Optimum(other, [*chain, self._record(n, other)], opt.coarse))
        return self._merge_found(active, found) if last else active + stopped

    def _solve_level(self, trans: Transcription, guesses: list[np.ndarray]) -> list[SolveOutcome]:
        """The refinement's solves of one level from ``guesses`` (outcomes in guess order): in
        this process, or with ``parallel_refinement`` as the multi-start's (:func:`solve_many`)."""
        s: IbgkpSettings = self.settings
        if not s.parallel_refinement:
            return [trans.solve(g, self.extra_upper) for g in guesses]
        processes = s.processes or os.cpu_count() or 1
        return solve_many(trans, guesses, processes, None, self.extra_upper, self.executor)

    def _mark_drift(self, optima: list[Optimum]) -> None:
        """Mark the optima whose chain outcome on this level is one optimum with a better
        one's (clustering as on the first level), and as repeated those of them at a kept
        one's very point (within ``STOP_TOL`` at every node and joint). That kept one is
        marked drifted too: it now stands for both chains (followed, the two would take
        turns being the kept one, by their objectives' last digits, and both be re-solved from
        the first level)."""
        s: IbgkpSettings = self.settings
        kept = cluster([o.outcome for o in optima], s.cluster_cost_rtol, s.cluster_joint_tol,
                       self._same)  # fmt: skip
        kept_ids = {id(o) for o in kept}
        owner = {id(o.outcome): o for o in optima}
        for o in optima:
            if o.outcome.converged and id(o.outcome) not in kept_ids:
                o.drifted = True
                same = [k for k in kept if s.stop_repeated
                        and np.max(np.abs(o.outcome.Q - k.Q)) < STOP_TOL]  # fmt: skip
                if same:
                    o.repeated = True
                    owner[id(same[0])].drifted = True

    def _merge_found(self, optima: list[Optimum], found: list[Optimum]) -> list[Optimum]:
        """The optima followed on: those re-solved from the first level (``found``) within the
        cost-ratio cap of this level's best join the chain's, without duplicates, best first;
        unconverged chain optima stay."""
        s: IbgkpSettings = self.settings
        if found:  # the cost-ratio cap against this level's best, as on the first level
            level_best = min(o.outcome.objective for o in optima + found if o.outcome.converged)
            cap = s.max_cost_ratio * abs(level_best)
            found = [o for o in found if o.outcome.objective <= cap]
        if found:  # follow the new optima too, without duplicates, best first
            pool = [o.outcome for o in optima + found]
            kept = cluster(pool, s.cluster_cost_rtol, s.cluster_joint_tol, self._same)
            kept_ids = {id(o) for o in kept}
            unconverged = [o for o in optima if not o.outcome.converged]
            optima = [o for o in optima + found if id(o.outcome) in kept_ids] + unconverged
        return optima

    def _final_optima(self, optima: list[Optimum], problem: Problem, t) -> list[Optimum]:
        """The final level's distinct optima, converged first, then those continuous between
        the nodes (:func:`~ikopt.evaluation.continuity`, on the final grid ``t`` [s]), then by
        objective."""
        s: IbgkpSettings = self.settings
        final = cluster(
            [o.outcome for o in optima], s.cluster_cost_rtol, s.cluster_joint_tol, self._same
        )
        keep = [o for o in optima if any(o.outcome is f for f in final)] or optima
        jumps = {id(o): not continuity(problem, t, o.outcome.Q).ok() for o in keep}
        keep.sort(key=lambda o: (not o.outcome.converged, jumps[id(o)], o.outcome.objective))
        return keep

    def _optimum_reports(self, problem: Problem, trans: Transcription, keep, cyclic: bool):
        """Reporting: per final optimum (best first) its trajectory on the final grid, its
        evaluation, and its report (objective, integrals [J s, N^2 m^2 s], solver status,
        violation, tracking error [m], start configuration [rad], level history)."""
        reports, trajectories, evaluations = [], [], []
        for rank, opt in enumerate(keep):
            traj = JointTrajectory.from_positions(  # a free duration's own node times
                trans.times(opt.outcome.duration), opt.outcome.Q, problem.initial.zero_velocity,
                cyclic,
            )  # fmt: skip
            if opt.outcome.timing is not None:  # free timing: where on the path each node is
                traj = dc_replace(traj, path_parameter=opt.outcome.timing)
            ev = evaluate(problem, traj)
            trajectories.append(traj)
            evaluations.append(ev)
            reports.append(
                {
                    "rank": rank + 1,
                    "objective": opt.outcome.objective,
                    "kinetic_energy_integral_Js": ev.kinetic_energy_integral,
                    "torque_integral_N2m2s": ev.torque_integral,
                    "torque_friction_integral_N2m2s": ev.torque_friction_integral,
                    "status": opt.outcome.status,
                    "continuous": ev.continuity.ok(),
                    "continuity": ev.continuity.summary(),
                    "iterations": opt.outcome.iterations,
                    "max_constraint_violation": opt.outcome.violation,
                    "max_node_tracking_error_m": opt.outcome.tracking_error,  # tracking norm
                    **{
                        f"max_tracking_error_{k}": float(v.max())
                        for k, v in ev.tracking_errors.items()
                    },
                    "extra_values": list(opt.outcome.extra_values),
                    "start_configuration": opt.outcome.Q[0].tolist(),
                    "levels": opt.history,
                    **(
                        {"fixed_law_objective": opt.history[-1]["fixed_law_objective"]}
                        if opt.outcome.timing is not None
                        else {}
                    ),
                    # a free duration's optimised T [s]
                    **(
                        {} if opt.outcome.duration is None else {"duration_s": opt.outcome.duration}
                    ),
                }
            )
        return reports, trajectories, evaluations

    @staticmethod
    def _record(intervals: int, o: SolveOutcome) -> dict:
        return {
            "intervals": intervals,
            "objective": o.objective,
            "status": o.status,
            "iterations": o.iterations,
            "violation": o.violation,
            "time_s": o.time,
        }
