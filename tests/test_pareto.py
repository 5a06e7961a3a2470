"""The Pareto-front study (ikopt.studies.pareto, ikopt pareto): the epsilon-constraint and
weighted-sum sweeps on analytic fronts with known answers, nondominated() and hypervolume()
against brute force and grid estimates, the repair of dominated levels, infeasible levels, and
the real IBGKP study on case 1b at a reduced size (its objective values recomputed with an
analytic planar-3R Lagrangian)."""

from __future__ import annotations

import csv
import itertools
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

import ikopt.studies.pareto as pareto_mod
from ikopt.cli import main
from ikopt.config.loader import load_pareto
from ikopt.execution import RecordStore
from ikopt.files import MARKER
from ikopt.studies.pareto import (
    BiObjective,
    IbgkpBiObjective,
    ParetoMethod,
    Point,
    hypervolume,
    nondominated,
    pareto_front,
    plan_points,
)
from tests.helpers import PROBLEMS

CASE_1B = PROBLEMS / "global" / "case_1b.yaml"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: IBGKP settings small enough for CI: 41 nodes on the last level, 6 multi-start runs per solve.
SMALL_PLANNER = {
    "first_dt": 0.1,
    "final_dt": 0.025,
    "initial_configurations": 8,
    "n_runs": 6,
    "candidates": 100,
}
K_REAL = 3  # levels per direction of the real study


# -- analytic bi-objective problems -------------------------------------------------------------


class AnalyticFront(BiObjective):
    """Decision t in [0, 1], f1 = t, f2 = g(t) with g decreasing from g(0) = 1 to g(1) = 0.

    Every solve is exact; the payload is t. ``g_inverse(eps)`` is the t with g(t) = eps and
    ``stationary(a, b)`` the stationary points of a t + b g(t) (candidates of the weighted sum).
    """

    def g(self, t):
        raise NotImplementedError

    def g_inverse(self, eps):
        raise NotImplementedError

    def stationary(self, a, b) -> list[float]:
        raise NotImplementedError

    def point(self, t: float, feasible: bool = True, status: str = "exact") -> Point:
        t = float(t)
        return Point(
            f=np.array([t, float(self.g(t))]), sweep="", level=0, parameter=math.nan,
            status=status, feasible=feasible, violation=0.0, payload=t,
        )  # fmt: skip

    def minimise(self, i, bound=None, warm=None):
        if i == 0:  # min t  s.t.  g(t) <= bound  <=>  t >= g^-1(bound)
            if bound is None:
                return self.point(0.0)
            if bound < 0.0:
                return self.point(1.0, feasible=False, status="infeasible")
            return self.point(self.g_inverse(min(bound, 1.0)))
        # min g(t)  s.t.  t <= bound: g decreases, so t = bound clipped to [0, 1]
        if bound is None:
            return self.point(1.0)
        if bound < 0.0:
            return self.point(0.0, feasible=False, status="infeasible")
        return self.point(min(max(bound, 0.0), 1.0))

    def minimise_weighted(self, w, scales, warm=None):
        a, b = w / scales[0], (1.0 - w) / scales[1]
        candidates = [0.0, 1.0] + [t for t in self.stationary(a, b) if 0.0 < t < 1.0]
        best = min(candidates, key=lambda t: a * t + b * self.g(t))
        return self.point(best)


class ConcaveFront(AnalyticFront):
    """f2 = 1 - t^2: a concave front, above the chord f1 + f2 = 1 between its anchors."""

    def g(self, t):
        return 1.0 - t * t

    def g_inverse(self, eps):
        return math.sqrt(max(0.0, 1.0 - eps))

    def stationary(self, a, b):
        return [a / (2.0 * b)] if b > 0 else []  # a maximum of a t + b (1 - t^2)


class ConvexFront(AnalyticFront):
    """f2 = (1 - t)^2: a convex front, which the weighted sum does trace."""

    def g(self, t):
        return (1.0 - t) ** 2

    def g_inverse(self, eps):
        return max(0.0, 1.0 - math.sqrt(eps))

    def stationary(self, a, b):
        return [1.0 - a / (2.0 * b)] if b > 0 else []


class TrappedFront(ConcaveFront):
    """The concave front whose epsilon solve (min f1, f2 <= ``trap``) returns a dominated local
    optimum: t halfway between the optimum and 1 (feasible, f2 below the bound). ``refine``
    solves exactly when ``exact_refine``, else falls into the same trap."""

    def __init__(self, trap: float, exact_refine: bool) -> None:
        self.trap, self.exact_refine = trap, exact_refine
        self.trapped = 0
        self.refines: list[tuple[int, float, float]] = []

    def minimise(self, i, bound=None, warm=None):
        if i == 0 and bound is not None and abs(bound - self.trap) < 1e-9:
            self.trapped += 1
            t_opt = self.g_inverse(bound)
            return self.point(t_opt + 0.5 * (1.0 - t_opt), status="local")
        return super().minimise(i, bound, warm)

    def refine(self, i, bound, warm):
        self.refines.append((i, bound, warm))
        if self.exact_refine:
            return ConcaveFront.minimise(self, i, bound, warm)
        return self.minimise(i, bound, warm)


