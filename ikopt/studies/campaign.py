"""The chapter 6 campaign (thesis §6.3): every local method on every problem of a set, the
thesis's tables (mean kinetic-energy integral per subset over the non-singular trajectories,
change against the baseline method, share of singular trajectories), and, beyond the thesis,
each method's gap to the global optimum (IBGKP with the same fixed initial configuration) on
every task, and whether the task is feasible under the singularity rule at all: IBGKP from the
same start with the rule's quantity, the per-joint power |tau_i qd_i| [W] (the engine's
:class:`~ikopt.local.engine.RuleKind` ``power``, torques with friction when the problem uses
it), bounded by the rule's limit as a constraint (:class:`~ikopt.constraints.JointPowerLimit`).
A singular trajectory on an infeasible task cannot count against a method.

Each method runs the whole set as one batch of the local planner (one task); each global solve
and each feasibility solve is one task, seeded from its key. The tasks run on an :mod:`ikopt.execution` executor (local
processes, in-process or Dask), each finished task stored in the output folder as it arrives. Pooled changes (Table 6-5) follow the thesis's printed numbers: the ratio
of the summed subset means, not the mean of the percentages.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field

import numpy as np

from ikopt.execution import (
    Executor,
    RecordStore,
    fingerprint,
    local_executor,
    run_tasks,
    task_seed,
)
from ikopt.planners.local import LocalPlanner
from ikopt.task.trajectory import Circle, Line


@dataclass
class Record:
    """One method on one problem."""

    problem: str
    shape: str  # rectilinear | circular
    size: float  # line length or circle diameter [m]
    method: str
    kinetic_energy_integral: float  # [J s] over the completed nodes
    singular: bool
    rule: str | None
    rule_time: float | None
    max_tracking_error: float  # [m]
    global_objective: float | None = None  # the global reference [J s] (best_known)
    update_median_s: float | None = None
    first_prediction_median_s: float | None = None  # pmke_global's multi-start at t = 0 [s]
    feasible: bool | None = None  # IBGKP keeps the power rule as a constraint (None: unchecked)

    @property
    def gap(self) -> float | None:
        if self.global_objective is None or self.singular:
            return None
        return self.kinetic_energy_integral / self.global_objective - 1.0


@dataclass
class CampaignResult:
    records: list[Record]
    methods: list[str]
    baseline: str
    global_records: dict[str, dict] = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    feasibility_records: dict[str, dict] = field(default_factory=dict)


def describe(problem) -> tuple[str, float]:
    task = problem.task.trajectory
    if isinstance(task, Circle):
        return "circular", round(2 * task.radius, 4)
    if isinstance(task, Line):
        return "rectilinear", round(task.length, 4)
    return type(task).__name__, round(task.length, 4)


def run_method(problems, label: str, settings) -> list[Record]:
    """One local method on every problem, as one batch of the local planner."""
    results = LocalPlanner(settings).solve_batch(list(problems))
    updates = results[0].details["prediction_updates"] if results else None
    median = None if updates is None else updates["median_s"]
    first = None if updates is None or not updates.get("first_s") else updates["first_s"]
    records = []
    for p, res in zip(problems, results):
        shape, size = describe(p)
        d = res.details
        records.append(
            Record(
                problem=p.name, shape=shape, size=size, method=label,
                kinetic_energy_integral=d["kinetic_energy_integral_Js"],
                singular=d["singular"],
                rule=None if d["rule"] is None else d["rule"]["kind"],
                rule_time=None if d["rule"] is None else d["rule"]["time_s"],
                max_tracking_error=d["max_tracking_error_m"],
                update_median_s=median,
                first_prediction_median_s=None if first is None else float(np.median(first)),
            )
        )  # fmt: skip
    return records


@dataclass(frozen=True)
class CampaignJob:
    """What every campaign task shares: the problems, the local methods (label -> settings),
    the IBGKP settings of the global comparison (one process each), the campaign's seed and
    the feasibility check's per-joint power limit [W] (None: no check)."""

    problems: tuple
    methods: dict
    global_settings: object
    seed: int
    power_limit: float | None = None


@dataclass(frozen=True)
class CampaignTask:
    """One task: ``kind`` "local" (every problem with the method ``label``, one batch of the
    local planner), "global" (IBGKP on problem ``index``, seeded ``seed``) or "feasibility"
    (the same with the power rule as a constraint)."""

    kind: str
    label: str = ""
    index: int = -1
    seed: int = 0


def run_campaign_task(job: CampaignJob, task: CampaignTask):
    """The task: a local method's records, or one global solve's summary (pure function)."""
    if task.kind == "local":
        return run_method(job.problems, task.label, job.methods[task.label])
    if task.kind == "feasibility":
        return solve_feasibility(
            job.problems[task.index], job.global_settings, task.seed, job.power_limit
        )
    return solve_global(job.problems[task.index], job.global_settings, task.seed)


