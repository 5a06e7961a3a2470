"""A dense multi-start reference for the global planner on the planar 3R arm, built independently
of ikopt's candidate generator (``ikopt.planners.candidates``); used by tests/test_ibgkp.py and
scripts/reference/reference_dense.py.

Starts: the self-motion manifold of the task's start point x0 is parametrised in closed form.
With link lengths l1, l2, l3 [m] read from the Pinocchio model, the last link's absolute angle
phi [rad] fixes the wrist w = x0 - l3 (cos phi, sin phi); two-link inverse kinematics of w gives
the elbow angle q2 = +-acos((|w|^2 - l1^2 - l2^2) / (2 l1 l2)) (the two elbow branches), then
q1 = atan2(w) - atan2(l2 sin q2, l1 + l2 cos q2) and q3 = phi - q1 - q2 (relative angles). The
wrist is reachable for phi in alpha +- delta (alpha = atan2(x0), |w| <= l1 + l2), and the
branches meet at the ends of that interval (q2 = 0). One angle s in [0, 2 pi) runs once round the
closed curve: phi = alpha + delta cos s, elbow sign = sign(sin s). ``count`` starts are placed at
equal joint-space arc length along that curve (arc length of a 20001-point polyline), so both
branches and the folds are covered evenly; starts outside the problem's joint limits are dropped.

Guesses: from each start, two initial trajectories on a grid of N intervals: (1) LSV
(minimum-norm velocities, ikopt's local engine) integrated at dt = T / (10 N) with error feedback
K = 1/dt, every tenth node kept; (2) the last link's absolute angle held at the start's phi and
the start's elbow branch kept, two-link inverse kinematics at every node (the elbow cosine clipped
to [-1, 1] where the wrist would be out of reach), used only where it keeps the joint limits at
every node (on the validation line with Table 4-2's limits it never does: the elbow would have
to bend past 120 deg; on the small circles of cases 1e-3e it always does).

Solves, no candidate ranking and no clustering, every guess on its own (``Transcription`` of the
problem, Ipopt with exact derivatives, tol 1e-10, max_iter 1000):
* direct: one solve on the final grid (the planner's final interval count);
* coarse-then-final: one solve on a coarse grid (the planner's first-level count), then, where
  that converged, one solve on the final grid from the cubic spline (not-a-knot; periodic for
  cyclic problems) of the coarse solution. On the constrained lines (1b-1d) about half the starts
  lead to no motion that tracks the line within the joint limits; on the final grid Ipopt needs
  ~0.5 s per such start to report infeasibility (and ~0.7 s per feasible LSV guess on case 1d),
  against ~0.04 s on the coarse grid (measured under other jobs' load on this 2-core machine).
A final solve counts when Ipopt converged with constraint violation <= 1e-6.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ikopt.local.engine import EngineSettings, run_batch
from ikopt.local.methods import LSV
from ikopt.planners.ibgkp import solve_many
from ikopt.problem.problem import Problem
from ikopt.transcription.nlp import IpoptOptions, SolveOutcome, Transcription

#: Starts placed round the whole self-motion manifold before the joint-limit filter.
STARTS = 256
#: Feasibility threshold for a dense solve to count [constraint units].
VIOLATION_TOL = 1e-6


def link_lengths(problem: Problem) -> tuple[float, float, float]:
    """l1, l2, l3 [m] of a planar 3R arm from its Pinocchio model (joint and tip placements)."""
    robot = problem.robot
    model = robot.model
    if robot.nq != 3 or problem.task.start_value.shape != (2,):
        raise ValueError("the dense reference is for a planar 3R arm with an x-y task")
    l1 = float(np.linalg.norm(model.jointPlacements[2].translation))
    l2 = float(np.linalg.norm(model.jointPlacements[3].translation))
    l3 = float(np.linalg.norm(model.frames[robot.ee_id].placement.translation))
    return l1, l2, l3


def _wrap(q: np.ndarray) -> np.ndarray:
    return (q + np.pi) % (2 * np.pi) - np.pi


def two_link_ik(w: np.ndarray, phi: np.ndarray, elbow: np.ndarray, lengths) -> np.ndarray:
    """Relative joint angles (k, 3) [rad] putting the wrist at w (k, 2) [m] with elbow sign
    ``elbow`` (k,) and the last link at absolute angle phi (k,) [rad]."""
    l1, l2, _ = lengths
    c = np.clip((np.sum(w**2, axis=1) - l1**2 - l2**2) / (2 * l1 * l2), -1.0, 1.0)
    q2 = elbow * np.arccos(c)
    q1 = np.arctan2(w[:, 1], w[:, 0]) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    return _wrap(np.stack([q1, q2, phi - q1 - q2], axis=1))


def manifold(x0: np.ndarray, lengths, s: np.ndarray) -> np.ndarray:
    """Points (k, 3) [rad] of the self-motion manifold of x0 at curve parameters s (k,) [rad]."""
    l1, l2, l3 = lengths
    r0, alpha = float(np.linalg.norm(x0)), float(np.arctan2(x0[1], x0[0]))
    cos_delta = (r0**2 + l3**2 - (l1 + l2) ** 2) / (2 * l3 * r0)
    if not -1.0 < cos_delta < 1.0 or r0 < abs(l1 - l2) + l3:
        raise ValueError("the start point's self-motion manifold is not one short closed curve")
    phi = alpha + np.arccos(cos_delta) * np.cos(s)
    w = x0[None] - l3 * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    return two_link_ik(w, phi, np.where(np.sin(s) >= 0.0, 1.0, -1.0), lengths)


def uniform_starts(problem: Problem, count: int = STARTS) -> tuple[np.ndarray, np.ndarray]:
    """``count`` starts (count, 3) [rad] at equal arc length round the whole self-motion manifold
    of the task's start point, and a mask of those within the problem's joint limits."""
    x0, lengths = problem.task.start_value, link_lengths(problem)
    s = np.linspace(0.0, 2 * np.pi, 20001)
    Q = manifold(x0, lengths, s)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
    starts = manifold(x0, lengths, np.interp(np.arange(count) * arc[-1] / count, arc, s))
    box = problem.position_bounds()
    if box is None:
        return starts, np.ones(count, dtype=bool)
    lower, upper = box
    return starts, np.all((starts >= lower) & (starts <= upper), axis=1)


def lsv_guesses(problem: Problem, starts: np.ndarray, intervals: int) -> np.ndarray:
    """LSV trajectories from each start on the ``intervals`` grid (B, intervals + 1, 3) [rad]."""
    dt = problem.task.duration / (10 * intervals)
    settings = EngineSettings(
        dt=dt, feedback_gain=1.0 / dt, rules=(), indices=False, log_every=10, dynamics=False
    )
    run = run_batch(problem.robot, LSV(), [problem.task] * len(starts), starts, settings)
    return run.q


def fixed_orientation_guesses(problem: Problem, starts: np.ndarray, intervals: int) -> np.ndarray:
    """From each start, the last link's absolute angle and the elbow branch held while two-link
    inverse kinematics follows the path (B, intervals + 1, 3) [rad]."""
    lengths = link_lengths(problem)
    t = np.linspace(0.0, problem.task.duration, intervals + 1)
    x = problem.task.reference(t).value
    out = np.empty((len(starts), len(t), 3))
    for b, q in enumerate(starts):
        phi = np.full(len(t), np.sum(q))
        w = x - lengths[2] * np.stack([np.cos(phi), np.sin(phi)], axis=1)
        elbow = np.full(len(t), 1.0 if q[1] >= 0.0 else -1.0)
        out[b] = two_link_ik(w, phi, elbow, lengths)
    # keep each joint continuous along time (the wrap above may jump by 2 pi)
    return np.unwrap(out, axis=1)


def within_limits(problem: Problem, Q: np.ndarray) -> np.ndarray:
    """Whether each trajectory (B, nodes, 3) [rad] keeps the problem's joint limits everywhere."""
    box = problem.position_bounds()
    if box is None:
        return np.ones(len(Q), dtype=bool)
    lower, upper = box
    return np.all((lower <= Q) & (upper >= Q), axis=(1, 2))


