"""Numeric inverse kinematics of the task position: damped Gauss-Newton with restarts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ikopt.model.robot import Robot


@dataclass(frozen=True)
class IkSolution:
    q: np.ndarray
    error: float  # [m] distance of fk(q) from the target
    converged: bool


def solve_position(
    robot: Robot,
    target: np.ndarray,
    q_guess: np.ndarray | None = None,
    restarts: int = 32,
    tol: float = 1e-10,
    respect_limits: bool = False,
    seed: int = 0,
) -> IkSolution:
    """A configuration whose end effector is at ``target`` [m], the closest found if unreachable.

    Starts from ``q_guess`` (or the neutral configuration), then from random configurations within
    the finite joint limits; returns as soon as one converges to ``tol`` [m].
    """
    rng = np.random.default_rng(seed)
    target = np.asarray(target, dtype=float)
    lo, hi = _sampling_box(robot)
    best = IkSolution(robot.neutral(), np.inf, False)
    starts = [robot.neutral() if q_guess is None else np.asarray(q_guess, dtype=float)]
    for k in range(restarts + 1):
        q0 = starts[0] if k == 0 else _random(robot, lo, hi, rng)
        sol = _newton(robot, target, q0, tol, lo if respect_limits else None, hi)
        if sol.error < best.error:
            best = sol
        if sol.converged:
            return sol
    return best


def _sampling_box(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    lo = np.where(np.isfinite(robot.limits.lower), robot.limits.lower, -np.pi)
    hi = np.where(np.isfinite(robot.limits.upper), robot.limits.upper, np.pi)
    return lo, hi


def _random(robot: Robot, lo, hi, rng) -> np.ndarray:
    if robot.nq != robot.nv:
        return pin.randomConfiguration(robot.model)
    return rng.uniform(lo, hi)


def _newton(robot: Robot, target, q, tol, lo, hi, iterations: int = 200) -> IkSolution:
    q = q.copy()
    damping = 1e-6
    for _ in range(iterations):
        e = target - robot.fk(q)
        err = float(np.linalg.norm(e))
        if err < tol:
            return IkSolution(q, err, True)
        J = robot.jacobian(q)
        dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(len(e)), e)
        step = 1.0
        while step > 1e-4:
            q_new = pin.integrate(robot.model, q, step * dq)
            if lo is not None:
                q_new = np.clip(q_new, lo, hi)
            if np.linalg.norm(target - robot.fk(q_new)) < err:
                break
            step *= 0.5
        else:
            damping = min(damping * 10, 1.0)
            continue
        q = q_new
    err = float(np.linalg.norm(target - robot.fk(q)))
    return IkSolution(q, err, err < tol)
