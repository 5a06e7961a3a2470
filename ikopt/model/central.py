"""The central difference scheme and the trapezoid rule on a uniform grid, on which the motor
costs integrate (why: :mod:`ikopt.transcription.differences`). numpy arrays and CasADi matrices
alike (rows are nodes)."""

from __future__ import annotations

from enum import Enum

import numpy as np


class Scheme(str, Enum):
    """The difference scheme a cost integrates on or a constraint is evaluated on (a ``str``
    enum: ``Scheme.CENTRAL == "central"``)."""

    BACKWARD = "backward"  # eq. 3-20 and the rectangle rule (ikopt.transcription.differences)
    CENTRAL = "central"  # central differences and the trapezoid rule (:func:`central`)

    @classmethod
    def of(cls, term) -> Scheme:
        """The scheme of a cost or constraint ``term`` (its ``scheme``, a :class:`Scheme` or its
        value)."""
        return cls(term.scheme)


def central(q, dt: float, zero_initial: bool = True, cyclic: bool = False):
    """Velocities [rad/s] and accelerations [rad/s^2] of the central scheme at every node of
    ``q`` (N+1 x n) [rad], N >= 3: node k stands for its cell [t_k - dt/2, t_k + dt/2] (cut at
    the ends, as the trapezoid weights are), its velocity is the mean of the half-step
    velocities v_{k-1/2}, v_{k+1/2} at the cell's faces, its acceleration their difference over
    the cell's length. Interior nodes: (q_{k+1} - q_{k-1}) / (2 dt) and
    (q_{k+1} - 2 q_k + q_{k-1}) / dt^2. First node (cell [0, dt/2]): with v_0 = 0 at rest
    (``zero_initial``), else the one-sided (-3 q_0 + 4 q_1 - q_2) / (2 dt), velocity
    (v_0 + v_{1/2}) / 2 and acceleration (v_{1/2} - v_0) / (dt / 2) (at rest 2 (q_1 - q_0) / dt^2,
    the parabola leaving q_0 at rest through q_1; else the second difference of nodes 0-2);
    last node likewise with v_N = (3 q_N - 4 q_{N-1} + q_{N-2}) / (2 dt). So the inertial work
    sum_k w_k qd_k qdd_k telescopes to (1/2) (v_N^2 - v_0^2) (constant inertia): at a rest start
    the kinetic energy of the first step is paid at node 0 (with qd_0 = 0 it was free, and the
    electrical-energy NLP on the Panda used that: a jump to full speed in one step).
    Cyclic (q_N = q_0): every node wraps around."""
    lib = _lib(q)

    def cat(parts):
        return lib.vertcat(*parts) if lib is not np else np.vstack(parts)

    if cyclic:
        prev = cat([q[-2:-1, :], q[:-2, :], q[-2:-1, :]])  # q_{k-1}, with q_{-1} = q_{N-1}
        nxt = cat([q[1:, :], q[1:2, :]])  # q_{k+1}, with q_{N+1} = q_1
        return (nxt - prev) / (2 * dt), (nxt - 2 * q + prev) / dt**2
    qd_mid = (q[2:, :] - q[:-2, :]) / (2 * dt)
    qdd_mid = (q[2:, :] - 2 * q[1:-1, :] + q[:-2, :]) / dt**2
    v_first, v_last = (q[1:2, :] - q[0:1, :]) / dt, (q[-1:, :] - q[-2:-1, :]) / dt
    one_sided = (-3 * q[0:1, :] + 4 * q[1:2, :] - q[2:3, :]) / (2 * dt)
    v_0 = 0 * q[0:1, :] if zero_initial else one_sided
    v_n = (3 * q[-1:, :] - 4 * q[-2:-1, :] + q[-3:-2, :]) / (2 * dt)
    qd_0, qdd_0 = (v_0 + v_first) / 2, 2 * (v_first - v_0) / dt
    qd_n, qdd_n = (v_last + v_n) / 2, 2 * (v_n - v_last) / dt
    return cat([qd_0, qd_mid, qd_n]), cat([qdd_0, qdd_mid, qdd_n])


def trapezoid_weights(nodes: int, dt: float, cyclic: bool = False) -> np.ndarray:
    """Quadrature weights [s] of the trapezoid rule over ``nodes`` nodes (cyclic: dt on every
    node but the duplicated last one, the same rule on a closed loop)."""
    w = np.full(nodes, dt)
    if cyclic:
        w[-1] = 0.0
    else:
        w[0] = w[-1] = dt / 2.0
    return w


def _lib(x):
    if isinstance(x, np.ndarray):
        return np
    import casadi

    return casadi