class FailingLevel(ConcaveFront):
    """The concave front whose epsilon solve at bound ``bad`` (min f1, f2 <= bad) fails: the
    point it returns reads f = (-1, -1), which would dominate everything if it were counted."""

    def __init__(self, bad: float) -> None:
        self.bad = bad
        self.calls: list[tuple[int, float | None, object]] = []

    def minimise(self, i, bound=None, warm=None):
        self.calls.append((i, bound, warm))
        if i == 0 and bound is not None and abs(bound - self.bad) < 1e-9:
            return Point(
                f=np.array([-1.0, -1.0]), sweep="", level=0, parameter=math.nan,
                status="Infeasible_Problem_Detected", feasible=False, violation=0.5,
                payload="failed",
            )  # fmt: skip
        return super().minimise(i, bound, warm)


def by_sweep(front, sweep: str) -> list[Point]:
    return sorted((p for p in front.points if p.sweep == sweep), key=lambda p: p.level)


def chord_distance(f: np.ndarray) -> float:
    """Signed distance of f above the chord f1 + f2 = 1 joining the anchors (0, 1) and (1, 0)."""
    return float((f[0] + f[1] - 1.0) / math.sqrt(2.0))


def brute_dominated(F: np.ndarray) -> np.ndarray:
    """Row i is dominated when some row j is <= in both objectives and < in one (O(n^2))."""
    n = len(F)
    out = np.zeros(n, dtype=bool)
    for i in range(n):
        for j in range(n):
            no_worse = F[j][0] <= F[i][0] and F[j][1] <= F[i][1]
            if j != i and no_worse and (F[j][0] < F[i][0] or F[j][1] < F[i][1]):
                out[i] = True
                break
    return out


def slab_area(F: np.ndarray, ref: np.ndarray) -> float:
    """Exact area of the union of the boxes [f1, r1] x [f2, r2] (slabs between sorted f1)."""
    xs = sorted({float(x) for x in F[:, 0] if x < ref[0]} | {float(ref[0])})
    area = 0.0
    for xa, xb in itertools.pairwise(xs):
        low = [f2 for f1, f2 in F if f1 <= xa and f2 < ref[1]]
        if low:
            area += (xb - xa) * (ref[1] - min(low))
    return area


def grid_area(F: np.ndarray, ref: np.ndarray, lower: np.ndarray, n: int = 20000) -> float:
    """Midpoint-grid estimate of the dominated area over [lower, ref] (n x n cells)."""
    hx, hy = (ref - lower) / n
    xc = lower[0] + hx * (np.arange(n) + 0.5)
    yc = lower[1] + hy * (np.arange(n) + 0.5)
    order = np.argsort(F[:, 0])
    f1, f2 = F[order, 0], np.minimum.accumulate(F[order, 1])
    idx = np.searchsorted(f1, xc, side="right") - 1  # last point with f1 <= x
    lowest = np.where(idx >= 0, f2[np.maximum(idx, 0)], np.inf)
    covered = n - np.searchsorted(yc, lowest, side="left")  # grid rows with y >= lowest f2
    return float(covered.sum() * hx * hy)


# -- 1. the weighted sum misses a concave front, the epsilon constraint does not -----------------


@pytest.fixture(scope="module")
def concave():
    return pareto_front(ConcaveFront(), k=10, method=ParetoMethod.BOTH, processes=1)


@pytest.fixture(scope="module")
def convex():
    return pareto_front(ConvexFront(), k=10, method=ParetoMethod.BOTH, processes=1)


