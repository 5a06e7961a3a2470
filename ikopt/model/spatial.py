"""Spatial algebra on CasADi SX in Pinocchio's conventions.

Motions and forces are 6-vectors ordered ``(linear, angular)``; a placement ``aMb`` is the pair
``(R, p)`` that maps coordinates in frame ``b`` to frame ``a``: ``x_a = R x_b + p``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def skew(v):
    """The 3x3 cross-product matrix ``[v]x`` of a 3-vector."""
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]),
        ca.horzcat(v[2], 0, -v[0]),
        ca.horzcat(-v[1], v[0], 0),
    )


def cross(a, b):
    """Cross product of two 3-vectors."""
    return ca.vertcat(
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def rotation_about(axis: np.ndarray, c, s):
    """Rotation by the angle with cosine ``c`` and sine ``s`` about a unit ``axis`` (Rodrigues)."""
    axis = np.asarray(axis, dtype=float)
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return ca.DM(np.eye(3)) + s * ca.DM(K) + (1 - c) * ca.DM(K @ K)


def quaternion_rotation(qx, qy, qz, qw):
    """Rotation matrix of a unit quaternion ``(x, y, z, w)`` (Pinocchio's storage order)."""
    return ca.vertcat(
        ca.horzcat(1 - 2 * (qy**2 + qz**2), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)),
        ca.horzcat(2 * (qx * qy + qz * qw), 1 - 2 * (qx**2 + qz**2), 2 * (qy * qz - qx * qw)),
        ca.horzcat(2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx**2 + qy**2)),
    )


def compose(a, b):
    """Placement product ``a * b`` of two ``(R, p)`` pairs."""
    Ra, pa = a
    Rb, pb = b
    return (Ra @ Rb, Ra @ pb + pa)


def act_inv_motion(M, m):
    """Motion ``m`` given in the parent frame of ``M`` expressed in its child frame."""
    R, p = M
    v, w = m[:3], m[3:]
    return ca.vertcat(R.T @ (v - cross(p, w)), R.T @ w)


def act_force(M, f):
    """Force ``f`` given in the child frame of ``M`` expressed in its parent frame."""
    R, p = M
    fl, fa = R @ f[:3], R @ f[3:]
    return ca.vertcat(fl, fa + cross(p, fl))


def cross_motion(v, m):
    """Spatial cross product ``v x m`` of two motions."""
    return ca.vertcat(cross(v[3:], m[:3]) + cross(v[:3], m[3:]), cross(v[3:], m[3:]))


def cross_force(v, f):
    """Spatial cross product ``v x* f`` of a motion and a force."""
    return ca.vertcat(cross(v[3:], f[:3]), cross(v[3:], f[3:]) + cross(v[:3], f[:3]))


def base_integrate(base, v, dt):
    """The free-flyer's pose base (7: position [m], quaternion (x, y, z, w)) moved by the body
    velocity v (6: linear [m/s], angular [rad/s], base frame) for dt [s]: base exp(dt v) on
    SE(3), on CasADi SX (Pinocchio's ``integrate``; series below 1e-4 rad per step)."""
    p, quat = base[:3], base[3:7]
    R = quaternion_rotation(quat[0], quat[1], quat[2], quat[3])
    w, u = dt * v[3:6], dt * v[:3]
    t2 = ca.dot(w, w)
    small = t2 < 1e-8
    ts = ca.sqrt(t2 + 1e-30)
    half_sinc = ca.if_else(small, 0.5 - t2 / 48 + t2 * t2 / 3840, ca.sin(ts / 2) / ts)
    c1 = ca.if_else(small, 0.5 - t2 / 24 + t2 * t2 / 720, (1 - ca.cos(ts)) / (ts * ts))
    c2 = ca.if_else(small, 1.0 / 6 - t2 / 120 + t2 * t2 / 5040, (ts - ca.sin(ts)) / (ts**3))
    W = skew(w)
    V = ca.DM.eye(3) + c1 * W + c2 * (W @ W)
    p_new = p + R @ (V @ u)
    dq_v = half_sinc * w
    dq_w = ca.if_else(small, 1 - t2 / 8 + t2 * t2 / 384, ca.cos(ts / 2))
    qv, qw = quat[:3], quat[3]
    quat_new = ca.vertcat(qw * dq_v + dq_w * qv + ca.cross(qv, dq_v), qw * dq_w - ca.dot(qv, dq_v))
    return ca.vertcat(p_new, quat_new)
