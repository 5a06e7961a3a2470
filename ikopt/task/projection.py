"""The one projection onto the path: Gauss-Newton steps that move configurations onto a task
value, batched (one mapped CasADi call per iteration for B configurations), and the inverse
kinematics built on it."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from ikopt.model.batch import BatchFunction
from ikopt.model.robot import Robot
from ikopt.task.base import Task


@functools.cache
def _identity(m: int) -> np.ndarray:
    """The m x m identity, made once (read-only: shared between calls)."""
    eye = np.eye(m)
    eye.flags.writeable = False
    return eye


def minimum_norm_step(J: np.ndarray, e: np.ndarray, regularization: float = 0.0) -> np.ndarray:
    """The minimum-norm dq with J dq = -e, batched over leading axes: J (..., m, n), e (..., m);
    ``regularization`` adds ``r I`` to J J^T (0 for the exact pseudoinverse)."""
    Jt = np.swapaxes(J, -1, -2)
    JJt = J @ Jt
    if regularization:
        JJt = JJt + regularization * _identity(J.shape[-2])
    return -(Jt @ np.linalg.solve(JJt, e[..., None]))[..., 0]


class BatchProjector:
    """Task errors and Jacobians of B configurations in one CasADi call, and the projection;
    ``compiled``: the per-configuration terms compiled to C through the cache
    (:class:`ikopt.model.batch.BatchFunction`)."""

    def __init__(self, robot: Robot, task: Task, batch: int, compiled: bool = False) -> None:
        fns = task.functions(robot)
        q, ref = ca.SX.sym("q", robot.nq), ca.SX.sym("ref", task.value_size)
        f = ca.Function(
            "projection_terms", [q, ref],
            [fns.error(q, ref), ca.vec(fns.jacobian(q))],  # densified by BatchFunction
            ["q", "ref"], ["e", "J"],
        )  # fmt: skip
        self.fn = BatchFunction(f, batch, compiled=compiled)
        self.robot, self.task, self.batch = robot, task, batch

    def terms(self, Q: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Errors (B, m) and Jacobians (B, m, nv) at Q (B, nq) against ``ref`` (value_size,) or
        (B, value_size)."""
        B, m, n = Q.shape[0], self.task.dim, self.robot.nv
        R = np.broadcast_to(np.asarray(ref, dtype=float), (B, self.task.value_size))
        e, J = self.fn(Q, R)
        return e, J.reshape(B, n, m).transpose(0, 2, 1)

    def __call__(
        self,
        Q: np.ndarray,
        ref: np.ndarray,
        iterations: int = 30,
        regularization: float = 1e-9,
        max_step: float = np.inf,
        tol: float = 0.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Project each row of Q (B, nq) onto the task value ``ref``: at most ``iterations``
        Gauss-Newton steps, each capped at ``max_step`` [rad], stopping once every error norm
        is below ``tol``. Returns the configurations and the final error norms."""
        Q = np.array(Q, dtype=float)
        for _ in range(iterations):
            e, J = self.terms(Q, ref)
            if tol > 0 and np.max(np.linalg.norm(e, axis=1)) < tol:
                return Q, np.linalg.norm(e, axis=1)
            step = minimum_norm_step(J, e, regularization)
            if np.isfinite(max_step):
                norm = np.linalg.norm(step, axis=1, keepdims=True)
                step = step * np.minimum(1.0, max_step / np.maximum(norm, 1e-300))
            Q = integrate(self.robot, Q, step)
        e, _ = self.terms(Q, ref)
        return Q, np.linalg.norm(e, axis=1)


def integrate(robot: Robot, Q: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Q (+) step on the configuration space, row by row (a plain sum when nq == nv)."""
    if robot.nq == robot.nv:
        return Q + step
    return np.array([pin.integrate(robot.model, q, s) for q, s in zip(Q, step)])


def gauss_newton(
    robot: Robot,
    task: Task,
    q: np.ndarray,
    ref: np.ndarray,
    iterations: int,
    regularization: float = 0.0,
    tol: float = 0.0,
) -> np.ndarray:
    """At most ``iterations`` minimum-norm Gauss-Newton steps of one configuration towards the
    task value ``ref`` with Pinocchio's numerics, stopping once the error norm is below ``tol``
    (no CasADi function to build: for the few steps on one configuration that the predictive
    methods' guesses and the variational manifold tracing take)."""
    q = np.array(q, dtype=float)
    for _ in range(iterations):
        e, J = task.error_and_jacobian(robot, q, ref)
        if tol > 0 and np.linalg.norm(e) < tol:
            break
        step = minimum_norm_step(J, e, regularization)
        q = integrate(robot, q[None], step[None])[0]
    return q


def project(
    robot: Robot, task: Task, q: np.ndarray, ref: np.ndarray, **options
) -> tuple[np.ndarray, float]:
    """One configuration ``q`` projected onto the task value ``ref`` (see
    :meth:`BatchProjector.__call__` for the options); returns it and its error norm."""
    Q, err = BatchProjector(robot, task, 1)(np.asarray(q, dtype=float)[None], ref, **options)
    return Q[0], float(err[0])


@dataclass(frozen=True)
class IkSolution:
    """q [rad]; error: the error norm against the target; converged: below the tolerance."""

    q: np.ndarray
    error: float
    converged: bool


def solve_ik(
    robot: Robot,
    task: Task,
    target: np.ndarray,
    q_guess: np.ndarray | None = None,
    restarts: int = 32,
    tol: float = 1e-10,
    respect_limits: bool = False,
    seed: int = 0,
) -> IkSolution:
    """A configuration whose task value is ``target``, the closest found if unreachable.

    Damped Gauss-Newton with a backtracking line search from ``q_guess`` (or the neutral
    configuration), then from random configurations within the finite joint limits; returns as
    soon as one converges to ``tol`` (the error norm's units).
    """
    rng = np.random.default_rng(seed)
    target = np.asarray(target, dtype=float)
    lo, hi = sampling_box(robot)
    best = IkSolution(robot.neutral(), np.inf, False)
    starts = [robot.neutral() if q_guess is None else np.asarray(q_guess, dtype=float)]
    for k in range(restarts + 1):
        q0 = starts[0] if k == 0 else _random(robot, lo, hi, rng)
        sol = _newton(robot, task, target, q0, tol, lo if respect_limits else None, hi)
        if sol.error < best.error:
            best = sol
        if sol.converged:
            return sol
    return best


def sampling_box(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """The robot's finite joint limits, [-pi, pi] where a joint has none [rad]."""
    lo = np.where(np.isfinite(robot.limits.lower), robot.limits.lower, -np.pi)
    hi = np.where(np.isfinite(robot.limits.upper), robot.limits.upper, np.pi)
    return lo, hi


def _random(robot: Robot, lo, hi, rng) -> np.ndarray:
    if robot.nq != robot.nv:
        return pin.randomConfiguration(robot.model)
    return rng.uniform(lo, hi)


def _newton(robot, task, target, q, tol, lo, hi, iterations: int = 200) -> IkSolution:
    q = q.copy()
    damping = 1e-6

    def err_of(qq):
        return float(np.linalg.norm(task.error(robot, qq, target)))

    for _ in range(iterations):
        e = task.error(robot, q, target)
        err = float(np.linalg.norm(e))
        if err < tol:
            return IkSolution(q, err, True)
        dq = minimum_norm_step(task.jacobian(robot, q), e, damping)
        step = 1.0
        while step > 1e-4:
            q_new = pin.integrate(robot.model, q, step * dq)
            if lo is not None:
                q_new = np.clip(q_new, lo, hi)
            if err_of(q_new) < err:
                break
            step *= 0.5
        else:
            damping = min(damping * 10, 1.0)
            continue
        q = q_new
    err = err_of(q)
    return IkSolution(q, err, err < tol)