def test_anchors_are_the_single_objective_minima(concave):
    """The anchors are f = (0, 1) (min f1) and (1, 0) (min f2) to 1e-12."""
    a0, a1 = concave.anchors
    np.testing.assert_allclose(a0.f, [0.0, 1.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(a1.f, [1.0, 0.0], rtol=0, atol=1e-12)
    assert (a0.sweep, a1.sweep) == ("anchor_f1", "anchor_f2")


def test_every_sweep_has_k_points(concave):
    """BOTH gives the 2 anchors, k points per epsilon direction and k weights, no gap."""
    counts = {s: len(by_sweep(concave, s)) for s in ("epsilon_f2", "epsilon_f1", "weighted")}
    assert counts == {"epsilon_f2": 10, "epsilon_f1": 10, "weighted": 10}
    assert len(concave.points) == 32
    assert [p.level for p in by_sweep(concave, "weighted")] == list(range(1, 11))


def test_weighted_sum_only_finds_the_anchors_on_a_concave_front(concave):
    """Every weighted-sum point of the concave front is one of the two anchors (to 1e-9)."""
    anchors = [a.f for a in concave.anchors]
    for p in by_sweep(concave, "weighted"):
        gap = min(float(np.max(np.abs(p.f - a))) for a in anchors)
        assert gap <= 1e-9, (p.parameter, p.f)
    # the weights below 1/2 land on the f2 anchor, those above on the f1 anchor
    sides = [bool(p.f[0] > 0.5) for p in by_sweep(concave, "weighted")]
    assert sides == [True] * 5 + [False] * 5


def test_epsilon_points_lie_on_the_concave_front(concave):
    """Every epsilon-constraint point lies on f2 = 1 - f1^2 to 1e-9, strictly inside (0, 1)."""
    eps = by_sweep(concave, "epsilon_f2") + by_sweep(concave, "epsilon_f1")
    for p in eps:
        assert p.feasible
        assert abs(p.f[1] - (1.0 - p.f[0] ** 2)) <= 1e-9, p.f
        assert 1e-3 < p.f[0] < 1.0 - 1e-3, p.f


def test_epsilon_points_solve_their_levels(concave):
    """Level j of k = 10 (loosest first) bounds the other objective by (11 - j)/11 and reaches
    the analytic constrained minimum t = sqrt(1 - eps) (f1 swept) or t = eps (f2 swept), 1e-12."""
    for p in by_sweep(concave, "epsilon_f2"):  # min f1 s.t. f2 <= eps
        eps = (11 - p.level) / 11
        assert p.parameter == pytest.approx(eps, rel=0, abs=1e-12)
        np.testing.assert_allclose(p.f, [math.sqrt(1 - eps), eps], rtol=0, atol=1e-12)
    for p in by_sweep(concave, "epsilon_f1"):  # min f2 s.t. f1 <= eps
        eps = (11 - p.level) / 11
        assert p.parameter == pytest.approx(eps, rel=0, abs=1e-12)
        np.testing.assert_allclose(p.f, [eps, 1 - eps**2], rtol=0, atol=1e-12)


def test_epsilon_points_are_off_the_weighted_sum_chord(concave):
    """The interior epsilon points lie above the anchors' chord by more than 1e-3 and are
    non-dominated (flag and brute force); no weighted point comes within 1e-3 of one."""
    eps = by_sweep(concave, "epsilon_f2") + by_sweep(concave, "epsilon_f1")
    F = np.array([p.f for p in concave.points])
    dominated = brute_dominated(F)
    weighted = [p.f for p in by_sweep(concave, "weighted")]
    index = {id(p): n for n, p in enumerate(concave.points)}
    for p in eps:
        assert chord_distance(p.f) > 1e-3, p.f
        assert p.nondominated
        assert not dominated[index[id(p)]]
        assert min(float(np.linalg.norm(p.f - w)) for w in weighted) > 1e-3, p.f


def test_weighted_sum_traces_a_convex_front(convex):
    """On f2 = (1 - f1)^2 the weighted sum reaches the analytic interior minimiser
    t = 1 - w / (2 (1 - w)) for w < 2/3 (1e-12), and an anchor for larger weights."""
    points = by_sweep(convex, "weighted")
    interior = 0
    for p in points:
        w = p.parameter
        t = max(0.0, 1.0 - w / (2.0 * (1.0 - w)))
        np.testing.assert_allclose(p.f, [t, (1.0 - t) ** 2], rtol=0, atol=1e-12)
        interior += 1e-3 < t < 1 - 1e-3
    assert interior == 7  # w = 1/11 .. 7/11


def test_convex_front_points_are_all_nondominated(convex):
    """On the convex front every point (anchors, epsilon and weighted) is non-dominated."""
    F = np.array([p.f for p in convex.points])
    assert not brute_dominated(F).any()
    assert all(p.nondominated for p in convex.points)


def test_concave_front_hypervolume_matches_exact_area(concave):
    """The front's hypervolume equals the exact union area of its points' boxes (1e-12)."""
    F = np.array([p.f for p in concave.points])
    expected = slab_area(F, concave.reference)
    assert concave.hypervolume == pytest.approx(expected, rel=1e-12, abs=0)
    np.testing.assert_allclose(concave.reference, [1.1, 1.1], rtol=0, atol=1e-12)


def test_pool_and_serial_sweeps_agree():
    """The sweeps in two forked processes give the same points as in one (to 0)."""
    serial = pareto_front(ConvexFront(), k=4, processes=1)
    pooled = pareto_front(ConvexFront(), k=4, processes=2)
    rows_s = [(p.sweep, p.level, *p.f) for p in serial.points]
    rows_p = [(p.sweep, p.level, *p.f) for p in pooled.points]
    assert rows_s == rows_p
    assert pooled.hypervolume == serial.hypervolume


def test_progress_counts_every_solve():
    """progress(done, total) counts every point (a task): from (0, 2 + 3k) one by one, the two
    anchors and the 3k sweep points, up to (2 + 3k, 2 + 3k)."""
    calls = []
    pareto_front(ConvexFront(), k=4, progress=lambda d, t: calls.append((d, t)))
    assert calls == [(d, 14) for d in range(15)]


class Interrupted(ConvexFront):
    """The convex front; its ``stop``-th solve raises KeyboardInterrupt (Ctrl-C); every solve
    is counted."""

    def __init__(self, stop: int | None = None) -> None:
        self.stop, self.solves = stop, 0

    def _count(self) -> None:
        self.solves += 1
        if self.solves == self.stop:
            raise KeyboardInterrupt

    def minimise(self, i, bound=None, warm=None):
        self._count()
        return super().minimise(i, bound, warm)

    def minimise_weighted(self, w, scales, warm=None):
        self._count()
        return super().minimise_weighted(w, scales, warm)


K_RESUME, STOP_AT = 4, 9  # 14 points; Ctrl-C during the 9th solve: 8 stored


def point_store(out: Path, resume: bool) -> RecordStore:
    keys = plan_points(K_RESUME, ParetoMethod.BOTH)
    return RecordStore.open(out, "pareto", "toy", keys, resume)


@pytest.fixture
def resumed(tmp_path):
    """A toy front interrupted at its 9th solve, then resumed into the same store."""
    with pytest.raises(KeyboardInterrupt):
        pareto_front(Interrupted(STOP_AT), k=K_RESUME, store=point_store(tmp_path, False))
    stored = len(list((tmp_path / "tasks").glob("*.pkl")))
    problem = Interrupted()
    front = pareto_front(problem, k=K_RESUME, store=point_store(tmp_path, True))
    return {"stored": stored, "solves": problem.solves, "front": front}


def test_every_finished_point_is_stored_as_it_arrives(resumed):
    """Interrupted during its 9th solve, the study leaves the 8 finished points' records."""
    assert resumed["stored"] == STOP_AT - 1


def test_resume_solves_only_the_missing_points(resumed):
    """--resume solves the 14 - 8 missing points only, and counts them."""
    assert resumed["solves"] == 2 + 3 * K_RESUME - (STOP_AT - 1)
    counts = {k: resumed["front"].timings[k] for k in ("tasks", "reused", "computed")}
    assert counts == {"tasks": 14, "reused": STOP_AT - 1, "computed": 6}


def test_resumed_front_equals_the_uninterrupted_one(resumed):
    """The resumed points, front and hypervolume are those of one uninterrupted run (to 0)."""
    whole = pareto_front(ConvexFront(), k=K_RESUME)
    rows = [[(p.sweep, p.level, *p.f, p.nondominated) for p in f.points]
            for f in (resumed["front"], whole)]  # fmt: skip
    assert rows[0] == rows[1]
    assert resumed["front"].hypervolume == whole.hypervolume


@pytest.mark.parametrize("method, sweeps", [
    (ParetoMethod.EPSILON, {"anchor_f1", "anchor_f2", "epsilon_f1", "epsilon_f2"}),
    (ParetoMethod.WEIGHTED, {"anchor_f1", "anchor_f2", "weighted"}),
])  # fmt: skip
def test_method_selects_the_sweeps(method, sweeps):
    """EPSILON runs only the two epsilon sweeps, WEIGHTED only the weighted one (k = 3)."""
    front = pareto_front(ConvexFront(), k=3, method=method)
    assert {p.sweep for p in front.points} == sweeps
    assert len(front.points) == 2 + 3 * (len(sweeps) - 2)


def test_fewer_than_two_levels_is_refused():
    """k = 1 raises ValueError naming k before any solve."""
    with pytest.raises(ValueError, match="k = 1"):
        pareto_front(ConvexFront(), k=1)


# -- 2. nondominated() and hypervolume() ---------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_nondominated_matches_brute_force(seed):
    """nondominated() equals an O(n^2) domination check on random clouds, ties included."""
    rng = np.random.default_rng(seed)
    F = rng.integers(0, 6, size=(40, 2)).astype(float)  # coarse grid: many ties and duplicates
    F = np.vstack([F, rng.random((40, 2))])
    np.testing.assert_array_equal(nondominated(F), ~brute_dominated(F))


def test_nondominated_keeps_duplicates():
    """Two equal points do not dominate each other; a point worse in one objective is dominated."""
    F = np.array([[1.0, 2.0], [1.0, 2.0], [1.0, 3.0], [2.0, 1.0]])
    assert nondominated(F).tolist() == [True, True, False, True]


def test_hypervolume_of_a_staircase():
    """(1,3), (2,2), (3,1) with reference (4,4) dominate 3 + 2 + 1 = 6 exactly."""
    F = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0]])
    assert hypervolume(F, np.array([4.0, 4.0])) == 6.0
    assert hypervolume(F[::-1], np.array([4.0, 4.0])) == 6.0


