"""Candidate generation of the GKP (thesis §4.3.1-4.3.2): start configurations covering the whole
self-motion manifold of the start point, random SPD weights, weighted-pseudoinverse trajectories,
and their ranking by cost plus the joint-limit penalty of eq. 4-17.

Eq. 4-20's random null-space walk from one seed cannot leave the seed's branch of the manifold
(ERRATA.md: the planar arm's start point has two elbow branches). Start configurations are
therefore drawn by projecting random configurations (uniform in the joint box) onto
fk(q) = x0 with batched Gauss-Newton, then thinned to a well-spread set by farthest-point
selection. (Pairing each start with many random weights gives the candidates their variety,
where the thesis's walk moved each start a little along the manifold.) Revolute joints whose
range spans more than 2 pi are sampled and kept in one turn: their 2 pi copies are the same
configurations, and spreading the starts over copies would thin out the physical manifold.

With a fixed end configuration q_T (:class:`~ikopt.problem.FinalCondition`) the rollouts end
anywhere on the end's self-motion manifold: :func:`blend_to_end` bends them onto q_T, adding
the offset to q_T in a smoothstep over the whole motion (the start and its rest kept), and
:func:`project_onto_path` puts the bent nodes back on the path (IBGKP's ``end_guess``: half
its runs from such guesses, half from rollouts as they are; BENCHMARKS.md compares them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ikopt.local.engine import weighted_rollouts
from ikopt.problem.problem import Problem
from ikopt.task.projection import BatchProjector, integrate


def joint_box(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """Sampling box [rad]: the problem's position limits, else the robot's, else [-pi, pi]."""
    robot, box = problem.robot, problem.position_bounds()
    lo, hi = box if box is not None else (robot.limits.lower, robot.limits.upper)
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    return lo, hi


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


def canonical_box(robot, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The sampling box with every revolute joint whose range spans more than 2 pi (the UR5's
    +-2 pi) cut to one turn about the middle of its range: q and q + 2 pi are one joint position,
    so each configuration is drawn once instead of in several copies."""
    wide = robot.angle_coordinates & (hi - lo > 2 * np.pi)
    mid = 0.5 * (lo + hi)
    return np.where(wide, mid - np.pi, lo), np.where(wide, mid + np.pi, hi)


