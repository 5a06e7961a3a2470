"""Candidate generation of the GKP (thesis §4.3.1-4.3.2): start configurations covering the whole
self-motion manifold of the start point, random SPD weights, weighted-pseudoinverse trajectories,
and their ranking by cost plus the joint-limit penalty of eq. 4-17.

Eq. 4-20's random null-space walk from one seed cannot leave the seed's branch of the manifold
(ERRATA.md: the planar arm's start point has two elbow branches). Start configurations are
therefore drawn by projecting random configurations (uniform in the joint box) onto
fk(q) = x0 with batched Gauss-Newton, then thinned to a well-spread set by farthest-point
selection. (Pairing each start with many random weights gives the candidates their variety,
where the thesis's walk moved each start a little along the manifold.)
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.local.engine import EngineSettings, run_batch
from ikopt.local.methods import WeightedPseudoinverse
from ikopt.model.robot import Robot
from ikopt.problem.problem import Problem


class _BatchKinematics:
    """fk and J of B configurations in one CasADi call."""

    def __init__(self, robot: Robot, batch: int) -> None:
        q = ca.SX.sym("q", robot.nq)
        f = ca.Function("kin", [q], [robot.symbolic.fk(q), ca.vec(robot.symbolic.jacobian(q))])
        self.fn = f.map(batch) if batch > 1 else f
        self.m, self.n = robot.m, robot.nv

    def __call__(self, Q: np.ndarray):
        x, J = self.fn(Q.T)
        B = Q.shape[0]
        return np.asarray(x).T.reshape(B, self.m), np.asarray(J).T.reshape(
            B, self.n, self.m
        ).transpose(0, 2, 1)


def joint_box(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """Sampling box [rad]: the problem's position limits, else the robot's, else [-pi, pi]."""
    robot, lim = problem.robot, problem.limits
    lo = lim.lower if lim.lower is not None else robot.limits.lower
    hi = lim.upper if lim.upper is not None else robot.limits.upper
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    return lo, hi


def project(kin: _BatchKinematics, Q: np.ndarray, x0: np.ndarray, iterations: int = 30):
    """Gauss-Newton projection of each row of Q onto fk(q) = x0; returns Q and the errors [m]."""
    for _ in range(iterations):
        x, J = kin(Q)
        e = x0 - x
        JJt = J @ np.swapaxes(J, 1, 2) + 1e-9 * np.eye(J.shape[1])
        step = (np.swapaxes(J, 1, 2) @ np.linalg.solve(JJt, e[..., None]))[..., 0]
        norm = np.linalg.norm(step, axis=1, keepdims=True)
        Q = Q + step * np.minimum(1.0, 0.5 / np.maximum(norm, 1e-300))
    x, _ = kin(Q)
    return Q, np.linalg.norm(x - x0, axis=1)


def farthest_points(points: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of ``count`` rows chosen greedily to be far from each other."""
    if len(points) <= count:
        return np.arange(len(points))
    chosen = [int(rng.integers(len(points)))]
    dist = np.linalg.norm(points - points[chosen[0]], axis=1)
    for _ in range(count - 1):
        k = int(np.argmax(dist))
        chosen.append(k)
        dist = np.minimum(dist, np.linalg.norm(points - points[k], axis=1))
    return np.array(chosen)


def start_configurations(
    problem: Problem, count: int, rng: np.random.Generator, oversample: int = 20
) -> np.ndarray:
    """``count`` configurations on the self-motion manifold of the task's start point, spread
    over all of it (every branch), within the sampling box (count, nq) [rad]."""
    robot = problem.robot
    x0 = problem.task.start
    lo, hi = joint_box(problem)
    B = count * oversample
    kin = _BatchKinematics(robot, B)
    Q = rng.uniform(lo, hi, size=(B, robot.nq))
    Q, err = project(kin, Q, x0)
    ok = (err < 1e-10) & np.all(lo - 1e-9 <= Q, axis=1) & np.all(hi + 1e-9 >= Q, axis=1)
    pool = Q[ok]
    if len(pool) == 0:
        seed = problem.seed_configuration
        return np.repeat(seed[None], count, axis=0)
    picked = pool[farthest_points(pool, count, rng)]
    if len(picked) < count:
        picked = picked[rng.integers(len(picked), size=count)]
    return picked


def random_spd(count: int, n: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` symmetric positive definite (n, n) matrices with eigenvalues uniform in (0, 1)
    and random orientation (QR of a Gaussian matrix)."""
    lam = rng.uniform(1e-3, 1.0, size=(count, n))
    A = rng.standard_normal((count, n, n))
    R, _ = np.linalg.qr(A)
    return R @ (lam[..., None] * np.swapaxes(R, 1, 2))


def limit_penalty(Q: np.ndarray, lo: np.ndarray, hi: np.ndarray, k_jl: float) -> np.ndarray:
    """Eq. 4-17: k_JL sum_t (1/2n) sum_j ((q_jt - mid_j)/(hi_j - lo_j))^2 for candidates (C, nodes, n)."""
    mid, span = 0.5 * (lo + hi), hi - lo
    z = (Q - mid) / span
    return k_jl * np.sum(z**2, axis=(1, 2)) / (2 * Q.shape[2])


def select(scores: np.ndarray, start_index: np.ndarray, count: int, stratified: bool) -> np.ndarray:
    """Indices of the candidates that go to the multi-start.

    ``stratified`` (the default): the best candidate of each start configuration, taking the
    starts in their farthest-point order (so the first ``count`` starts cover the whole
    self-motion manifold as evenly as ``count`` points can), then the second best of each, and
    so on. The multi-start then explores every basin of the manifold instead of ``count``
    near-copies of the best one. Otherwise the ``count`` best scores (thesis §4.3.1).
    """
    order = np.argsort(scores, kind="stable")
    order = order[np.isfinite(scores[order])]
    if not stratified:
        return order[:count]
    rank_in_start = np.zeros(len(order), dtype=int)
    seen: dict[int, int] = {}
    for pos, i in enumerate(order):
        s = int(start_index[i])
        rank_in_start[pos] = seen.get(s, 0)
        seen[s] = rank_in_start[pos] + 1
    picked = order[np.lexsort((start_index[order], rank_in_start))]
    return picked[:count]


@dataclass(frozen=True)
class Candidates:
    """Ranked candidate trajectories on the first-level grid: Q (C, nodes, nq) [rad], scores."""

    Q: np.ndarray
    score: np.ndarray
    starts: np.ndarray


def weighted_trajectories(
    problem: Problem, starts: np.ndarray, weights: np.ndarray, intervals: int, substeps: int
) -> np.ndarray:
    """Weighted-pseudoinverse trajectories (eq. 3-8) from each start with each weight, integrated
    at T / (intervals * substeps) with full error correction, sampled at the ``intervals`` grid."""
    robot = problem.robot
    B = len(weights)
    dt = problem.task.duration / (intervals * substeps)
    settings = EngineSettings(
        dt=dt, feedback_gain=1.0 / dt, rules=(), indices=False, log_every=substeps, dynamics=False
    )
    run = run_batch(robot, WeightedPseudoinverse(weights), [problem.task] * B, starts, settings)
    Q = run.q
    # a trajectory that failed (non-finite state) keeps its last finite configuration
    for b in np.flatnonzero(run.nodes < intervals * substeps + 1):
        last = max(0, (int(run.nodes[b]) - 1) // substeps)
        Q[b, last + 1 :] = Q[b, last]
    return Q