def test_hypervolume_ignores_dominated_and_outside_points():
    """Dominated points and points not below the reference in both objectives add nothing."""
    F = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0], [3.5, 3.5], [0.5, 4.0], [4.0, 0.5]])
    assert hypervolume(F, np.array([4.0, 4.0])) == 6.0
    assert hypervolume(F[3:], np.array([4.0, 4.0])) == pytest.approx(0.25, rel=0, abs=1e-15)
    assert hypervolume(np.array([[5.0, 5.0]]), np.array([4.0, 4.0])) == 0.0


@pytest.mark.parametrize("seed", range(4))
def test_hypervolume_matches_grid_estimate(seed):
    """On random fronts (with dominated points and points past the reference) the hypervolume
    matches a 20000^2 midpoint-grid estimate to 1e-3 relative and the exact slab sum to 1e-12."""
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(5, 25))
    t = np.sort(rng.random(n))
    front = np.column_stack([t, (1 - t) ** rng.uniform(0.5, 2.0)])  # convex or concave
    cloud = rng.random((n, 2)) * 1.2
    F = np.vstack([front, cloud])
    ref = np.array([0.95, 1.05])
    hv = hypervolume(F, ref)
    assert hv > 0.1
    assert hv == pytest.approx(grid_area(F, ref, np.zeros(2)), rel=1e-3)
    assert hv == pytest.approx(slab_area(F, ref), rel=1e-12)


# -- 3. repair of a dominated epsilon level ------------------------------------------------------

TRAP_K = 5
TRAP_BOUND = 3 / 6  # level 3 of epsilon_f2 (levels 5/6, 4/6, 3/6, 2/6, 1/6)


def trapped_front(exact_refine: bool):
    problem = TrappedFront(TRAP_BOUND, exact_refine)
    front = pareto_front(problem, k=TRAP_K, method=ParetoMethod.BOTH)
    (p,) = [q for q in by_sweep(front, "epsilon_f2") if abs(q.parameter - TRAP_BOUND) < 1e-12]
    return problem, front, p


def dominating_starts(front, p: Point) -> list[Point]:
    """Feasible points other than p that keep p's bound on f2 with a smaller f1."""
    return [o for o in front.points
            if o is not p and o.feasible and o.f[1] <= p.parameter and o.f[0] < p.f[0]]  # fmt: skip


