"""A dense multi-start reference for spatial problems with one degree of redundancy (6-D pose on a
7-joint arm, 5-D position_axis on a 6-joint arm), written independently of ikopt's candidate
generator (``ikopt.planners.candidates``) and of the variational planner's manifold tracer.

Self-motion manifold of the start value x0 (numeric Pinocchio only): random configurations
uniform in the joint limits are projected onto x0 by Gauss-Newton steps dq = -pinv(J) e (capped at 0.5 rad, halved until the error
decreases; error
e and Jacobian J from the task's numeric Pinocchio functions: ``task.error``,
``task.jacobian``), up to 100 steps, kept below 1e-12. Each projected point that lies on no curve
traced so far seeds a new curve: predictor-corrector continuation along the unit null vector of
J (the right singular vector of its smallest singular value, its sign kept continuous), step
``STEP`` rad, every point corrected back onto x0, until the curve returns to its seed (joint
angles compared modulo 2 pi) or leaves the joint limits on both sides. Starts: ``count`` points
at equal joint-space arc length over all curves' parts within the joint limits.

Each start is solved on its own at the problem's final grid (no coarse level, no ranking, no
clustering): a guess from LSV (ikopt's local engine, minimum-norm velocities with error feedback,
at dt = T / (10 N), every tenth node), then Ipopt on the problem's transcription (exact
derivatives, tol 1e-10, max_iter 1000). A solve counts when Ipopt converged with constraint
violation <= 1e-6.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ikopt.local.engine import EngineSettings, run_batch
from ikopt.local.methods import LSV
from ikopt.planners.ibgkp import solve_many
from ikopt.problem.problem import Problem
from ikopt.transcription.nlp import IpoptOptions, SolveOutcome, Transcription

#: Continuation step along the manifold [rad].
STEP = 0.02
#: Starts placed over the manifold.
STARTS = 256
VIOLATION_TOL = 1e-6


def _project(problem: Problem, q: np.ndarray, iterations: int = 200) -> tuple[np.ndarray, float]:
    """Gauss-Newton onto x0: dq = -pinv(J) e, capped at 0.5 rad, halved until the error drops."""
    robot, task, x0 = problem.robot, problem.task, problem.task.start_value

    def norm(qq):
        return float(np.linalg.norm(task.error(robot, qq, x0)))

    err = norm(q)
    for _ in range(iterations):
        if err < 1e-13:
            break
        dq = -np.linalg.pinv(task.jacobian(robot, q)) @ task.error(robot, q, x0)
        dq *= min(1.0, 0.5 / max(float(np.linalg.norm(dq)), 1e-300))
        for _ in range(30):
            q_new = q + dq
            err_new = norm(q_new)
            if err_new < err:
                break
            dq *= 0.5
        else:
            break
        q, err = q_new, err_new
    return q, err


def _null(problem: Problem, q: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
    J = problem.task.jacobian(problem.robot, q)
    v = np.linalg.svd(J)[2][-1]
    if previous is not None and v @ previous < 0:
        v = -v
    return v


def _wrap_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = (a - b + np.pi) % (2 * np.pi) - np.pi
    return np.linalg.norm(d, axis=-1)


def _inside(problem: Problem, q: np.ndarray) -> bool:
    lo, hi = problem.robot.limits.lower, problem.robot.limits.upper
    return bool(np.all(q >= lo) and np.all(q <= hi))


def trace(problem: Problem, seed: np.ndarray, max_steps: int = 4000) -> np.ndarray:
    """The curve (K, n) through ``seed`` in both directions until it closes or leaves the limits
    (only the points within the limits are returned)."""
    halves = []
    for sign in (1.0, -1.0):
        q, v = seed.copy(), None
        pts = []
        v = sign * _null(problem, q, None)
        for k in range(max_steps):
            q_new, err = _project(problem, q + STEP * v, 30)
            if err > 1e-10 or not _inside(problem, q_new):
                break
            v = _null(problem, q_new, v)
            q = q_new
            if k > 10 and _wrap_distance(q, seed) < 0.75 * STEP:
                return np.array([seed, *pts])  # closed: one direction covered it all
            pts.append(q)
        halves.append(pts)
    return np.array([*reversed(halves[1]), seed, *halves[0]])


def manifold(problem: Problem, seeds: int = 200, rng_seed: int = 0) -> list[np.ndarray]:
    """Every curve of the start value's self-motion manifold found from ``seeds`` projections."""
    rng = np.random.default_rng(rng_seed)
    lo, hi = problem.robot.limits.lower, problem.robot.limits.upper
    curves: list[np.ndarray] = []
    for _ in range(seeds):
        q, err = _project(problem, rng.uniform(lo, hi))
        if err > 1e-12 or not _inside(problem, q):
            continue
        if any(np.min(_wrap_distance(c, q)) < 5 * STEP for c in curves):
            continue
        curves.append(trace(problem, q))
    return curves


def uniform_starts(curves: list[np.ndarray], count: int = STARTS) -> np.ndarray:
    """``count`` points at equal arc length over all curves (count, n)."""
    lengths = [np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))])
               for c in curves]  # fmt: skip
    share = np.array([arc[-1] for arc in lengths]) * count / sum(arc[-1] for arc in lengths)
    k = np.floor(share).astype(int)
    k[np.argsort(k - share)[: count - int(k.sum())]] += 1  # largest remainders: exactly count
    out = []
    for c, arc, kk in zip(curves, lengths, k):
        s = np.arange(kk) * arc[-1] / max(kk, 1)
        out.append(np.array([np.interp(s, arc, c[:, j]) for j in range(c.shape[1])]).T)
    return np.vstack(out)


def lsv_guesses(problem: Problem, starts: np.ndarray, intervals: int) -> np.ndarray:
    """LSV trajectories (B, intervals + 1, n) from each start."""
    dt = problem.task.duration / (10 * intervals)
    settings = EngineSettings(
        dt=dt, feedback_gain=1.0 / dt, rules=(), indices=False, log_every=10, dynamics=False
    )
    return run_batch(problem.robot, LSV(), [problem.task] * len(starts), starts, settings).q


@dataclass(frozen=True)
class DenseReference:
    curves: list[np.ndarray]
    starts: np.ndarray
    outcomes: list[SolveOutcome]
    intervals: int
    time: float

    def feasible(self) -> np.ndarray:
        return np.array([o.converged and o.violation <= VIOLATION_TOL for o in self.outcomes])

    @property
    def best_objective(self) -> float:
        ok = self.feasible()
        return float(min(o.objective for o, k in zip(self.outcomes, ok) if k))


def dense_reference(
    problem: Problem, intervals: int, count: int = STARTS, processes: int = 2
) -> DenseReference:
    t0 = time.perf_counter()
    curves = manifold(problem)
    starts = uniform_starts(curves, count)
    guesses = lsv_guesses(problem, starts, intervals)
    finite = np.all(np.isfinite(guesses), axis=(1, 2))
    trans = Transcription(problem, intervals, options=IpoptOptions(tol=1e-10, max_iter=1000))
    outcomes = solve_many(trans, list(guesses[finite]), processes)
    return DenseReference(curves, starts, outcomes, intervals, time.perf_counter() - t0)
