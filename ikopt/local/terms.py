"""Batched evaluation of a robot's kinematic and dynamic terms: one CasADi ``map`` call per step
for a whole batch of configurations."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.model.robot import Robot


@dataclass(frozen=True)
class Terms:
    """Per batch element b: x (B, m) [m], J (B, m, n) [m/rad], Jdqd (B, m) [m/s^2],
    M (B, n, n) [kg m^2], n (B, n) [N m] (Coriolis, centrifugal and gravity)."""

    x: np.ndarray
    J: np.ndarray
    Jdqd: np.ndarray
    M: np.ndarray
    n: np.ndarray


class BatchTerms:
    """Evaluates :class:`Terms` for B configurations at once (``threads`` worker threads).
    With ``dynamics=False`` only x and J are computed (M is the identity, n and Jdqd zero)."""

    def __init__(self, robot: Robot, batch: int, threads: int = 1, dynamics: bool = True) -> None:
        S = robot.symbolic
        q = ca.SX.sym("q", robot.nq)
        qd = ca.SX.sym("qd", robot.nv)
        n = robot.nv
        outs = [S.fk(q), ca.vec(S.jacobian(q))]
        if dynamics:
            outs += [S.jdot_qd(q, qd), ca.vec(S.mass_matrix(q)), S.nonlinear(q, qd)]
        else:
            outs += [ca.SX.zeros(robot.m), ca.vec(ca.SX.eye(n)), ca.SX.zeros(n)]
        single = ca.Function(
            "local_terms", [q, qd], outs, ["q", "qd"], ["x", "J", "Jdqd", "M", "n"], {"cse": True}
        )
        self.robot = robot
        self.batch = batch
        self.single = single
        if batch == 1:
            self.fn = single
        elif threads > 1:
            self.fn = single.map(batch, "thread", threads)
        else:
            self.fn = single.map(batch, "serial")

    def __call__(self, q: np.ndarray, qd: np.ndarray) -> Terms:
        """Terms at configurations ``q`` (B, nq) [rad] and velocities ``qd`` (B, nv) [rad/s]."""
        B, m, n = q.shape[0], self.robot.m, self.robot.nv
        x, J, Jdqd, M, nle = (np.asarray(o) for o in self.fn(q.T, qd.T))
        # contiguous copies: numpy's matmul kernels depend on memory layout, and identical
        # layouts for every batch size keep batched and one-by-one runs bit-for-bit equal
        c = np.ascontiguousarray
        return Terms(
            x=c(x.T.reshape(B, m)),
            J=c(J.T.reshape(B, n, m).transpose(0, 2, 1)),
            Jdqd=c(Jdqd.T.reshape(B, m)),
            M=c(M.T.reshape(B, n, n).transpose(0, 2, 1)),
            n=c(nle.T.reshape(B, n)),
        )