def test_repair_re_solves_a_dominated_level():
    """A level trapped in a dominated local optimum is re-solved from a dominating point to the
    analytic optimum t = sqrt(1 - eps) (1e-12) and says 're-solved from'."""
    problem, _, p = trapped_front(exact_refine=True)
    assert problem.trapped == 1 and problem.refines
    assert "re-solved from" in p.status
    t = math.sqrt(1 - TRAP_BOUND)
    np.testing.assert_allclose(p.f, [t, 1 - t * t], rtol=0, atol=1e-12)
    assert p.payload == pytest.approx(t, abs=1e-12)
    assert p.nondominated and p.feasible


def test_repair_starts_from_points_that_keep_the_bound():
    """Every refine of the trapped level starts from a feasible point keeping its f2 bound with a
    smaller f1 (the refine bound is the level's, 1e-12)."""
    problem, front, _ = trapped_front(exact_refine=True)
    starts = {o.payload for o in front.points if o.feasible and o.f[1] <= TRAP_BOUND}
    trap_t = math.sqrt(1 - TRAP_BOUND) + 0.5 * (1 - math.sqrt(1 - TRAP_BOUND))
    for i, bound, warm in problem.refines:
        assert i == 0
        assert bound == pytest.approx(TRAP_BOUND, rel=0, abs=1e-12)
        assert warm in starts and warm < trap_t


def test_repair_keeps_a_dominating_point_when_refine_fails():
    """When refining falls into the trap again, the level keeps the best dominating feasible
    point (f1 no worse than any, 1e-12), within its bound, and says 'kept from'."""
    problem, front, p = trapped_front(exact_refine=False)
    assert problem.trapped > 1  # the sweep's solve and the refines all fell into the trap
    assert "kept from" in p.status
    assert p.f[1] <= p.parameter
    others = [o for o in front.points if o is not p and o.feasible and o.f[1] <= p.parameter]
    assert p.f[0] <= min(o.f[0] for o in others) + 1e-12
    assert not dominating_starts(front, p)


def test_repair_leaves_optimal_levels_alone():
    """On an exactly solved front no level is dominated, so refine is never called."""
    problem = TrappedFront(trap=-1.0, exact_refine=True)  # a trap no level hits
    front = pareto_front(problem, k=TRAP_K)
    assert problem.trapped == 0 and problem.refines == []
    assert all("from" not in p.status for p in front.points)


# -- 6. infeasible levels are reported --------------------------------------------------------------

BAD_K = 4
BAD_BOUND = 2 / 5  # level 3 of epsilon_f2 (levels 4/5, 3/5, 2/5, 1/5)


@pytest.fixture(scope="module")
def failing():
    problem = FailingLevel(BAD_BOUND)
    return problem, pareto_front(problem, k=BAD_K, method=ParetoMethod.BOTH)


def test_infeasible_level_is_reported(failing):
    """The failed level is a point of its sweep with feasible False, nondominated False and the
    solver status; no point is missing."""
    _, front = failing
    assert len(front.points) == 2 + 3 * BAD_K
    (bad,) = [p for p in front.points if not p.feasible]
    assert (bad.sweep, bad.level) == ("epsilon_f2", 3)
    assert bad.parameter == pytest.approx(BAD_BOUND, rel=0, abs=1e-12)
    assert bad.nondominated is False
    assert bad.status == "Infeasible_Problem_Detected"
    assert all(p is not bad for p in front.front)


def test_infeasible_level_dominates_nothing(failing):
    """The failed point's f = (-1, -1) marks no feasible point dominated (all lie on the front)."""
    _, front = failing
    assert all(p.nondominated for p in front.points if p.feasible)


def test_hypervolume_ignores_infeasible_level(failing):
    """The hypervolume is the exact area of the feasible points only (1e-12)."""
    _, front = failing
    F = np.array([p.f for p in front.points if p.feasible])
    assert front.hypervolume == pytest.approx(slab_area(F, front.reference), rel=1e-12, abs=0)
    every = np.array([p.f for p in front.points])
    assert front.hypervolume < slab_area(every, front.reference) - 0.1


def test_infeasible_level_is_not_a_warm_start(failing):
    """The level after the failed one is warm-started from the last feasible level's payload."""
    problem, _ = failing
    sweep = [(b, w) for i, b, w in problem.calls if i == 0 and b is not None]
    bounds = [b for b, _ in sweep]
    after = bounds.index(pytest.approx(BAD_BOUND, abs=1e-9)) + 1
    previous_t = math.sqrt(1 - bounds[after - 2])
    assert sweep[after][1] == pytest.approx(previous_t, rel=0, abs=1e-12)


# -- 4. the real study on case 1b at a reduced size -----------------------------------------------

# Table 3-1 (horizontal plane): mass [kg], length [m], inertia about the centre of mass [kg m^2],
# centre of mass from the joint [m]
MASS = np.array([0.615, 0.615, 0.307])
LENGTH = np.array([0.176, 0.176, 0.1375])
INERTIA = np.array([0.001811, 0.003173, 0.002103])
COM = np.array([0.0950, 0.0717, 0.0526])
# case 1b's limits
Q_LIMIT = np.array([np.pi / 2, 2 * np.pi / 3, 2 * np.pi / 3])  # [rad]
QD_LIMIT = 3.8  # [rad/s]
LINE_START, LINE_END = np.array([0.4678, 0.0]), np.array([0.0983, 0.1526])  # [m]


def _perp(angle: float) -> np.ndarray:
    return np.array([-math.sin(angle), math.cos(angle)])


