"""The energy against cycle-time front: the epsilon-constraint study over the duration T.

For every objective (a :class:`~ikopt.costs.Cost`: the kinetic-energy integral [J s], the
electrical energy [J], ...) and every duration T of a grid from the shortest feasible duration
``T_min`` to ``max_factor * T_min`` [s], two IBGKP plans of the same problem with its task's
duration set to T (:func:`with_duration`): the task's own time law (only the redundancy
optimised) and free timing (:class:`~ikopt.problem.timing.FreeTiming`: the redundancy and where
on the path each node is, T fixed). With T as the constraint (the cycle time given, or bounded:
the least energy at most T is the least energy at T where the front decreases), the two curves
E_fixed(T) and E_free(T) are the front; beside them, for the split of the saving, the energy of
the unoptimised motion (the problem's seed configuration carried along the path by Gauss-Newton
projection, on the task's own law): redundancy saving = E_seed - E_fixed, timing saving =
E_fixed - E_free.

The lower end T_min is the minimum time with the redundancy free (:func:`plan_minimum_time`,
:func:`ikopt.minimum_time` from an IBGKP plan), or the smallest duration of a bisection over T
at which IBGKP's free-timing plan (the first objective) converges within the limits
(:func:`bisect_minimum`: an upper bound of the minimum time, a free-timing plan that IBGKP does
not find counting as infeasible), or given (``minimum_duration``); the study's output says
which.

Every plan is one task of an :mod:`ikopt.execution` executor; each record (plain numbers: the
objectives' integrals, the evaluation's worst limit excess and tracking error, the timing) is
stored as it arrives, and ``resume`` keeps the finished ones (the bisection's steps too).
Every number comes from Pinocchio's evaluation (:func:`ikopt.evaluation.evaluate`) of the
planner's result.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ikopt.errors import ProblemError
from ikopt.execution import Executor, RecordStore, fingerprint, local_executor, run_tasks
from ikopt.problem.problem import Problem
from ikopt.problem.timing import FixedTiming, FreeTiming

log = logging.getLogger(__name__)

#: The limits (in each limit's unit) and the tracking [m], [rad] a point must keep to count.
FEASIBILITY_TOLERANCE = 1e-6
TIMINGS = ("fixed", "free")
#: The statuses of a converged plan (discontinuous: converged, a jump between two nodes).
CONVERGED = ("success", "discontinuous")


def with_duration(problem: Problem, duration: float) -> Problem:
    """``problem`` with its task's duration set to ``duration`` [s]: the smooth profile of a
    line or circle (and of the orientation that follows it) over the new T, the path
    unchanged. Waypoint paths carry their own times and are refused."""
    from ikopt.task.orientation import SlerpOrientation
    from ikopt.task.profile import SmoothProfile
    from ikopt.task.trajectory import Circle, Line

    task = problem.task
    traj = task.trajectory
    if not isinstance(traj, Line | Circle) or not isinstance(traj.profile, SmoothProfile):
        raise ProblemError(problem.where, "task", type(traj).__name__,
                           "a duration study needs a line or circle on the smooth profile")  # fmt: skip
    profile = SmoothProfile(traj.profile.length, float(duration))
    changes: dict[str, Any] = {"trajectory": dataclasses.replace(traj, profile=profile)}
    orientation = getattr(task, "orientation", None)
    if isinstance(orientation, SlerpOrientation):
        changes["orientation"] = dataclasses.replace(
            orientation, profile=SmoothProfile(orientation.profile.length, float(duration))
        )
    return dataclasses.replace(problem, task=dataclasses.replace(task, **changes))


def with_cost(problem: Problem, cost) -> Problem:
    """``problem`` minimising ``cost`` alone (its evaluation's objective is then that cost)."""
    return dataclasses.replace(problem, costs=((1.0, cost),))


@dataclass(frozen=True)
class FrontContext:
    """What every task of the study needs: the problem, the objectives, IBGKP's settings, the
    seed and the free timing's options."""

    problem: Problem
    objectives: tuple
    settings: Any
    seed: int = 0
    timing: FreeTiming = FreeTiming()
    tolerance: float = FEASIBILITY_TOLERANCE


def plan_point(context: FrontContext, item: tuple) -> dict:
    """The task of one point, ``(objective index, "fixed" | "free", T [s])``: the IBGKP plan and
    its evaluation, as a record of plain numbers."""
    from ikopt.planners.ibgkp import IbgkpPlanner

    index, kind, duration = item
    cost = context.objectives[index]
    timing = context.timing if kind == "free" else FixedTiming()
    problem = dataclasses.replace(with_cost(with_duration(context.problem, duration), cost),
                                  timing=timing)  # fmt: skip
    settings = dataclasses.replace(context.settings, processes=1)
    t0 = time.perf_counter()
    result = IbgkpPlanner(settings, seed=context.seed).solve(problem)
    wall = time.perf_counter() - t0
    ev = result.evaluation
    summary = ev.summary()
    record = {
        "objective": cost.name,
        "timing": kind,
        "duration_s": float(duration),
        "status": result.status.value,
        "success": bool(result.success),
        "values": {c.name: float(ev.integral(c)) for c in context.objectives},
        "max_limit_violation": float(summary["max_limit_violation"]),
        "max_tracking": float(ev.tracking_error.max()),
        "continuity": summary.get("continuity"),
        "wall_s": wall,
    }
    if kind == "free":
        timing_details = result.details.get("timing", {})
        record["fixed_law_objective"] = timing_details.get("fixed_law_objective")
        record["timing_details"] = {k: timing_details.get(k) for k in
                                    ("t_s", "s", "rate", "parameter_unit", "path_length")}  # fmt: skip
    # converged: the solver's verdict; continuity between the nodes is reported beside it
    # (a free timing's abrupt stop in the last step is flagged there, not a limit)
    record["converged"] = record["status"] in CONVERGED
    record["continuous"] = record["status"] != "discontinuous"
    record["feasible"] = bool(
        record["converged"]
        and record["max_limit_violation"] <= context.tolerance
        and record["max_tracking"] <= context.tolerance
    )
    return record


def seed_motion(context: FrontContext, duration: float, intervals: int) -> dict:
    """The unoptimised motion at ``duration`` [s]: the problem's seed configuration carried
    along the path on the task's own law (Gauss-Newton projection at each of ``intervals`` + 1
    nodes), its objectives' integrals and worst limit excess (the evaluation's)."""
    from ikopt.evaluation import JointTrajectory, evaluate
    from ikopt.task.projection import project

    problem = with_duration(context.problem, duration)
    t = np.linspace(0.0, duration, intervals + 1)
    x_ref = problem.task.reference(t).value
    Q, q = [], problem.seed_configuration
    for x in x_ref:
        q, _ = project(problem.robot, problem.task, q, x)
        Q.append(q)
    traj = JointTrajectory.from_positions(t, np.array(Q), problem.initial.zero_velocity)
    ev = evaluate(problem, traj)
    return {
        "duration_s": float(duration),
        "values": {c.name: float(ev.integral(c)) for c in context.objectives},
        "max_limit_violation": float(max(ev.violations.values(), default=0.0)),
        "max_tracking": float(ev.tracking_error.max()),
    }


def bisect_minimum(
    context: FrontContext,
    low: float,
    high: float,
    steps: int,
    executor: Executor,
    store: RecordStore | None = None,
) -> tuple[float, list[dict]]:
    """The smallest feasible duration found by ``steps`` bisections of [``low``, ``high``] [s]
    (free timing, the first objective); ``high`` must be feasible. Returns T_min (the smallest
    feasible duration tried) and every step's record (key ``minimum_NN``, stored)."""
    records = []
    key = "minimum_00"
    rec = run_tasks(executor, plan_point, context, {key: (0, "free", high)}, store).values[key]
    records.append(rec)
    if not rec["feasible"]:
        raise ProblemError(context.problem.where, "durations.search", [low, high],
                           f"the free-timing plan at {high:g} s is not feasible "
                           f"({rec['status']}): give a longer upper end")  # fmt: skip
    for k in range(1, steps + 1):
        mid = 0.5 * (low + high)
        key = f"minimum_{k:02d}"
        rec = run_tasks(executor, plan_point, context, {key: (0, "free", mid)}, store).values[key]
        records.append(rec)
        if rec["feasible"]:
            high = mid
        else:
            low = mid
    return high, records


def plan_minimum_time(context: FrontContext, item: tuple) -> dict:
    """The task of the minimum time, ``(T_start [s],)``: IBGKP's plan of the first objective on
    the task's own law at T_start, then :func:`ikopt.minimum_time` with the redundancy free
    from it, on the final level's intervals; a record of plain numbers."""
    from ikopt.planners.ibgkp import IbgkpPlanner
    from ikopt.planners.minimum_time import minimum_time

    (start_duration,) = item
    problem = with_cost(with_duration(context.problem, start_duration), context.objectives[0])
    settings = dataclasses.replace(context.settings, processes=1)
    start = IbgkpPlanner(settings, seed=context.seed).solve(problem)
    intervals = settings.level_intervals(start_duration)[-1]
    mt = minimum_time(problem, start.trajectory, "free", intervals=intervals)
    excess = float(max(mt.evaluation.violations.values(), default=0.0))
    tracking = float(mt.evaluation.tracking_error.max())
    return {
        "duration_s": float(mt.duration), "status": str(mt.status),
        "start_duration_s": float(start_duration), "start_status": start.status.value,
        "intervals": int(intervals), "max_limit_violation": excess, "max_tracking": tracking,
        "feasible": bool(mt.converged and excess <= context.tolerance
                         and tracking <= context.tolerance),
    }  # fmt: skip


@dataclass
class TimingFront:
    """The study's outcome: T_min [s] and how it was found, the durations [s], every point's
    record by key (``OBJECTIVE_TIMING_NNN``), the unoptimised motion's per duration, the
    bisection's steps."""

    minimum_duration: float
    minimum_source: str
    durations: list[float]
    points: dict[str, dict]
    seed_motions: list[dict]
    search: list[dict] = field(default_factory=list)
    timings: dict = field(default_factory=dict)

    def curve(self, objective: str, timing: str) -> list[dict]:
        """The points of one curve, in order of T."""
        return [p for p in self.points.values()
                if p["objective"] == objective and p["timing"] == timing]  # fmt: skip

    def table_rows(self, objectives: tuple) -> list[dict]:
        """Per objective and duration: E_seed, E_fixed, E_free, the savings split, feasibility."""
        rows = []
        for i, c in enumerate(objectives):
            for k, T in enumerate(self.durations):
                fixed = self.points[point_key(c.name, "fixed", k)]
                free = self.points[point_key(c.name, "free", k)]
                seed = self.seed_motions[k]["values"][c.name]
                e_fixed = fixed["values"][c.name] if fixed["feasible"] else None
                e_free = free["values"][c.name] if free["feasible"] else None
                rows.append({
                    "objective": c.name, "index": i, "duration_s": T, "seed": seed,
                    "fixed": e_fixed, "free": e_free,
                    "redundancy_saving": None if e_fixed is None else seed - e_fixed,
                    "timing_saving": None if e_fixed is None or e_free is None
                    else e_fixed - e_free,
                    "worst_violation": max(fixed["max_limit_violation"],
                                           free["max_limit_violation"]),
                    "fixed_status": fixed["status"], "free_status": free["status"],
                    "free_continuous": free["continuous"],
                })  # fmt: skip
        return rows


def point_key(objective: str, timing: str, k: int) -> str:
    return f"{objective}_{timing}_{k:03d}"


def duration_grid(minimum: float, max_factor: float, points: int) -> list[float]:
    """``points`` equally spaced durations from ``minimum`` to ``max_factor * minimum`` [s]."""
    return [float(v) for v in np.linspace(minimum, max_factor * minimum, points)]


def timing_front(
    context: FrontContext,
    points: int,
    max_factor: float,
    minimum_duration: float | None = None,
    search: tuple[float, float] | None = None,
    bisections: int = 5,
    minimum_time_from: float | None = None,
    seed_intervals: int = 40,
    processes: int = 1,
    executor: Executor | None = None,
    store: RecordStore | None = None,
    progress=None,
) -> TimingFront:
    """Trace the front (module docstring): T_min given, bisected in ``search`` [s] or the
    minimum time (free redundancy) from a plan at ``minimum_time_from`` [s]
    (:func:`plan_minimum_time`), then ``points`` durations up to ``max_factor`` T_min, every
    objective with both timings."""
    if points < 2:
        raise ValueError(f"points = {points}: at least 2 durations")
    own = executor is None
    executor = executor or local_executor(processes)
    t0 = time.perf_counter()
    try:
        if minimum_duration is not None:
            T_min, source, steps = float(minimum_duration), "given", []
        elif minimum_time_from is not None:
            key = "minimum_time"
            rec = run_tasks(executor, plan_minimum_time, context, {key: (minimum_time_from,)},
                            store).values[key]  # fmt: skip
            if not rec["feasible"]:
                raise ProblemError(context.problem.where, "durations.minimum_time_from",
                                   minimum_time_from, f"the minimum time from a plan at "
                                   f"{minimum_time_from:g} s is not feasible ({rec['status']})")  # fmt: skip
            T_min, steps = rec["duration_s"], [rec]
            source = (f"minimum time with the redundancy free (ikopt.minimum_time, "
                      f"{rec['intervals']} intervals) from IBGKP's {context.objectives[0].name} "
                      f"plan at {minimum_time_from:g} s")  # fmt: skip
        else:
            if search is None:
                raise ValueError("give minimum_duration or a search interval")
            T_min, steps = bisect_minimum(context, search[0], search[1], bisections, executor,
                                          store)  # fmt: skip
            source = (f"smallest feasible duration of {bisections} bisections of "
                      f"[{search[0]:g}, {search[1]:g}] s (free timing, {context.objectives[0].name})")  # fmt: skip
        durations = duration_grid(T_min, max_factor, points)
        items = {}
        for k, T in enumerate(durations):
            for i, c in enumerate(context.objectives):
                for kind in ("free", "fixed"):  # the free plan first: fixed reuses its builds
                    items[point_key(c.name, kind, k)] = (i, kind, T)
        ran = run_tasks(executor, plan_point, context, items, store, progress)
    finally:
        if own:
            executor.close()
    seeds = [seed_motion(context, T, seed_intervals) for T in durations]
    return TimingFront(
        minimum_duration=T_min, minimum_source=source, durations=durations,
        points=ran.values, seed_motions=seeds, search=steps,
        timings={"wall_s": time.perf_counter() - t0, "executor": executor.describe(),
                 **ran.counts()},
    )  # fmt: skip


def study_fingerprint(context: FrontContext, **options) -> str:
    """What the study's records depend on: the problem (but its cost and file), the objectives,
    IBGKP's settings, the seed, the free timing and the grid's options."""
    problem = context.problem.describe()
    problem.pop("cost", None)
    problem.pop("source", None)
    return fingerprint({"problem": problem, "objectives": [c.describe() for c in context.objectives],
                        "settings": context.settings, "seed": context.seed,
                        "timing": context.timing.describe(), "options": options})  # fmt: skip


def open_store(out_dir, context: FrontContext, keys, resume: bool, overwrite: bool = False,
               **options) -> RecordStore:  # fmt: skip
    """The study's record store in ``out_dir/tasks`` (kept and checked with ``resume``)."""
    return RecordStore.open(out_dir, "timing_front", study_fingerprint(context, **options), keys,
                            resume, overwrite)  # fmt: skip


def expected_keys(objectives, points: int, bisections: int | None,
                  minimum_time: bool = False) -> list[str]:  # fmt: skip
    """Every record key the study may write."""
    keys = [point_key(c.name, kind, k) for k in range(points) for c in objectives
            for kind in ("free", "fixed")]  # fmt: skip
    if bisections is not None:
        keys += [f"minimum_{k:02d}" for k in range(bisections + 1)]
    if minimum_time:
        keys.append("minimum_time")
    return keys


def front_figure(front: TimingFront, objectives, units, title: str = ""):
    """One figure, a panel per objective: the energy against T [s] with the task's own law
    (redundancy only) and with free timing, the unoptimised motion dashed; infeasible points
    left out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(objectives), figsize=(6 * len(objectives), 4.5))
    axes = np.atleast_1d(axes)
    T = np.array(front.durations)
    for ax, c, unit in zip(axes, objectives, units, strict=True):
        seed = np.array([m["values"][c.name] for m in front.seed_motions])
        ax.plot(T, seed, "--", color="gray", label="seed carried along the path (no optimisation)")
        for kind, style, label in (("fixed", "-o", "task's own time law (redundancy only)"),
                                   ("free", "-s", "free timing (redundancy and timing)")):  # fmt: skip
            pts = [p for p in front.curve(c.name, kind) if p["feasible"]]
            ax.plot([p["duration_s"] for p in pts], [p["values"][c.name] for p in pts], style,
                    ms=4, label=label)  # fmt: skip
        ax.axvline(front.minimum_duration, color="k", lw=0.8, ls=":",
                   label=f"T_min = {front.minimum_duration:.4g} s")  # fmt: skip
        ax.set_xlabel("cycle time T [s]")
        ax.set_ylabel(f"{c.name} [{unit}]")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.suptitle(title or "energy against cycle time")
    fig.tight_layout()
    return fig
