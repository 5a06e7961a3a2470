"""Bi-objective Pareto fronts by the epsilon-constraint method (thesis §4.4.4, eqs. 4-26/4-27)
with the weighted-sum front beside it.

Steps: the two anchors (each objective minimised alone); the intervals each objective spans
between them; ``k`` equally spaced epsilon levels strictly inside each interval; at each level
the one objective is minimised with the other bounded by the level (``<=``, the usual
epsilon-constraint form of the thesis's equality), warm-started from the neighbouring level's
solution. The weighted sum minimises w f1/s1 + (1 - w) f2/s2 (s_i the interval lengths) for
``k`` weights strictly inside (0, 1). Every point is a task of an :mod:`ikopt.execution`
executor (local processes by default): the anchors, then one round per level with that level of
every sweep, each started from its sweep's previous (feasible) point. Each point's record is
stored in the output folder as it arrives; ``--resume`` solves only the missing points (a
level's warm start is read back from the stored record, so the resumed front is the same).

The sweep logic works on any :class:`BiObjective` (solve one objective with an optional bound
on the other, or a weighted sum); :class:`IbgkpBiObjective` is the robot one, every solve an
IBGKP run.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from ikopt.execution import (
    Executor,
    RecordStore,
    fingerprint,
    local_executor,
    run_tasks,
)


class ParetoMethod(Enum):
    EPSILON = "epsilon"
    WEIGHTED = "weighted"
    BOTH = "both"


@dataclass(eq=False)
class Point:
    """One solve: objective values f (2,), which sweep and level produced it, the bound or
    weight used, solver status, feasibility and the largest constraint violation. On a problem
    with free timing, ``timing`` holds the optimised duration ``duration_s`` [s] and the
    ``fixed_law_objective`` (the minimised cost, in its unit, at the fixed-law optimum the
    run's free-timing refinement started from); None otherwise."""

    f: np.ndarray
    sweep: str
    level: int
    parameter: float
    status: str
    feasible: bool
    violation: float
    payload: Any = None
    nondominated: bool = False
    timing: dict | None = None

    def row(self) -> dict:
        timed = {} if self.timing is None else {
            "duration_s": self.timing["duration_s"],
            "fixed_law_objective": self.timing["fixed_law_objective"],
        }  # fmt: skip
        return {
            "f1": float(self.f[0]),
            "f2": float(self.f[1]),
            "sweep": self.sweep,
            "level": self.level,
            "parameter": self.parameter,
            "status": self.status,
            "feasible": self.feasible,
            "max_constraint_violation": self.violation,
            "nondominated": self.nondominated,
            **timed,
        }


class BiObjective(ABC):
    """What the sweeps need from a bi-objective problem."""

    @abstractmethod
    def minimise(self, i: int, bound: float | None = None, warm: Any = None) -> Point:
        """Minimise objective ``i`` (0 or 1), with the other objective <= ``bound`` if given."""

    @abstractmethod
    def minimise_weighted(self, w: float, scales: tuple[float, float], warm: Any = None) -> Point:
        """Minimise w f1 / scales[0] + (1 - w) f2 / scales[1]."""

    def refine(self, i: int, bound: float, warm: Any) -> Point:
        """Re-solve an epsilon level from a known feasible point (default: a full solve)."""
        return self.minimise(i, bound=bound, warm=warm)


@dataclass
class ParetoFront:
    """Every point (anchors first), the non-dominated subset and its hypervolume."""

    anchors: tuple[Point, Point]
    points: list[Point]
    reference: np.ndarray
    hypervolume: float
    levels: dict[str, list[float]] = field(default_factory=dict)
    #: what ran the points and how many were read from an earlier run / computed now
    timings: dict = field(default_factory=dict)

    @property
    def front(self) -> list[Point]:
        return sorted((p for p in self.points if p.nondominated), key=lambda p: p.f[0])


def nondominated(F: np.ndarray) -> np.ndarray:
    """Mask of the rows of F (n, 2) that no other row dominates (<= in both, < in one)."""
    keep = np.ones(len(F), dtype=bool)
    for i in range(len(F)):
        dominated_by = np.all(F[i] >= F, axis=1) & np.any(F[i] > F, axis=1)
        keep[i] = not dominated_by.any()
    return keep


def hypervolume(F: np.ndarray, reference: np.ndarray) -> float:
    """Area dominated by the points F (n, 2) and bounded by ``reference`` (minimisation)."""
    pts = F[np.all(reference > F, axis=1)]
    if len(pts) == 0:
        return 0.0
    pts = pts[nondominated(pts)]
    pts = pts[np.argsort(pts[:, 0])]
    area, prev_f2 = 0.0, reference[1]
    for f1, f2 in pts:
        area += (reference[0] - f1) * (prev_f2 - f2)
        prev_f2 = f2
    return float(area)


def _repair(problem: BiObjective, points: list[Point]) -> None:
    """An epsilon point dominated by another feasible point that also keeps its bound was a
    local optimum: re-solve it from every such point (each a feasible start) and keep the best."""
    for p in points:
        if not p.sweep.startswith("epsilon") or not p.feasible:
            continue
        i = 0 if p.sweep == "epsilon_f2" else 1  # the minimised objective
        starts = [
            o for o in points
            if o is not p and o.feasible and o.f[1 - i] <= p.parameter and o.f[i] < p.f[i] - 1e-12
        ]  # fmt: skip
        for o in sorted(starts, key=lambda o: o.f[i]):
            q = problem.refine(i, p.parameter, o.payload)
            # the start itself keeps the bound: the level's answer is at least that good
            best = q if q.feasible and q.f[i] <= o.f[i] else o
            if best.f[i] < p.f[i]:
                p.f, p.violation, p.payload = best.f.copy(), best.violation, best.payload
                p.timing = _repaired_timing(p, best, q)
                origin = "re-solved" if best is q else "kept"
                p.status = f"{best.status} ({origin} from {o.sweep} level {o.level})"


def _repaired_timing(p: Point, best: Point, q: Point) -> dict | None:
    """The timing entry of a repaired level: the re-solve's own, or (the start kept) the kept
    trajectory's duration with the level's own fixed-law objective (still an upper bound: the
    kept point is lower)."""
    if best is q or best.timing is None or p.timing is None:
        return best.timing
    return {**best.timing, "fixed_law_objective": p.timing["fixed_law_objective"]}


#: The sweeps of each method, by key prefix: (kind, minimised objective or None).
SWEEPS = {"eps_f2": ("epsilon", 0), "eps_f1": ("epsilon", 1), "weighted": ("weighted", None)}


def sweep_names(method: ParetoMethod) -> list[str]:
    """The sweeps ``method`` runs (key prefixes of :data:`SWEEPS`), in the points' order."""
    names = []
    if method in (ParetoMethod.EPSILON, ParetoMethod.BOTH):
        names += ["eps_f2", "eps_f1"]
    if method in (ParetoMethod.WEIGHTED, ParetoMethod.BOTH):
        names.append("weighted")
    return names


def plan_points(k: int, method: ParetoMethod) -> list[str]:
    """Every point's task key: the two anchors, then ``<sweep>_<level>`` (levels 001..k)."""
    return ["anchor_f1", "anchor_f2"] + [
        f"{name}_{level:03d}" for name in sweep_names(method) for level in range(1, k + 1)
    ]


def run_point(problem: BiObjective, item: tuple) -> Point:
    """The task of one point: ``("anchor", i)`` (objective i alone), ``("epsilon", i, level,
    bound, warm)`` (objective i with the other <= bound) or ``("weighted", level, w, scales,
    warm)``; the point is labelled with its sweep, level and bound or weight."""
    kind, *args = item
    if kind == "anchor":
        (i,) = args
        p = problem.minimise(i)
        p.sweep, p.level, p.parameter = f"anchor_f{i + 1}", 0, float("nan")
    elif kind == "epsilon":
        i, level, bound, warm = args
        p = problem.minimise(i, bound=bound, warm=warm)
        p.sweep, p.level, p.parameter = f"epsilon_f{2 - i}", level, float(bound)
    else:
        level, w, scales, warm = args
        p = problem.minimise_weighted(float(w), scales, warm=warm)
        p.sweep, p.level, p.parameter = "weighted", level, float(w)
    return p


class _Rounds:
    """Runs one round of point tasks after the other on ``executor`` (each point stored in
    ``store`` as it arrives), with one progress count over every point and the counts of
    reused and computed points."""

    def __init__(self, executor: Executor, problem, store, progress, total: int) -> None:
        self.executor, self.problem, self.store = executor, problem, store
        self.progress, self.total = progress, total
        self.done = self.reused = self.computed = 0
        self._shown = -1

    def _show(self, done: int) -> None:
        if self.progress is not None and done != self._shown:
            self._shown = done
            self.progress(done, self.total)

    def run(self, items: dict[str, tuple]) -> dict[str, Point]:
        offset = self.done
        ran = run_tasks(self.executor, run_point, self.problem, items, self.store,
                        lambda d, _t: self._show(offset + d))  # fmt: skip
        self.done += len(items)
        self.reused += ran.reused
        self.computed += ran.computed
        return ran.values

    def counts(self) -> dict:
        return {"tasks": self.done, "reused": self.reused, "computed": self.computed}


def pareto_front(
    problem: BiObjective,
    k: int,
    method: ParetoMethod = ParetoMethod.BOTH,
    reference: np.ndarray | None = None,
    processes: int = 1,
    progress=None,
    executor: Executor | None = None,
    store: RecordStore | None = None,
) -> ParetoFront:
    """Trace the front with ``k`` levels per direction (and/or ``k`` weights).

    Every point is one task on ``executor`` (default: ``processes`` local processes): first
    the two anchors, then round r = 1..k solves level r of every sweep at once, each from its
    sweep's last feasible point (the anchor of the minimised objective for the epsilon sweeps,
    the f2 anchor for the weighted one). Each point is written to ``store`` as it arrives, and
    points already in it are read instead of solved (``--resume``); ``progress(done, total)``
    counts every point."""
    if k < 2:
        raise ValueError(f"k = {k}: at least 2 levels per direction are needed")
    names = sweep_names(method)
    own = executor is None
    executor = executor or local_executor(processes)
    rounds = _Rounds(executor, problem, store, progress, 2 + k * len(names))
    try:
        anchors = rounds.run({"anchor_f1": ("anchor", 0), "anchor_f2": ("anchor", 1)})
        a0, a1 = anchors["anchor_f1"], anchors["anchor_f2"]
        # intervals: f2 spans [f2(a1), f2(a0)], f1 spans [f1(a0), f1(a1)]
        frac = np.arange(1, k + 1) / (k + 1)
        lv_f2 = list(a1.f[1] + frac * (a0.f[1] - a1.f[1]))  # bounds on f2 while minimising f1
        lv_f1 = list(a0.f[0] + frac * (a1.f[0] - a0.f[0]))  # bounds on f1 while minimising f2
        scales = (max(a1.f[0] - a0.f[0], 1e-12), max(a0.f[1] - a1.f[1], 1e-12))
        # from the anchor of the minimised objective, loosest bound first
        parameters = {"eps_f2": lv_f2[::-1], "eps_f1": lv_f1[::-1], "weighted": list(frac)}
        warm = {"eps_f2": a0.payload, "eps_f1": a1.payload, "weighted": a1.payload}
        swept: dict[str, list[Point]] = {name: [] for name in names}
        for level in range(1, k + 1):
            items = {}
            for name in names:
                kind, i = SWEEPS[name]
                x = parameters[name][level - 1]
                items[f"{name}_{level:03d}"] = (
                    ("epsilon", i, level, x, warm[name]) if kind == "epsilon"
                    else ("weighted", level, x, scales, warm[name])
                )  # fmt: skip
            for name, p in zip(names, rounds.run(items).values()):
                swept[name].append(p)
                if p.feasible:  # an infeasible level is no warm start
                    warm[name] = p.payload
    finally:
        if own:
            executor.close()
    points = [a0, a1] + [p for name in names for p in swept[name]]
    _repair(problem, points)
    F = np.array([p.f for p in points])
    feasible = np.array([p.feasible for p in points])
    mask = np.zeros(len(points), dtype=bool)
    if feasible.any():
        idx = np.flatnonzero(feasible)
        mask[idx[nondominated(F[idx])]] = True
    for p, m in zip(points, mask):
        p.nondominated = bool(m)
    if reference is None:
        span = np.array(scales)
        reference = np.array([a1.f[0], a0.f[1]]) + 0.1 * span
    hv = hypervolume(F[mask], np.asarray(reference, dtype=float)) if mask.any() else 0.0
    return ParetoFront(
        anchors=(a0, a1), points=points, reference=np.asarray(reference, dtype=float),
        hypervolume=hv, levels={"f2_bounds": lv_f2, "f1_bounds": lv_f1, "weights": list(frac)},
        timings={"executor": executor.describe(), **rounds.counts()},
    )  # fmt: skip


def study_fingerprint(cfg) -> str:
    """What a Pareto study's points depend on: the problem (but its cost and file), the two
    objectives (their descriptions), the IBGKP settings, k, the method and the seed."""
    problem = cfg.problem.describe()
    problem.pop("cost", None)  # the study's objectives replace it
    problem.pop("source", None)  # where the file is does not change a point
    objectives = [c.describe() for c in cfg.objectives]
    return fingerprint({"problem": problem, "objectives": objectives, "settings": cfg.settings,
                        "points": cfg.points, "method": cfg.method, "seed": cfg.seed})  # fmt: skip


def open_store(cfg, resume: bool, overwrite: bool = False) -> RecordStore:
    """The Pareto study's record store in ``cfg.out_dir/tasks`` (one record per point; kept
    and checked with ``resume``; ``overwrite``: see :meth:`RecordStore.open`)."""
    keys = plan_points(cfg.points, ParetoMethod(cfg.method))
    return RecordStore.open(cfg.out_dir, "pareto", study_fingerprint(cfg), keys, resume,
                            overwrite)  # fmt: skip


# -- the robot problem: every solve an IBGKP run ----------------------------------------------
class IbgkpBiObjective(BiObjective):
    """Two cost objects on a problem, each solve an IBGKP run (one process per sweep); the
    objective values of every point are recomputed independently with numeric Pinocchio."""

    def __init__(self, problem, costs, settings, seed: int = 0, feasibility_tol: float = 1e-6):
        import dataclasses

        objective = getattr(problem.timing, "objective", "cost")
        if objective != "cost":  # the study's two objectives are what every solve minimises
            problem.fail("timing.objective", objective,
                         "a Pareto study minimises its own two objectives: timing.objective "
                         "must be cost (a duration free within timing.max_duration is allowed)")  # fmt: skip
        self.problem, self.costs = problem, tuple(costs)
        self.settings = dataclasses.replace(settings, processes=1)
        self.seed, self.tol = seed, feasibility_tol

    def _values(self, ev) -> np.ndarray:
        return np.array([ev.integral(c) for c in self.costs])

    def _run(self, cost, extra=(), upper=None, warm=None, bound_index=None, bound=None) -> Point:
        from ikopt.planners.ibgkp import IbgkpPlanner

        planner = IbgkpPlanner(
            self.settings, seed=self.seed, cost=cost, extra=extra, extra_upper=upper,
            warm_starts=() if warm is None else (warm,),
        )  # fmt: skip
        res = planner.solve(self.problem)
        f = self._values(res.evaluation)
        best = res.details["optima"][0]
        timing = None
        if self.problem.timing.free:  # the optimised timing's duration and the fixed-law start
            timing = {"duration_s": float(res.trajectory.t[-1]),
                      "fixed_law_objective": best.get("fixed_law_objective")}  # fmt: skip
        feasible = res.success and (bound is None or f[bound_index] <= bound + self.tol)
        return Point(
            f=f, sweep="", level=0, parameter=float("nan"), status=best["status"],
            feasible=bool(feasible), violation=float(best["max_constraint_violation"]),
            payload=res.trajectory, timing=timing,
        )  # fmt: skip

    def minimise(self, i, bound=None, warm=None):
        other = 1 - i
        if bound is None:
            return self._run(self.costs[i], warm=warm)
        point = self._run(
            self.costs[i], extra=(self.costs[other],), upper=[bound], warm=warm,
            bound_index=other, bound=bound,
        )  # fmt: skip
        if warm is None or getattr(warm, "path_parameter", None) is None:
            return point
        # free timing: the level also solved from the neighbouring point's own timing (a
        # bound only free timing reaches leaves IBGKP's fixed-law levels infeasible)
        timed = self._timed_level(i, bound, warm)
        better = timed.feasible and (not point.feasible or timed.f[i] < point.f[i])
        if not better:
            return point
        timed.timing["fixed_law_objective"] = point.timing["fixed_law_objective"]  # this bound's
        return timed

    def _timed_level(self, i: int, bound: float, warm) -> Point:
        """Objective ``i`` with the other <= ``bound`` by the ``nlp`` planner from the warm
        trajectory's own timing (a timed start: its grid, positions, path parameters and
        duration), one plain solve; the point evaluated (numeric Pinocchio) on its optimised
        timing."""
        from ikopt.planners.nlp import NlpPlanner, NlpSettings

        other = 1 - i
        settings = NlpSettings(trust_radius=None, tol=self.settings.tol,
                               max_iter=self.settings.max_iter)  # fmt: skip
        planner = NlpPlanner(settings, seed=self.seed, start=warm, cost=self.costs[i],
                             extra=(self.costs[other],), extra_upper=[bound])  # fmt: skip
        res = planner.solve(self.problem)
        f = self._values(res.evaluation)
        return Point(
            f=f, sweep="", level=0, parameter=float("nan"),
            status=f"{res.details['ipopt_status']} (timed from the warm start)",
            feasible=bool(res.success and f[other] <= bound + self.tol),
            violation=float(res.details["max_constraint_violation"]), payload=res.trajectory,
            timing={"duration_s": float(res.trajectory.t[-1]), "fixed_law_objective": None},
        )  # fmt: skip

    def minimise_weighted(self, w, scales, warm=None):
        from ikopt.costs import WeightedSum

        cost = WeightedSum([(w / scales[0], self.costs[0]), ((1 - w) / scales[1], self.costs[1])])
        return self._run(cost, warm=warm)


def front_figure(front: ParetoFront, names: tuple[str, str], units: tuple[str, str], title=""):
    """The epsilon-constraint front, the weighted-sum points and the anchors."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    eps = sorted((p for p in front.points if p.sweep.startswith("epsilon") and p.feasible),
                 key=lambda p: p.f[0])  # fmt: skip
    eps_front = [p for p in eps if p.nondominated]
    if eps:
        ax.plot([p.f[0] for p in eps], [p.f[1] for p in eps], "o", color="tab:blue", ms=4,
                alpha=0.4, label="epsilon-constraint points")  # fmt: skip
    if eps_front:
        ax.plot([p.f[0] for p in eps_front], [p.f[1] for p in eps_front], "-o", color="tab:blue",
                ms=5, label="epsilon-constraint front")  # fmt: skip
    ws = [p for p in front.points if p.sweep == "weighted" and p.feasible]
    if ws:
        ax.plot([p.f[0] for p in ws], [p.f[1] for p in ws], "s", mfc="none", color="tab:red",
                ms=8, label="weighted-sum points")  # fmt: skip
    bad = [p for p in front.points if not p.feasible]
    if bad:
        ax.plot([p.f[0] for p in bad], [p.f[1] for p in bad], "x", color="gray",
                label="infeasible / failed")  # fmt: skip
    for a in front.anchors:
        ax.plot(a.f[0], a.f[1], "*", color="k", ms=14)
    ax.plot([], [], "*", color="k", ms=10, label="anchors")
    ax.set_xlabel(f"{names[0]} [{units[0]}]")
    ax.set_ylabel(f"{names[1]} [{units[1]}]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or "Pareto front")
    fig.tight_layout()
    return fig