def planar_mass_matrix(q: np.ndarray) -> np.ndarray:
    """M(q) of the planar 3R arm from its centre-of-mass Jacobians (Lagrange, no Pinocchio)."""
    th = np.cumsum(q)
    M = np.zeros((3, 3))
    for i in range(3):
        Jv = np.zeros((2, 3))
        for k in range(i + 1):
            Jv[:, k] = COM[i] * _perp(th[i]) + sum(LENGTH[j] * _perp(th[j]) for j in range(k, i))
        Jw = np.array([1.0 if k <= i else 0.0 for k in range(3)])
        M += MASS[i] * Jv.T @ Jv + INERTIA[i] * np.outer(Jw, Jw)
    return M


def planar_torque(q, qd, qdd, h: float = 1e-6) -> np.ndarray:
    """tau = M qdd + (Christoffel terms) qd qd, dM/dq by central differences (no gravity)."""
    dM = np.array([(planar_mass_matrix(q + h * e) - planar_mass_matrix(q - h * e)) / (2 * h)
                   for e in np.eye(3)])  # fmt: skip  # dM[k] = dM/dq_k
    # Gamma_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2
    gamma = 0.5 * (np.einsum("kij->ijk", dM) + np.einsum("jik->ijk", dM) - dM)
    return planar_mass_matrix(q) @ qdd + np.einsum("ijk,j,k->i", gamma, qd, qd)


def planar_integrals(t: np.ndarray, q: np.ndarray) -> tuple[float, float]:
    """(kinetic-energy integral [J s], squared-torque integral [N^2 m^2 s]) of joint positions
    on a uniform grid: backward differences with qd_0 = 0, qdd_0 the forward difference, and
    rectangle sums over all nodes (eqs. 3-20, 3-32)."""
    dt = float(t[1] - t[0])
    qd = np.vstack([np.zeros(3), np.diff(q, axis=0) / dt])
    qdd = np.diff(qd, axis=0) / dt
    qdd = np.vstack([qdd[:1], qdd])
    ke = sum(0.5 * v @ planar_mass_matrix(x) @ v for x, v in zip(q, qd))
    tau2 = sum(float(np.sum(planar_torque(x, v, a) ** 2)) for x, v, a in zip(q, qd, qdd))
    return float(ke * dt), float(tau2 * dt)


def planar_fk(q: np.ndarray) -> np.ndarray:
    th = np.cumsum(q)
    return np.array([np.sum(LENGTH * np.cos(th)), np.sum(LENGTH * np.sin(th))])