def solve_global(problem, settings, seed: int) -> dict:
    """IBGKP on one problem: the best optimum's kinetic-energy integral [J s], status, largest
    constraint violation and time [s]."""
    return _global_summary(_ibgkp(problem, settings, seed), seed)


def _ibgkp(problem, settings, seed: int):
    from ikopt.planners.ibgkp import IbgkpPlanner

    return IbgkpPlanner(settings, seed=seed).solve(problem)


def _global_summary(res, seed: int) -> dict:
    """The summary of an IBGKP result that :func:`solve_global` returns."""
    best = res.details["optima"][0]
    return {
        "objective": float(res.evaluation.kinetic_energy_integral),
        "status": res.status.value,
        "violation": float(best["max_constraint_violation"]),
        "time_s": float(res.timings.get("total", 0.0)),
        "seed": int(seed),
    }


def power_limited(problem, limit: float):
    """The problem with the singularity rule as a constraint: |tau_i qd_i| <= ``limit`` [W] at
    every node and joint, torques with viscous friction when the problem uses it (as the
    local planner's engine computes them)."""
    from ikopt.constraints import JointPowerLimit

    rule = JointPowerLimit(np.full(problem.robot.nv, float(limit)), problem.uses_friction)
    return dataclasses.replace(problem, constraints=(*problem.constraints, rule))


def solve_feasibility(problem, settings, seed: int, limit: float) -> dict:
    """IBGKP on the power-limited problem (:func:`power_limited`): ``feasible`` when its best
    optimum converged with every constraint kept (violation <= 1e-6, IBGKP's success), its
    kinetic-energy integral [J s], largest joint power [W] on its grid, status and time [s]."""
    from ikopt.planners.base import Status

    res = _ibgkp(power_limited(problem, limit), settings, seed)
    summary = _global_summary(res, seed)
    return {
        "feasible": res.status is Status.SUCCESS,
        "objective": summary.pop("objective"),
        "max_power_W": float(np.max(np.abs(res.evaluation.power))),
        "power_limit_W": float(limit),
        **summary,
    }


def best_known(solved: dict, feasible: dict | None) -> float:
    """The global reference [J s]: the unconstrained IBGKP optimum's kinetic-energy integral,
    or the power-limited solve's when that converged lower (a trajectory that keeps the rule is
    one of the unconstrained problem too; IBGKP from one seed can miss the best basin, seen on
    2 of the 60 chapter 6 tasks: REPRODUCTION.md)."""
    best = solved["objective"]
    if feasible is not None and feasible["feasible"]:
        best = min(best, feasible["objective"])
    return best


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=+-]", "_", name)


def plan_tasks(cfg) -> dict[str, CampaignTask]:
    """Every task by key: one per local method, then, when the config has a global
    comparison, one global solve per problem and, with a feasibility check, one feasibility
    solve per problem (each seed derived from its key and the campaign's seed)."""
    tasks = {f"local_{_safe(label)}": CampaignTask("local", label=label) for label in cfg.methods}
    kinds = []
    if cfg.global_settings is not None:
        kinds.append("global")
        if cfg.power_limit is not None:
            kinds.append("feasibility")
    for kind in kinds:
        for i, problem in enumerate(cfg.problems):
            key = f"{kind}_{i:04d}_{_safe(problem.name)}"
            tasks[key] = CampaignTask(kind, index=i, seed=task_seed(cfg.seed, key))
    return tasks


def study_fingerprint(cfg) -> str:
    """What the records depend on: each problem (name, robot, task, initial condition), the
    methods' and the global settings, the seed."""
    problems = [
        (p.name, p.robot.name, p.task.trajectory.describe(), p.initial) for p in cfg.problems
    ]
    return fingerprint({"problems": problems, "methods": cfg.methods,
                        "global": cfg.global_settings, "seed": cfg.seed,
                        "power_limit": cfg.power_limit})  # fmt: skip


def open_store(cfg, resume: bool, overwrite: bool = False) -> RecordStore:
    """The campaign's record store in ``cfg.out_dir/tasks`` (``overwrite``: see
    :meth:`RecordStore.open`)."""
    return RecordStore.open(
        cfg.out_dir, "campaign", study_fingerprint(cfg), plan_tasks(cfg), resume, overwrite
    )


