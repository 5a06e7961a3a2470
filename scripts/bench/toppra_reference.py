"""TOPP-RA (pip ``toppra``, the ``bench`` and ``dev`` extras) as the reference minimum time along a
frozen joint path, under a problem's joint velocity and torque limits.

The path is the same function ikopt's frozen-path transcription uses: TOPP-RA's
``SplineInterpolator(sigma, q)`` is scipy's not-a-knot cubic spline through the nodes, as
:class:`ikopt.transcription.frozen.JointPath` is. Constraints: ``JointVelocityConstraint`` with
the problem's velocity bound, ``JointTorqueConstraint`` with Pinocchio's inverse dynamics (no
dry friction; ikopt's torque limit must then be without viscous friction, which TOPP-RA's
second-order form a(s) sdd + b(s) sd^2 + c(s) cannot hold). The duration is that of TOPP-RA's
piecewise-constant path acceleration between its grid points,
T = sum_i 2 (s_{i+1} - s_i) / (sd_i + sd_{i+1}) (its ``ParametrizeConstAccel``), rest to rest.
"""

from __future__ import annotations

import time

import numpy as np


def limits(problem):
    """(velocity, torque) bounds (nv,) of ``problem``'s constraints (inf where none)."""
    from ikopt.constraints import JointTorqueLimit, JointVelocityLimit

    nv = problem.robot.nv
    vel, tau = np.full(nv, np.inf), np.full(nv, np.inf)
    for c in problem.constraints:
        if isinstance(c, JointVelocityLimit):
            vel = np.minimum(vel, c.limit)
        elif isinstance(c, JointTorqueLimit):
            if c.friction:
                raise ValueError("TOPP-RA cannot hold viscous friction in a torque limit")
            tau = np.minimum(tau, c.limit)
    return vel, tau


def toppra_minimum_time(problem, path, gridpoints: int, scheme: str = "interpolation"):
    """TOPP-RA's rest-to-rest minimum time [s] along ``path`` (a ``JointPath``) on
    ``gridpoints`` + 1 uniform grid points of its parameter, the torque constraint discretised
    by ``scheme`` ("collocation" or "interpolation"); returns (T, wall time [s])."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    robot = problem.robot
    vel, tau = limits(problem)
    kind = {"collocation": constraint.DiscretizationType.Collocation,
            "interpolation": constraint.DiscretizationType.Interpolation}[scheme]  # fmt: skip
    start = time.perf_counter()
    spline = ta.SplineInterpolator(path.sigma, path.q)
    cons = []
    if np.any(np.isfinite(vel)):
        cons.append(constraint.JointVelocityConstraint(np.where(np.isfinite(vel), vel, 1e9)))
    if np.any(np.isfinite(tau)):
        bound = np.where(np.isfinite(tau), tau, 1e9)
        cons.append(constraint.JointTorqueConstraint(
            lambda q, qd, qdd: robot.inverse_dynamics(q, qd, qdd), np.column_stack([-bound, bound]),
            np.zeros(robot.nv), discretization_scheme=kind))  # fmt: skip
    grid = np.linspace(0.0, path.length, gridpoints + 1)
    instance = algo.TOPPRA(cons, spline, gridpoints=grid, solver_wrapper="seidel",
                           parametrizer="ParametrizeConstAccel")  # fmt: skip
    out = instance.compute_parameterization(0.0, 0.0)
    sd = out[1]
    if sd is None or np.any(~np.isfinite(sd)):
        return float("nan"), time.perf_counter() - start
    T = float(np.sum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:])))
    return T, time.perf_counter() - start