def write_config(path: Path, out: Path, **overrides) -> Path:
    doc = {
        "problem": str(CASE_1B),
        "objectives": ["kinetic_energy", "torque"],
        "points": K_REAL,
        "method": "both",
        "planner": dict(SMALL_PLANNER),
        "processes": 2,
        "output": {"dir": str(out)},
        "seed": 0,
        **overrides,
    }
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """`ikopt pareto` on case 1b, k = 3, small IBGKP settings, 2 processes; the ParetoFront the
    command computed is captured (with every point's trajectory) by wrapping pareto_front."""
    base = tmp_path_factory.mktemp("pareto")
    out = base / "study"
    config = write_config(base / "study.yaml", out)
    captured = []

    def capture(*args, **kwargs):
        front = real(*args, **kwargs)
        captured.append(front)
        return front

    real = pareto_mod.pareto_front
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pareto_mod, "pareto_front", capture)
        code = main(["pareto", str(config)])
    assert code == 0
    doc = json.loads((out / "pareto.json").read_text(encoding="utf-8"))
    with open(out / "points.csv", newline="", encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    return {"out": out, "config": config, "front": captured[0], "doc": doc, "rows": rows}


def f_of(row: dict) -> np.ndarray:
    return np.array([float(row["f1"]), float(row["f2"])])


def test_study_writes_its_files(study):
    """points.csv, pareto.json, pareto.png (a PNG) and the point records (tasks/) are written,
    and nothing else."""
    out = study["out"]
    assert sorted(p.name for p in out.iterdir() if p.name != MARKER) == [
        "pareto.json", "pareto.png", "points.csv", "tasks"]  # fmt: skip
    assert (out / "pareto.png").read_bytes().startswith(PNG_MAGIC)
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no staging left


def test_study_json_describes_the_study(study):
    """pareto.json names the objectives, their units, k, the method and the seed."""
    doc = study["doc"]
    assert doc["objectives"] == {
        "f1": "kinetic_energy", "f2": "torque", "units": ["J s", "N^2 m^2 s"],
    }  # fmt: skip
    assert (doc["points_per_direction"], doc["method"], doc["seed"]) == (K_REAL, "both", 0)
    assert doc["config"] == str(study["config"])


def test_study_csv_and_json_agree(study):
    """points.csv and pareto.json's points hold the same 2 + 3k rows (f to 1e-15)."""
    rows, points = study["rows"], study["doc"]["points"]
    assert len(rows) == len(points) == 2 + 3 * K_REAL
    for row, p in zip(rows, points):
        assert (row["sweep"], int(row["level"])) == (p["sweep"], p["level"])
        np.testing.assert_allclose(f_of(row), [p["f1"], p["f2"]], rtol=1e-15, atol=0)
        assert row["feasible"] == str(p["feasible"])


def test_study_has_both_anchors(study):
    """Exactly one anchor_f1 and one anchor_f2 point (level 0, no parameter), both feasible,
    matching pareto.json's anchors."""
    doc = study["doc"]
    for name, anchor in zip(("anchor_f1", "anchor_f2"), doc["anchors"]):
        (p,) = [p for p in doc["points"] if p["sweep"] == name]
        assert p == anchor
        assert p["level"] == 0 and p["parameter"] is None and p["feasible"] is True
    a0, a1 = doc["anchors"]
    assert a0["f1"] < a1["f1"] and a1["f2"] < a0["f2"]  # the objectives conflict


def test_study_levels_split_the_anchor_intervals(study):
    """The bounds are f_anchor + j/(k+1) of the anchors' span (1e-12), and each epsilon point's
    parameter is its level's bound, loosest first."""
    doc = study["doc"]
    a0, a1 = doc["anchors"]
    frac = np.arange(1, K_REAL + 1) / (K_REAL + 1)
    f2_bounds = a1["f2"] + frac * (a0["f2"] - a1["f2"])
    f1_bounds = a0["f1"] + frac * (a1["f1"] - a0["f1"])
    np.testing.assert_allclose(doc["levels"]["f2_bounds"], f2_bounds, rtol=1e-12, atol=0)
    np.testing.assert_allclose(doc["levels"]["f1_bounds"], f1_bounds, rtol=1e-12, atol=0)
    np.testing.assert_allclose(doc["levels"]["weights"], frac, rtol=1e-12, atol=0)
    for sweep, bounds in (("epsilon_f2", f2_bounds), ("epsilon_f1", f1_bounds)):
        got = [
            p["parameter"]
            for p in sorted(
                (p for p in doc["points"] if p["sweep"] == sweep), key=lambda p: p["level"]
            )
        ]
        np.testing.assert_allclose(got, bounds[::-1], rtol=1e-12, atol=0)


def test_study_epsilon_points_keep_their_bounds(study):
    """Every feasible epsilon point keeps its bound to 1e-6: f2 <= parameter for epsilon_f2,
    f1 <= parameter for epsilon_f1."""
    checked = 0
    for row in study["rows"]:
        if not row["sweep"].startswith("epsilon") or row["feasible"] != "True":
            continue
        bounded = 1 if row["sweep"] == "epsilon_f2" else 0
        assert f_of(row)[bounded] <= float(row["parameter"]) + 1e-6, row
        checked += 1
    assert checked >= 2 * K_REAL - 1


def test_study_front_is_nondominated(study):
    """Every point of pareto.json's nondominated list is dominated by no feasible point (brute
    force), and every feasible point no other dominates is in the list."""
    doc = study["doc"]
    feasible = np.array([[p["f1"], p["f2"]] for p in doc["points"] if p["feasible"]])
    listed = np.array([[p["f1"], p["f2"]] for p in doc["nondominated"]])
    assert len(listed) >= 2
    for f in listed:
        assert not np.any(np.all(feasible <= f, axis=1) & np.any(feasible < f, axis=1)), f
    free = feasible[~brute_dominated(feasible)]
    assert sorted(map(tuple, free)) == sorted(map(tuple, listed))
    assert listed[:, 0].tolist() == sorted(listed[:, 0])


def test_study_hypervolume_matches_its_front(study):
    """pareto.json's hypervolume is hypervolume(nondominated, reference) (1e-12) and the exact
    slab area of its front (1e-12), with the default reference nadir + 10 % of the span."""
    doc = study["doc"]
    F = np.array([[p["f1"], p["f2"]] for p in doc["nondominated"]])
    ref = np.array(doc["reference_point"])
    a0, a1 = doc["anchors"]
    span = np.array([a1["f1"] - a0["f1"], a0["f2"] - a1["f2"]])
    np.testing.assert_allclose(ref, np.array([a1["f1"], a0["f2"]]) + 0.1 * span, rtol=1e-12)
    assert doc["hypervolume"] == pytest.approx(hypervolume(F, ref), rel=1e-12, abs=0)
    assert doc["hypervolume"] == pytest.approx(slab_area(F, ref), rel=1e-12, abs=0)
    assert doc["hypervolume"] > 0


def test_study_objectives_match_analytic_dynamics(study):
    """Every feasible point's f1 and f2 in points.csv equal the kinetic-energy and squared-torque
    integrals of its trajectory by an analytic planar-3R Lagrangian (1e-9 relative)."""
    front = study["front"]
    assert len(front.points) == len(study["rows"])
    for p, row in zip(front.points, study["rows"]):
        assert (p.sweep, p.level) == (row["sweep"], int(row["level"]))
        if not p.feasible:
            continue
        ke, tau2 = planar_integrals(p.payload.t, p.payload.q)
        np.testing.assert_allclose(f_of(row), [ke, tau2], rtol=1e-9, atol=0, err_msg=p.sweep)


def test_study_trajectories_do_the_task(study):
    """Every feasible point's trajectory starts at rest on the line's start, ends on its end,
    stays on the segment (1e-6 m), and keeps case 1b's joint and velocity limits (1e-6)."""
    u = (LINE_END - LINE_START) / np.linalg.norm(LINE_END - LINE_START)
    for p in study["front"].points:
        if not p.feasible:
            continue
        t, q = p.payload.t, p.payload.q
        x = np.array([planar_fk(qi) for qi in q])
        rel = x - LINE_START
        off = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
        assert off.max() <= 1e-6, p.sweep
        np.testing.assert_allclose(x[0], LINE_START, rtol=0, atol=1e-6)
        np.testing.assert_allclose(x[-1], LINE_END, rtol=0, atol=1e-6)
        assert t[0] == 0.0 and t[-1] == pytest.approx(1.0, abs=1e-12)
        assert np.all(np.abs(q) <= Q_LIMIT + 1e-6), p.sweep
        assert np.all(np.abs(np.diff(q, axis=0)) / (t[1] - t[0]) <= QD_LIMIT + 1e-6), p.sweep


@pytest.fixture(scope="module")
def overridden(study, tmp_path_factory):
    """The same config run with --points 2 --no-figures --out elsewhere."""
    out = tmp_path_factory.mktemp("override") / "again"
    code = main(
        ["pareto", str(study["config"]), "--points", "2", "--no-figures", "--out", str(out)]
    )
    return code, out


def test_points_option_overrides_the_config(overridden):
    """--points 2 gives 2 + 3*2 points and is recorded as the study's k."""
    code, out = overridden
    assert code == 0
    doc = json.loads((out / "pareto.json").read_text(encoding="utf-8"))
    assert doc["points_per_direction"] == 2 and len(doc["points"]) == 8


def test_no_figures_skips_the_png(overridden):
    """--no-figures writes points.csv, pareto.json and the records only, into the --out
    folder."""
    code, out = overridden
    assert code == 0
    assert sorted(p.name for p in out.iterdir() if p.name != MARKER) == [
        "pareto.json", "points.csv", "tasks"]


def test_resume_recomputes_only_the_missing_points(study, tmp_path, capsys):
    """--resume on a copy of the study's folder without its three level-3 records (what a run
    interrupted in its last round leaves): 3 points solved, 8 read, the same points.csv."""
    out = tmp_path / "copy"
    shutil.copytree(study["out"], out)
    for name in ("eps_f2_003", "eps_f1_003", "weighted_003"):
        (out / "tasks" / f"{name}.pkl").unlink()
    capsys.readouterr()
    args = ["pareto", str(study["config"]), "--out", str(out), "--resume", "--no-figures"]
    assert main(args) == 0
    assert "tasks: 11 total, 8 from an earlier run, 3 computed" in capsys.readouterr().out
    assert (out / "points.csv").read_bytes() == (study["out"] / "points.csv").read_bytes()


def test_resume_refuses_the_points_of_other_inputs(study, tmp_path, capsys):
    """--resume with another seed than the stored points': exit 2, one line; the records and
    tables stay as they were."""
    out = tmp_path / "copy"
    shutil.copytree(study["out"], out)
    before = sorted(p.name for p in (out / "tasks").iterdir())
    args = ["pareto", str(study["config"]), "--out", str(out), "--resume", "--seed", "1"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "holds the records of other inputs" in err[0], err
    assert sorted(p.name for p in (out / "tasks").iterdir()) == before
    assert (out / "points.csv").read_bytes() == (study["out"] / "points.csv").read_bytes()


def test_ibgkp_infeasible_bound_is_a_point(tmp_path):
    """On case 1b, min kinetic energy with the torque integral <= 1e-4 N^2 m^2 s (far below its
    minimum) returns an infeasible Point with a solver status, no exception."""
    cfg = load_pareto(write_config(tmp_path / "c.yaml", tmp_path / "out"))
    problem = IbgkpBiObjective(cfg.problem, cfg.objectives, cfg.settings, seed=0)
    p = problem.minimise(0, bound=1e-4)
    assert p.feasible is False
    assert isinstance(p.status, str) and p.status
    assert p.f[1] > 1e-4 + 1e-6  # the bound really is broken
    assert np.all(np.isfinite(p.f)) and p.violation > 0
    assert not (tmp_path / "out").exists()


# -- 5. bad configs -----------------------------------------------------------------------------------

BAD = [
    ({"objectives": ["kinetic_energy"]}, "objectives = ['kinetic_energy']"),
    ({"objectives": ["kinetic_energy", "energy"]}, "objectives[1] = 'energy'"),
    ({"objectives": ["torque", "torque"]}, "objectives = ['torque', 'torque']"),
    ({"points": 1}, "points = 1"),
]


@pytest.mark.parametrize("command", ["pareto", "validate"])
@pytest.mark.parametrize("overrides, key", BAD, ids=["one", "unknown", "twice", "points"])
def test_bad_config_is_one_error_line(tmp_path, capsys, command, overrides, key):
    """A bad Pareto config exits 2 with one stderr line naming the file and the key, no
    traceback, and creates no output folder."""
    out = tmp_path / "never"
    config = write_config(tmp_path / "bad.yaml", out, **overrides)
    assert main([command, str(config)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith(f"ikopt: error: {config}: {key}"), err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]


def test_points_option_below_two_is_refused(tmp_path, capsys):
    """`ikopt pareto CONFIG --points 1` exits 2 with one line naming points, nothing written."""
    config = write_config(tmp_path / "ok.yaml", tmp_path / "never")
    assert main(["pareto", str(config), "--points", "1"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "points = 1" in err, err
    assert not (tmp_path / "never").exists()


def test_validate_accepts_a_pareto_config(tmp_path, capsys):
    """`ikopt validate` on a good Pareto config exits 0 and says it is one."""
    config = write_config(tmp_path / "ok.yaml", tmp_path / "never")
    assert main(["validate", str(config)]) == 0
    assert "valid Pareto config: case_1b" in capsys.readouterr().out
    assert not (tmp_path / "never").exists()