def run_campaign(
    cfg,
    processes: int = 1,
    progress=None,
    executor: Executor | None = None,
    store: RecordStore | None = None,
) -> CampaignResult:
    """Every task of :func:`plan_tasks` on ``executor`` (default: ``processes`` local
    processes), stored in ``store`` as they finish; the tables' records from the stored ones."""
    problems = tuple(cfg.problems)
    names = {p.robot.name for p in problems}
    if len(names) != 1:
        raise ValueError(f"a campaign runs one robot, got {sorted(names)}")
    glob = None
    if cfg.global_settings is not None:
        glob = dataclasses.replace(cfg.global_settings, processes=1)
    job = CampaignJob(problems, dict(cfg.methods), glob, cfg.seed,
                      cfg.power_limit)  # fmt: skip
    tasks = plan_tasks(cfg)
    own = executor is None
    executor = executor or local_executor(processes)
    try:
        ran = run_tasks(executor, run_campaign_task, job, tasks, store, progress)
    finally:
        if own:
            executor.close()
    records: list[Record] = []
    solved: dict[str, dict[str, dict]] = {"global": {}, "feasibility": {}}
    for key, task in tasks.items():
        if task.kind == "local":
            records += ran.values[key]
        else:
            solved[task.kind][problems[task.index].name] = ran.values[key]
    global_records, feasibility = solved["global"], solved["feasibility"]
    for r in records:
        if r.problem in global_records:
            r.global_objective = best_known(global_records[r.problem], feasibility.get(r.problem))
        if r.problem in feasibility:
            r.feasible = feasibility[r.problem]["feasible"]
    timings = {"executor": executor.describe(), **ran.counts()}
    return CampaignResult(records, list(cfg.methods), cfg.baseline, global_records, timings,
                          feasibility)  # fmt: skip


# -- tables ---------------------------------------------------------------------------------
def subset_table(result: CampaignResult, shape: str) -> list[dict]:
    """Per size of ``shape``: each method's mean KE integral over its non-singular trajectories,
    change against the baseline [%] and share singular [%] (Tables 6-3, 6-4)."""
    rows = []
    sizes = sorted({r.size for r in result.records if r.shape == shape})
    for size in sizes:
        row = {"size_m": size}
        base = _mean(result, shape, size, result.baseline)
        for m in result.methods:
            recs = [
                r for r in result.records if r.shape == shape and r.size == size and r.method == m
            ]
            mean = _mean(result, shape, size, m)
            row[m] = {
                "mean": mean,
                "change_pct": None if mean is None or base is None else 100 * (mean / base - 1),
                "singular_pct": 100 * np.mean([r.singular for r in recs]) if recs else None,
                "count": len(recs),
            }
        rows.append(row)
    return rows


def _mean(result, shape, size, method) -> float | None:
    vals = [r.kinetic_energy_integral for r in result.records
            if r.shape == shape and r.size == size and r.method == method and not r.singular]  # fmt: skip
    return float(np.mean(vals)) if vals else None


def pooled_table(result: CampaignResult) -> list[dict]:
    """Table 6-5: per shape, pooled change against the baseline (sum of subset means, over the
    subsets where both have one) and the mean share of singular trajectories."""
    rows = []
    for shape in sorted({r.shape for r in result.records}):
        table = subset_table(result, shape)
        row = {"shape": shape}
        for m in result.methods:
            pairs = [(t[m]["mean"], t[result.baseline]["mean"]) for t in table
                     if t[m]["mean"] is not None and t[result.baseline]["mean"] is not None]  # fmt: skip
            change = (
                100 * (sum(a for a, _ in pairs) / sum(b for _, b in pairs) - 1) if pairs else None
            )
            row[m] = {
                "change_pct": change,
                "singular_pct": float(np.mean([t[m]["singular_pct"] for t in table])),
            }
        rows.append(row)
    return rows


def gap_table(result: CampaignResult, shape: str = "rectilinear") -> list[dict]:
    """Per method and size of ``shape``: mean gap to the global optimum [%] over the
    non-singular trajectories of that size ("all": over every size; "non_singular": how many)."""
    rows = []
    sizes = sorted({r.size for r in result.records if r.shape == shape})
    for m in result.methods:
        row = {"method": m}
        allg = []
        for size in sizes:
            g = [r.gap for r in result.records if r.method == m and r.shape == shape
                 and r.size == size and r.gap is not None]  # fmt: skip
            row[f"{size:g}"] = 100 * float(np.mean(g)) if g else None
            allg += g
        row["all"] = 100 * float(np.mean(allg)) if allg else None
        row["non_singular"] = len(allg)
        rows.append(row)
    return rows


def feasibility_table(result: CampaignResult) -> list[dict]:
    """Per method and shape: the tasks the feasibility check found feasible, and how many of
    those the method's trajectory is singular on (the count that is against the method)."""
    rows = []
    for m in result.methods:
        row = {"method": m}
        for shape in sorted({r.shape for r in result.records}):
            recs = [r for r in result.records if r.method == m and r.shape == shape]
            feasible = [r for r in recs if r.feasible]
            row[shape] = {
                "tasks": len(recs),
                "feasible": len(feasible),
                "singular_feasible": sum(r.singular for r in feasible),
                "singular": sum(r.singular for r in recs),
            }
        rows.append(row)
    return rows
