"""Local redundancy resolution: the :class:`LocalMethod` interface and LSV, LMKE, LSE and the
weighted pseudoinverse, each with an optional damped-least-squares term, on batches.

All arrays carry a leading batch axis B: J (B, m, n) [m/rad], M (B, n, n) [kg m^2], task
velocities v (B, m) [m/s], task accelerations a (B, m) [m/s^2].
"""

from __future__ import annotations

import contextlib
from abc import ABC, abstractmethod
from enum import Enum

import casadi as ca
import numpy as np

from ikopt.local.terms import Terms


class Level(Enum):
    VELOCITY = "velocity"  # returns qd; positions by Euler (eq. 3-19)
    ACCELERATION = "acceleration"  # returns qdd; velocities then positions by Euler


def batched_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve A x = b for each batch element; a singular element gives NaN (not an exception)."""
    try:
        return np.linalg.solve(A, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full(b.shape, np.nan)
        for i in range(A.shape[0]):
            with contextlib.suppress(np.linalg.LinAlgError):
                out[i] = np.linalg.solve(A[i], b[i])
        return out


def gram_solve(J, Winv_JT, v, damping: float):
    """The weighted minimum-norm solution W^-1 J^T (J W^-1 J^T + damping^2 I)^-1 v of J qd = v
    for a batch (B, m, n) of Jacobians J, given W^-1 J^T (B, n, m) and the task rates v (B, m)
    (e.g. [m/s]); ``damping`` [m/rad] (0: exact). A singular Gram matrix gives NaN rows."""
    G = J @ Winv_JT
    if damping:
        G = G + damping**2 * np.eye(J.shape[1])
    return (Winv_JT @ batched_solve(G, v)[..., None])[..., 0]


def lu_solve_sx(A, b):
    """A x = b for one square CasADi matrix A (n, n) and right-hand sides b (n, k): LU with
    partial pivoting (the largest pivot of each column, the first of equals, swapped in by
    ``if_else``; rows scaled by the pivot's reciprocal), then back substitution, the steps of
    LAPACK's getrf/getrs that :func:`batched_solve` calls (rounding within a few ulps of it,
    not bit for bit: its kernels fuse multiply-adds). A singular A gives inf or NaN."""
    n = A.shape[0]
    a = [[A[i, j] for j in range(n)] for i in range(n)]
    r = [b[i, :] for i in range(n)]
    for j in range(n):
        for i in range(j + 1, n):
            swap = ca.fabs(a[i][j]) > ca.fabs(a[j][j])
            for k in range(j, n):
                a[i][k], a[j][k] = ca.if_else(swap, a[j][k], a[i][k]), ca.if_else(swap, a[i][k], a[j][k])
            r[i], r[j] = ca.if_else(swap, r[j], r[i]), ca.if_else(swap, r[i], r[j])
        inv = 1 / a[j][j]
        for i in range(j + 1, n):
            factor = a[i][j] * inv
            for k in range(j + 1, n):
                a[i][k] = a[i][k] - factor * a[j][k]
            r[i] = r[i] - factor * r[j]
    x = [None] * n
    for i in reversed(range(n)):
        s = r[i]
        for k in range(n - 1, i, -1):
            s = s - a[i][k] * x[k]
        x[i] = s / a[i][i]
    return ca.vertcat(*x)


def gram_solve_sx(J, Winv_JT, v, damping: float):
    """:func:`gram_solve` of one configuration in CasADi symbols (J (m, n), W^-1 J^T (n, m),
    v (m, 1)): the compiled march's twin (a singular Gram matrix gives NaN)."""
    G = J @ Winv_JT
    if damping:
        G = G + damping**2 * ca.SX.eye(J.shape[0])
    return Winv_JT @ lu_solve_sx(G, v)