def canonical(robot, Q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Q (B, nq) with those wide revolute joints wrapped into their one turn (module doc)."""
    slo, _ = canonical_box(robot, lo, hi)
    wide = robot.angle_coordinates & (hi - lo > 2 * np.pi)
    Q = np.array(Q, dtype=float)
    Q[:, wide] = slo[wide] + (Q[:, wide] - slo[wide]) % (2 * np.pi)
    return Q


def start_configurations(
    problem: Problem, count: int, rng: np.random.Generator, oversample: int = 20
) -> np.ndarray:
    """``count`` configurations on the self-motion manifold of the task's start point, spread
    over all of it (every branch), within the sampling box (count, nq) [rad]."""
    robot = problem.robot
    x0 = problem.task.start_value
    lo, hi = joint_box(problem)
    B = count * oversample
    projector = BatchProjector(robot, problem.task, B, compiled=True)
    slo, shi = canonical_box(robot, lo, hi)
    Q = rng.uniform(slo, shi, size=(B, robot.nq))
    Q, err = projector(Q, x0, iterations=30, regularization=1e-9, max_step=0.5)
    Q = canonical(robot, Q, lo, hi)
    ok = (err < 1e-10) & np.all(lo - 1e-9 <= Q, axis=1) & np.all(hi + 1e-9 >= Q, axis=1)
    pool = Q[ok]
    if len(pool) == 0:
        seed = problem.seed_configuration
        return np.repeat(seed[None], count, axis=0)
    picked = pool[farthest_points(pool, count, rng)]
    if len(picked) < count:
        picked = picked[rng.integers(len(picked), size=count)]
    return picked


def limit_penalty(Q: np.ndarray, lo: np.ndarray, hi: np.ndarray, k_jl: float) -> np.ndarray:
    """Eq. 4-17: k_JL sum_t (1/2n) sum_j ((q_jt - mid_j)/(hi_j - lo_j))^2 for candidates (C, nodes, n)."""
    mid, span = 0.5 * (lo + hi), hi - lo
    z = (Q - mid) / span
    return k_jl * np.sum(z**2, axis=(1, 2)) / (2 * Q.shape[2])


def collision_penalty(problem: Problem, Q: np.ndarray, scale: float) -> np.ndarray:
    """Collision penalty of candidates Q (C, nodes, nq): 0 for a candidate that keeps the
    clearance margin at every node (or when the problem has no obstacles), else
    ``scale`` (1 + depth / 0.01 m), depth [m] the summed largest shortfall below the margin over
    the nodes, so the multi-start takes collision-free candidates first where they exist."""
    clearance = problem.constraint("clearance")
    if clearance is None or len(Q) == 0:
        return np.zeros(len(Q))
    depth = np.full(len(Q), np.inf)
    finite = np.all(np.isfinite(Q), axis=(1, 2))
    if finite.any():
        depth[finite] = clearance.penetration(problem.robot, Q[finite])
    return np.where(depth > 0, scale * (1.0 + depth / 0.01), 0.0)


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
    dt = problem.task.duration / (intervals * substeps)
    run = weighted_rollouts(problem.robot, [problem.task] * len(weights), starts, weights, dt,
                            substeps, compiled=True)  # fmt: skip
    Q = run.q
    # a trajectory that failed (non-finite state) keeps its last finite configuration
    for b in np.flatnonzero(run.nodes < intervals * substeps + 1):
        last = max(0, (int(run.nodes[b]) - 1) // substeps)
        Q[b, last + 1 :] = Q[b, last]
    return Q


def smoothstep(x: np.ndarray) -> np.ndarray:
    """3 x^2 - 2 x^3: 0 at x = 0 and 1 at x = 1, with zero slope at both."""
    return x * x * (3.0 - 2.0 * x)


def blend_to_end(problem: Problem, Q: np.ndarray) -> np.ndarray:
    """Candidates Q (C, nodes, nq) [rad] bent onto the problem's fixed end configuration q_T:
    node k moves by w_k (q_T (-) q_N), w_k = smoothstep(k / N), so the first node (and a rest
    start's zero velocity) stays and the last one is q_T exactly. The bent nodes leave the path
    by up to the task Jacobian times the offset: :func:`project_onto_path` puts them back."""
    robot, q_end = problem.robot, problem.final.configuration
    C, nodes, nq = Q.shape
    w = smoothstep(np.linspace(0.0, 1.0, nodes))
    if robot.nq == robot.nv:
        return Q + w[None, :, None] * (q_end - Q[:, -1])[:, None, :]
    import pinocchio as pin

    d = np.array([pin.difference(robot.model, q, q_end) for q in Q[:, -1]])  # (C, nv)
    steps = (w[None, :, None] * d[:, None, :]).reshape(C * nodes, -1)
    out = integrate(robot, Q.reshape(C * nodes, nq), steps).reshape(C, nodes, nq)
    out[:, -1] = q_end
    return out


def project_onto_path(problem: Problem, Q: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Trajectories Q (C, nodes, nq) [rad] on the grid ``t`` [s] with their inner nodes
    projected onto the path's reference at their times (one batch of Gauss-Newton steps, at
    most 30, each capped at 0.5 rad); a node whose error the projection did not reduce keeps
    its configuration. The first and last nodes are left as they are (the boundary
    conditions)."""
    C, nodes, nq = Q.shape
    if nodes <= 2 or C == 0:
        return Q
    task = problem.task
    inner = Q[:, 1:-1].reshape(-1, nq)
    ref = np.tile(task.reference(t[1:-1]).value, (C, 1))
    projector = BatchProjector(problem.robot, task, len(inner))
    before = np.linalg.norm(projector.terms(inner, ref)[0], axis=1)
    moved, after = projector(inner, ref, iterations=30, regularization=1e-9, max_step=0.5,
                             tol=1e-12)  # fmt: skip
    keep = np.where((after < before)[:, None], moved, inner)
    out = Q.copy()
    out[:, 1:-1] = keep.reshape(C, nodes - 2, nq)
    return out
