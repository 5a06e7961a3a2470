"""SO(3) numerics for orientation tasks: the logarithm and exponential, numerically (numpy,
batched, equal to Pinocchio's ``log3``/``exp3``) and symbolically (CasADi SX, smooth, with
finite exact derivatives at the identity), and the conversions of orientation inputs
(quaternions, roll-pitch-yaw).

The logarithm of a rotation R with angle theta < pi is

    log3(R) = g(x) / 2 * vee(R - R^T),   x = 1 - cos(theta) = (3 - trace R) / 2,
    g(x) = theta / sin(theta) = acos(1 - x) / sqrt(2 x - x^2),

where vee([w]x) = w. g is analytic at x = 0 (the identity): g(x) = 1 + x/3 + 2x^2/15 +
2x^3/35 + 8x^4/315 + O(x^5) (the series of acos(1-x)/sqrt(2x-x^2), derived in this module's
test). Both logs use that polynomial below ``TAYLOR_BELOW`` = 1e-3 (theta < 0.045 rad; the
first term left out is 8 x^5 / 693 < 2e-17, where the closed form loses ~1e-13 to the rounding
of 1 - x) and the closed form above, each branch evaluated on an argument clamped to its own
range, so that values and exact derivatives are finite everywhere (CasADi's ``if_else``
differentiates both branches). At theta = pi the logarithm is not unique (the cut locus); the
numeric version falls back to Pinocchio there, the symbolic one is meant for errors well below
pi (tracking errors, and projections whose steps it only has to point downhill).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

#: Below this x = 1 - cos(theta) the symbolic log uses the Taylor polynomial of g.
TAYLOR_BELOW = 1e-3
#: Taylor coefficients of g(x) = theta / sin(theta) in x = 1 - cos(theta).
G_SERIES = (1.0, 1.0 / 3.0, 2.0 / 15.0, 2.0 / 35.0, 8.0 / 315.0)
#: Numerically, angles closer to pi than this [rad] are left to Pinocchio's log3.
NEAR_PI = 0.1


def vee(A: np.ndarray) -> np.ndarray:
    """(A32 - A23, A13 - A31, A21 - A12) (..., 3) of matrices A (..., 3, 3): twice the axial
    vector of A's skew part, vee(A - A^T)."""
    return np.stack(
        [A[..., 2, 1] - A[..., 1, 2], A[..., 0, 2] - A[..., 2, 0], A[..., 1, 0] - A[..., 0, 1]],
        axis=-1,
    )


def skew(w: np.ndarray) -> np.ndarray:
    """Cross-product matrices (..., 3, 3) of vectors w (..., 3)."""
    w = np.asarray(w, dtype=float)
    z = np.zeros(w.shape[:-1])
    return np.stack(
        [
            np.stack([z, -w[..., 2], w[..., 1]], axis=-1),
            np.stack([w[..., 2], z, -w[..., 0]], axis=-1),
            np.stack([-w[..., 1], w[..., 0], z], axis=-1),
        ],
        axis=-2,
    )


def theta_over_sin(x: np.ndarray) -> np.ndarray:
    """g(x) = theta / sin(theta) of x = 1 - cos(theta) in [0, 2) (module docstring), batched."""
    x = np.asarray(x, dtype=float)
    small = x < TAYLOR_BELOW
    xs = np.where(small, x, TAYLOR_BELOW)
    xl = np.where(small, TAYLOR_BELOW, np.minimum(x, 2.0 - 1e-15))
    series = sum(c * xs**k for k, c in enumerate(G_SERIES))
    return np.where(small, series, np.arccos(1.0 - xl) / np.sqrt(2.0 * xl - xl**2))


def log3(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) [rad] of rotation matrices R (..., 3, 3), batched; equal to
    Pinocchio's ``log3`` (angles within ``NEAR_PI`` of pi are computed by it)."""
    R = np.asarray(R, dtype=float)
    if R.ndim == 2:  # one rotation: Pinocchio's own (the batched formula equals it, tested)
        return pin.log3(R)
    x = np.clip((3.0 - np.trace(R, axis1=-2, axis2=-1)) / 2.0, 0.0, 2.0)
    theta = np.arccos(1.0 - x)
    w = (theta_over_sin(x) / 2.0)[..., None] * vee(R)
    near = theta > np.pi - NEAR_PI
    if np.any(near):
        flat_R, flat_w = R.reshape(-1, 3, 3), w.reshape(-1, 3)
        for i in np.flatnonzero(near.reshape(-1)):
            flat_w[i] = pin.log3(flat_R[i])
        w = flat_w.reshape(w.shape)
    return w


def exp3(w: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors w (..., 3) [rad] (Rodrigues)."""
    w = np.asarray(w, dtype=float)
    theta = np.linalg.norm(w, axis=-1)
    small = theta < 1e-6
    t = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(t) / t)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(t)) / t**2)
    K = skew(w)
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def right_jacobian(w: np.ndarray) -> np.ndarray:
    """Right Jacobian Jr(w) (..., 3, 3) of exp3: exp3(w + dw) = exp3(w) exp3(Jr(w) dw) + o(dw),
    so that the body angular velocity of exp3(w(t)) is Jr(w) w'."""
    w = np.asarray(w, dtype=float)
    theta = np.linalg.norm(w, axis=-1)
    small = theta < 1e-5
    t = np.where(small, 1.0, theta)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(t)) / t**2)
    c = np.where(small, 1.0 / 6.0 - theta**2 / 120.0, (t - np.sin(t)) / t**3)
    K = skew(w)
    return np.eye(3) - b[..., None, None] * K + c[..., None, None] * (K @ K)