class LocalMethod(ABC):
    """A local redundancy resolution scheme; ``damping`` [m/rad] adds the damped-least-squares
    term damping^2 I to the task-space Gram matrix (0 = exact, the thesis's methods)."""

    name: str = ""
    level: Level = Level.VELOCITY

    def __init__(self, damping: float = 0.0) -> None:
        self.damping = float(damping)

    def joint_velocity(self, terms: Terms, v: np.ndarray, secondary=None) -> np.ndarray:
        """Joint velocities [rad/s] realising task velocities ``v`` [m/s]."""
        raise NotImplementedError(f"{self.name} is not a velocity-level method")

    def joint_acceleration(self, terms: Terms, qd: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Joint accelerations [rad/s^2] with J qdd = a, ``a`` = task acceleration - Jdot qd."""
        raise NotImplementedError(f"{self.name} is not an acceleration-level method")

    #: The same solution for one configuration in CasADi symbols, for the compiled march
    #: (:mod:`ikopt.local.compiled_march`): ``symbolic(J, M, nle, rate)`` with J (m, n), M (n, n),
    #: the bias torques nle (n, 1) [N m] and the task rate (m, 1) of the method's level (v [m/s]
    #: or a [m/s^2]); None: the method has no twin and runs on the stepped march only.
    symbolic = None


class VelocityMethod(LocalMethod):
    level = Level.VELOCITY

    @abstractmethod
    def joint_velocity(self, terms: Terms, v: np.ndarray, secondary=None) -> np.ndarray: ...


class LSV(VelocityMethod):
    """Least squares on velocities: qd = J+ v + (I - J+ J) qd0 (eqs. 3-9, 3-12)."""

    name = "lsv"

    def joint_velocity(self, terms, v, secondary=None):
        J = terms.J
        JT = np.swapaxes(J, 1, 2)
        qd = gram_solve(J, JT, v, self.damping)
        if secondary is not None:
            qd = qd + self.null_space(J, secondary)
        return qd

    def null_space(self, J: np.ndarray, qd0: np.ndarray) -> np.ndarray:
        """(I - J+ J) qd0 with the exact (SVD) pseudoinverse: changes no end-effector velocity,
        also at a singular J."""
        return qd0 - (np.linalg.pinv(J) @ (J @ qd0[..., None]))[..., 0]

    def symbolic(self, J, M, nle, v):
        """:meth:`joint_velocity` (without a secondary task) in CasADi symbols."""
        return gram_solve_sx(J, J.T, v, self.damping)


class WeightedPseudoinverse(VelocityMethod):
    """qd = W^-1 J^T (J W^-1 J^T)^-1 v for a constant weight W (eq. 3-8), (n, n) or (B, n, n)."""

    name = "weighted"

    def __init__(self, W: np.ndarray, damping: float = 0.0) -> None:
        super().__init__(damping)
        self.W = np.asarray(W, dtype=float)
        # W is constant: invert it once (a batched solve per step cost 2.8 us per element)
        self.W_inv = np.linalg.inv(self.W)

    def joint_velocity(self, terms, v, secondary=None):
        J = terms.J
        Winv_JT = self.W_inv @ terms.transposed_jacobian()
        return gram_solve(J, Winv_JT, v, self.damping)


class LMKE(VelocityMethod):
    """Local minimisation of kinetic energy: qd = M^-1 J^T (J M^-1 J^T)^-1 v (eq. 5-1)."""

    name = "lmke"

    def joint_velocity(self, terms, v, secondary=None):
        J = terms.J
        Minv_JT = np.linalg.solve(terms.M, np.swapaxes(J, 1, 2))
        return gram_solve(J, Minv_JT, v, self.damping)

    def symbolic(self, J, M, nle, v):
        """:meth:`joint_velocity` in CasADi symbols."""
        return gram_solve_sx(J, lu_solve_sx(M, J.T), v, self.damping)


class LSE(LocalMethod):
    """Least squares with equality constraints (eq. 5-4 as corrected in ERRATA.md): the joint
    accelerations minimising ||M qdd + n|| subject to J qdd = a.

    Solved from the KKT system [[M^T M, J^T], [J, -damping^2 I]] [qdd; mu] = [-M^T n; a],
    which for damping 0 equals J+ a - [M (I - J+ J)]+ (M J+ a + n) without a rank-deficient
    pseudoinverse; with damping > 0 it minimises ||M qdd + n||^2 + ||J qdd - a||^2 / damping^2,
    finite at singularities.
    """

    name = "lse"
    level = Level.ACCELERATION

    def joint_acceleration(self, terms, qd, a):
        M, J, n = terms.M, terms.J, terms.n
        B, m, nv = J.shape
        MT = np.swapaxes(M, 1, 2)
        K = np.zeros((B, nv + m, nv + m))
        K[:, :nv, :nv] = MT @ M
        K[:, :nv, nv:] = np.swapaxes(J, 1, 2)
        K[:, nv:, :nv] = J
        if self.damping:
            K[:, nv:, nv:] = -(self.damping**2) * np.eye(m)
        rhs = np.concatenate([-(MT @ n[..., None])[..., 0], a], axis=1)
        return batched_solve(K, rhs)[:, :nv]

    def symbolic(self, J, M, nle, a):
        """:meth:`joint_acceleration` in CasADi symbols (the same KKT system)."""
        m, nv = J.shape
        corner = -(self.damping**2) * ca.SX.eye(m) if self.damping else ca.SX.zeros(m, m)
        K = ca.blockcat([[M.T @ M, J.T], [J, corner]])
        return lu_solve_sx(K, ca.vertcat(-(M.T @ nle), a))[:nv]


METHODS: dict[str, type[LocalMethod]] = {"lsv": LSV, "lmke": LMKE, "lse": LSE}


def random_spd(count: int, n: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` symmetric positive definite (n, n) weights for :class:`WeightedPseudoinverse`,
    eigenvalues uniform in (1e-3, 1) and random orientation (QR of a Gaussian matrix): IBGKP's
    GKP candidates and pmke_global's first-prediction rollouts."""
    lam = rng.uniform(1e-3, 1.0, size=(count, n))
    A = rng.standard_normal((count, n, n))
    R, _ = np.linalg.qr(A)
    return R @ (lam[..., None] * np.swapaxes(R, 1, 2))
