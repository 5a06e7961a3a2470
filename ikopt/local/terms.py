"""Batched evaluation of a robot's kinematic and dynamic terms: one CasADi ``map`` call per step
for a whole batch of configurations."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.model.batch import BatchFunction
from ikopt.model.robot import Robot
from ikopt.task.base import Task


@dataclass(frozen=True)
class Terms:
    """Per batch element b: x (B, value_size) task values, J (B, m, n) task Jacobians,
    Jdqd (B, m) drifts (for position tasks [m], [m/rad], [m/s^2]),
    M (B, n, n) [kg m^2], n (B, n) [N m] (Coriolis, centrifugal and gravity); ``JT`` the
    transposed Jacobians (B, n, m) in contiguous storage when at hand (None: transpose J)."""

    x: np.ndarray
    J: np.ndarray
    Jdqd: np.ndarray
    M: np.ndarray
    n: np.ndarray
    JT: np.ndarray | None = None

    def transposed_jacobian(self) -> np.ndarray:
        """J^T (B, n, m): ``JT`` when given (a matmul with contiguous storage gives the same
        numbers as with the transposed view, 2.3-2.7x faster), else a view of J."""
        return self.JT if self.JT is not None else np.swapaxes(self.J, 1, 2)


class BatchTerms:
    """Evaluates :class:`Terms` for B configurations at once (``threads`` worker threads).
    With ``dynamics=False`` only x and J are computed (M is the identity, n and Jdqd zero).
    ``compiled``: the per-configuration function compiled to C through the cache
    (:class:`ikopt.model.batch.BatchFunction`)."""

    def __init__(
        self,
        robot: Robot,
        task: Task,
        batch: int,
        threads: int = 1,
        dynamics: bool = True,
        compiled: bool = False,
    ) -> None:
        S, T = robot.symbolic, task.functions(robot)
        q = ca.SX.sym("q", robot.nq)
        qd = ca.SX.sym("qd", robot.nv)
        n, m = robot.nv, task.dim
        outs = [T.value(q), ca.vec(T.jacobian(q))]
        if dynamics:
            outs += [T.drift(q, qd), ca.vec(S.mass_matrix(q)), S.nonlinear(q, qd)]
        else:
            outs += [ca.SX.zeros(m), ca.vec(ca.SX.eye(n)), ca.SX.zeros(n)]
        outs = [ca.densify(o) for o in outs]  # the buffer below writes dense storage
        single = ca.Function(
            "local_terms", [q, qd], outs, ["q", "qd"], ["x", "J", "Jdqd", "M", "n"], {"cse": True}
        )
        self.robot, self.task = robot, task
        self.batch = batch
        self.single = single
        self._fn = BatchFunction(single, batch, threads, compiled)

    def __call__(self, q: np.ndarray, qd: np.ndarray) -> Terms:
        """Terms at configurations ``q`` (B, nq) [rad] and velocities ``qd`` (B, nv) [rad/s],
        in one mapped call (:class:`ikopt.model.batch.BatchFunction`)."""
        B, m, n = q.shape[0], self.task.dim, self.robot.nv
        x, J, Jdqd, M, nle = self._fn(q, qd)
        # contiguous copies: numpy's matmul kernels depend on memory layout, and identical
        # layouts for every batch size keep batched and one-by-one runs bit-for-bit equal
        c = np.ascontiguousarray
        JT = J.reshape(B, n, m)  # the column-major Jacobians are the transposes, contiguous
        return Terms(
            x=x,
            J=c(JT.transpose(0, 2, 1)),
            Jdqd=Jdqd,
            M=c(M.reshape(B, n, n).transpose(0, 2, 1)),
            n=nle,
            JT=JT,
        )