@dataclass(frozen=True)
class DenseReference:
    """The dense multi-start: the starts kept by the joint limits; per guess its start index,
    family ('lsv' or 'fixed_phi'), coarse outcome (None when solved directly) and final outcome
    (None when the coarse solve failed); the grids and the wall time [s]."""

    starts: np.ndarray
    start_index: np.ndarray
    family: list[str]
    coarse: list[SolveOutcome | None]
    outcomes: list[SolveOutcome | None]
    coarse_intervals: int | None
    intervals: int
    time: float

    def feasible(self) -> np.ndarray:
        return np.array(
            [o is not None and o.converged and o.violation <= VIOLATION_TOL for o in self.outcomes]
        )

    @property
    def n_converged(self) -> int:
        return int(self.feasible().sum())

    def best(self) -> int:
        """Index of the guess whose final solve reached the lowest objective."""
        ok = self.feasible()
        if not ok.any():
            raise ValueError("no dense solve converged")
        obj = np.array([o.objective if k else np.inf for o, k in zip(self.outcomes, ok)])
        return int(np.argmin(obj))

    @property
    def best_objective(self) -> float:
        return self.outcomes[self.best()].objective


def _guesses(problem: Problem, starts: np.ndarray, intervals: int):
    """Both guess families on the ``intervals`` grid; fixed-phi guesses only where they keep the
    joint limits (elsewhere they start far outside the feasible set). Returns guesses, their start
    indices and families."""
    lsv = lsv_guesses(problem, starts, intervals)
    phi = fixed_orientation_guesses(problem, starts, intervals)
    keep = within_limits(problem, phi)
    guesses = np.concatenate([lsv, phi[keep]])
    index = np.concatenate([np.arange(len(starts)), np.flatnonzero(keep)])
    family = np.array(["lsv"] * len(starts) + ["fixed_phi"] * int(keep.sum()))
    finite = np.all(np.isfinite(guesses), axis=(1, 2))  # an LSV run may blow up at a singularity
    return guesses[finite], index[finite], family[finite].tolist()


