"""Obstacle avoidance for the velocity-level local methods: a task-priority secondary velocity
that pushes the robot away from its nearest obstacle inside the primary task's null space
(Nakamura, Hanafusa and Yoshikawa's task priority), and the clearance terms of the
``collision`` stop rule.

At each step, with d (rows,) [m] the scene's signed distances (:meth:`ikopt.scene.Scene.rows`,
one per primitive-obstacle pair or per ball of a chain) and k the nearest row, the secondary
task is the scalar distance d_k with Jacobian g = dd_k/dq (1, n) [m/rad]. When d_k is below the
activation distance d_act [m], its rate must not fall below

    ddot_min = gain (target - d_k)   [m/s], gain [1/s], target [m] (the scene's margin),

a velocity damper: far from the obstacle the arm may approach at up to gain (d_k - target),
the allowed approach speed falls linearly to zero at the target, and below the target the
distance must grow at gain (target - d_k). The primary solution qd_p (the method's own: LSV,
LMKE, ...) is corrected by

    qd = qd_p + w^T / (w w^T + DAMPING^2) max(ddot_min - g qd_p, 0),   w = g P,

with P = I - J+ J the orthogonal projector onto the null space of the task Jacobian J: the
correction lies in that null space, so the end-effector velocity J qd is that of the primary
solution (the path stays exact), and it is one-sided: it only acts where the primary motion
approaches faster than ddot_min allows and never pulls towards the obstacle. Outside d_act no
correction is made; the push is continuous across d_act while the primary approach speed there
stays below gain (d_act - target), so choose gain (d_act - target) above the expected approach
speed. ``DAMPING`` keeps the step finite where the null space has no lever on d_k (w = 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

#: Damping [m/rad] of the one-row secondary pseudoinverse w^T / (w w^T + DAMPING^2).
DAMPING = 1e-3


@dataclass(frozen=True)
class AvoidanceSettings:
    """gain [1/s] of the least distance rate gain (target - d); activation distance d_act
    [m]; target distance [m] (the scene's margin)."""

    gain: float
    distance: float
    target: float = 0.0


class ClearanceTerms:
    """The scene's distance rows d (B, rows) [m] and their Jacobians (B, rows, n) [m/rad] for a
    batch of configurations (one CasADi ``map`` call)."""

    def __init__(self, robot, scene, batch: int, jacobians: bool = True) -> None:
        fn = scene.function(robot)
        q = ca.SX.sym("q", robot.nq)
        d = fn(q)
        outs = [d, ca.densify(ca.jacobian(d, q))] if jacobians else [d]
        single = ca.Function("clearance_terms", [q], outs)
        self.fn = single if batch == 1 else single.map(batch, "serial")
        self.rows, self.n, self.jacobians = d.shape[0], robot.nv, jacobians

    def __call__(self, q: np.ndarray):
        """(d (B, rows) [m], G (B, rows, n) [m/rad] or None) at configurations q (B, nq)."""
        B = q.shape[0]
        out = self.fn(np.asarray(q, dtype=float).T)
        out = out if isinstance(out, (list, tuple)) else [out]
        d = np.asarray(out[0]).T.reshape(B, self.rows)
        if not self.jacobians:
            return d, None
        # the mapped Jacobian stacks the B (rows, n) blocks side by side
        G = np.asarray(out[1]).reshape(self.rows, B, self.n).transpose(1, 0, 2)
        return d, np.ascontiguousarray(G)


def avoidance_velocity(J, qd_p, d, G, s: AvoidanceSettings) -> np.ndarray:
    """The corrected joint velocities (B, n) [rad/s] of the module docstring from the task
    Jacobians J (B, m, n), the primary solution qd_p (B, n) [rad/s], the distances d (B, rows)
    [m] and their Jacobians G (B, rows, n) [m/rad]."""
    B = len(qd_p)
    k = np.argmin(d, axis=1)
    dk = d[np.arange(B), k]
    active = dk < s.distance
    if not active.any():
        return qd_p
    g = G[np.arange(B), k]  # (B, n)
    P = np.eye(J.shape[2]) - np.linalg.pinv(J) @ J
    w = (P @ g[..., None])[..., 0]  # P symmetric: (g P)^T = P g
    rate = s.gain * (s.target - dk) - np.einsum("bi,bi->b", g, qd_p)
    rate = np.where(active, np.maximum(rate, 0.0), 0.0)
    scale = rate / (np.einsum("bi,bi->b", w, w) + DAMPING**2)
    return qd_p + scale[:, None] * w