# -- symbolic --------------------------------------------------------------------------------
def sx_vee(A):
    """(A32 - A23, A13 - A31, A21 - A12) of a 3x3 CasADi matrix."""
    return ca.vertcat(A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1])


def sx_theta_over_sin(x):
    """Symbolic g(x) = theta / sin(theta), x = 1 - cos(theta): smooth, finite derivatives."""
    xs = ca.fmin(ca.fmax(x, 0.0), TAYLOR_BELOW)  # the series' argument, in its range
    xl = ca.fmin(ca.fmax(x, TAYLOR_BELOW), 2.0 - 1e-12)  # the closed form's, away from 0 and pi
    series = sum(c * xs**k for k, c in enumerate(G_SERIES))
    closed = ca.acos(1.0 - xl) / ca.sqrt(2.0 * xl - xl**2)
    return ca.if_else(x < TAYLOR_BELOW, series, closed)


def sx_log3(R):
    """The smooth symbolic log of a 3x3 CasADi rotation matrix (module docstring)."""
    x = (3.0 - (R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    return sx_theta_over_sin(x) / 2.0 * sx_vee(R)


def sx_exp3(w):
    """Rotation matrix of a symbolic rotation vector (3) (Rodrigues, smooth at zero)."""
    th2 = ca.dot(w, w)
    small = th2 < 1e-10
    t = ca.sqrt(ca.fmax(th2, 1e-10))
    a = ca.if_else(small, 1.0 - th2 / 6.0, ca.sin(t) / t)
    b = ca.if_else(small, 0.5 - th2 / 24.0, (1.0 - ca.cos(t)) / t**2)
    K = ca.vertcat(
        ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0)
    )
    return ca.SX.eye(3) + a * K + b * (K @ K)


def sx_flat(R):
    """A 3x3 CasADi matrix as the 9-column of its rows (the task value layout)."""
    return ca.vec(R.T)


def sx_unflat(r):
    """Inverse of :func:`sx_flat`."""
    return ca.reshape(r, 3, 3).T


# -- orientation inputs ------------------------------------------------------------------------
def quaternion_matrix(quat, tol: float = 1e-6) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w); raises ValueError when its norm is
    more than ``tol`` from 1 (it is normalised within that)."""
    quat = np.asarray(quat, dtype=float)
    if quat.shape != (4,) or not np.all(np.isfinite(quat)):
        raise ValueError("expected 4 finite numbers (qx, qy, qz, qw)")
    norm = float(np.linalg.norm(quat))
    if abs(norm - 1.0) > tol:
        raise ValueError(f"not a unit quaternion (norm {norm:.6g})")
    x, y, z, w = quat / norm
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


def quaternion_matrices(quat: np.ndarray, tol: float = 1e-6) -> tuple[np.ndarray, int | None]:
    """Rotation matrices (N, 3, 3) of N quaternions (N, 4) (x, y, z, w) at once, and the index
    of the first whose norm is more than ``tol`` from 1 (None when every one is a unit
    quaternion; each is normalised within that)."""
    quat = np.asarray(quat, dtype=float)
    norm = np.linalg.norm(quat, axis=1)
    bad = np.flatnonzero(np.abs(norm - 1.0) > tol)
    x, y, z, w = (quat / norm[:, None]).T
    R = np.empty((len(quat), 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - z * w)
    R[:, 0, 2] = 2 * (x * z + y * w)
    R[:, 1, 0] = 2 * (x * y + z * w)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - x * w)
    R[:, 2, 0] = 2 * (x * z - y * w)
    R[:, 2, 1] = 2 * (y * z + x * w)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R, (int(bad[0]) if bad.size else None)


def rpy_matrices(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) R = Rz(yaw) Ry(pitch) Rx(roll) of N angle triples (N, 3)."""
    r, p, y = np.asarray(rpy, dtype=float).T
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    R = np.empty((len(r), 3, 3))
    R[:, 0, 0] = cy * cp
    R[:, 0, 1] = cy * sp * sr - sy * cr
    R[:, 0, 2] = cy * sp * cr + sy * sr
    R[:, 1, 0] = sy * cp
    R[:, 1, 1] = sy * sp * sr + cy * cr
    R[:, 1, 2] = sy * sp * cr - cy * sr
    R[:, 2, 0] = -sp
    R[:, 2, 1] = cp * sr
    R[:, 2, 2] = cp * cr
    return R


def rpy_matrix(rpy) -> np.ndarray:
    """Rotation matrix R = Rz(yaw) Ry(pitch) Rx(roll) of roll, pitch, yaw [rad] (URDF's)."""
    r = np.asarray(rpy, dtype=float)
    if r.shape != (3,) or not np.all(np.isfinite(r)):
        raise ValueError("expected 3 finite angles (roll, pitch, yaw)")
    return pin.rpy.rpyToMatrix(*r)


def matrix_quaternion(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (x, y, z, w) of a rotation matrix, w >= 0."""
    q = pin.Quaternion(np.asarray(R, dtype=float)).coeffs().copy()
    return -q if q[3] < 0 else q