def dense_reference(
    problem: Problem,
    intervals: int,
    coarse_intervals: int | None = None,
    count: int = STARTS,
    processes: int = 2,
) -> DenseReference:
    """Solve the problem's NLP on ``intervals`` steps from two guesses per start (module doc):
    directly, or (``coarse_intervals``) first on the coarse grid, then from the cubic spline of
    each feasible coarse solution on the final grid."""
    t0 = time.perf_counter()
    starts, keep = uniform_starts(problem, count)
    starts = starts[keep]
    options = IpoptOptions(tol=1e-10, max_iter=1000)
    final = Transcription(problem, intervals, options=options)
    if coarse_intervals is None:
        guesses, index, family = _guesses(problem, starts, intervals)
        outcomes = solve_many(final, list(guesses), processes)
        coarse: list[SolveOutcome | None] = [None] * len(outcomes)
    else:
        guesses, index, family = _guesses(problem, starts, coarse_intervals)
        trans = Transcription(problem, coarse_intervals, options=options)
        coarse = solve_many(trans, list(guesses), processes)
        ok = [o.converged and o.violation <= VIOLATION_TOL for o in coarse]
        bc = "periodic" if final.cyclic else "not-a-knot"
        refined = [
            CubicSpline(trans.t, o.Q, axis=0, bc_type=bc)(final.t) for o, k in zip(coarse, ok) if k
        ]
        solved = iter(solve_many(final, refined, processes))
        outcomes = [next(solved) if k else None for k in ok]
    return DenseReference(
        starts, index, family, coarse, outcomes, coarse_intervals, intervals,
        time.perf_counter() - t0,
    )  # fmt: skip
