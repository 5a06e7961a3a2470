"""The finite-difference scheme of eq. 3-20, shared by the transcription and the evaluation.

On a uniform grid t_k = k dt, k = 0..N:

* velocities are backward differences, qd_k = (q_k - q_{k-1}) / dt for k >= 1; qd_0 = 0 when
  the problem imposes zero initial velocity (eq. 4-7), else qd_0 = qd_1;
* accelerations are backward differences of those velocities, qdd_k = (qd_k - qd_{k-1}) / dt for
  k >= 1, and qdd_0 = (qd_1 - qd_0) / dt (the forward difference, the only one defined there);
* for cyclic problems (q_N = q_0) the differences wrap around: qd_0 = (q_0 - q_{N-1}) / dt and
  qdd_0 = (qd_0 - qd_{N-1}) / dt, so that the control cost sees the motion across the seam.

Integrals of a per-node quantity G_k are the rectangle sums sum_k G_k dt over all N+1 nodes
(eq. 3-32); for cyclic problems the duplicated last node is left out.

The motor costs (electrical energy, positive work, copper losses) use the *central*
scheme instead (:func:`central`, :func:`trapezoid_weights`, in :mod:`ikopt.model.central` so
that the model's node series can use them): q_k, the central velocity
(q_{k+1} - q_{k-1}) / (2 dt) and the second difference (q_{k+1} - 2 q_k + q_{k-1}) / dt^2, all
three at the same time t_k, and the trapezoid rule. The backward scheme pairs q at t_k with a
velocity centred at t_{k-1/2} and an acceleration centred at t_{k-1}; in a power tau qd this
lag is not harmless: the inertial work sum_k qd_k^T M qdd_k dt of backward differences is the
kinetic energy's change plus sum_k (1/2) dqd_k^T M dqd_k, a spurious positive dissipation
~ (dt/2) int qdd^T M qdd dt (first order; on IBGKP's electrical optima at 0.01 s it is +1.5 to
+7.9 % of the energy, REPRODUCTION.md). With central differences the average velocity
(qd_{k+1/2} + qd_{k-1/2}) / 2 meets the velocity change qd_{k+1/2} - qd_{k-1/2}, so the
inertial work telescopes to the kinetic energy's change (for constant M) and the integral is
second order. The end nodes take the mean velocity of their half cells, so that the telescoping
holds to the ends (:func:`ikopt.model.central.central`).

The functions work on numpy arrays and on CasADi matrices alike (rows are nodes).
"""

from __future__ import annotations

import numpy as np

from ikopt.model.central import central, trapezoid_weights  # noqa: F401  (the central scheme)


def velocities(q, dt: float, zero_initial: bool = True, cyclic: bool = False):
    """Joint velocities [rad/s] at every node of ``q`` (N+1 x n) [rad]."""
    lib = _lib(q)
    diff = (q[1:, :] - q[:-1, :]) / dt
    if cyclic:
        first = (q[0:1, :] - q[-2:-1, :]) / dt
    elif zero_initial:
        first = 0 * q[0:1, :]
    else:
        first = diff[0:1, :]
    return lib.vertcat(first, diff) if lib is not np else np.vstack([first, diff])


def accelerations(qd, dt: float, cyclic: bool = False):
    """Joint accelerations [rad/s^2] at every node from the node velocities ``qd`` (N+1 x n)."""
    lib = _lib(qd)
    diff = (qd[1:, :] - qd[:-1, :]) / dt
    first = (qd[0:1, :] - qd[-2:-1, :]) / dt if cyclic else diff[0:1, :]
    return lib.vertcat(first, diff) if lib is not np else np.vstack([first, diff])


def integral_weights(nodes: int, dt: float, cyclic: bool = False) -> np.ndarray:
    """Quadrature weights [s] of the rectangle rule over ``nodes`` nodes."""
    w = np.full(nodes, dt)
    if cyclic:
        w[-1] = 0.0
    return w


def _lib(x):
    if isinstance(x, np.ndarray):
        return np
    import casadi

    return casadi
