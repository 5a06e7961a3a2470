"""Minimum time along a frozen joint path: only the timing free (TOPP-RA's problem).

The joint path is given, not the task: :class:`JointPath` is the cubic spline q(sigma) (scipy's
not-a-knot :class:`~scipy.interpolate.CubicSpline`, the spline TOPP-RA's ``SplineInterpolator``
builds) through joint nodes Q_j at strictly increasing path parameters sigma_j (a plan's nodes at
their path parameter: the arc length [m] of a line or circle at the task's own law, or a free
timing's s_k). :class:`FrozenTimeTranscription` minimises the duration T [s] over the path
parameter sigma_k at every node of a uniform grid of N steps, t_k = k T / N:

* variables sigma_0..sigma_N and T; sigma_0 = 0, sigma_N = L (the path's ends); at rest at the
  end sigma_{N-1} = L (the free timing's convention, :mod:`ikopt.transcription.timed`);
* positions q_k = q(sigma_k), velocities and accelerations by the transcription's schemes
  (:mod:`ikopt.transcription.differences`: backward, qd_0 = 0 with the problem's start at rest,
  and the central scheme for the constraints that ask for it) at the step dt = T / N;
* monotone: sigma_k - sigma_{k-1} >= 0 (and within the path speed and acceleration bounds
  when given, as the free timing's: :mod:`ikopt.problem.timing`);
* the problem's path constraints (joint velocity, torque, power, motor current and voltage,
  clearance) at every node, as in the transcription, and an optional joint-jerk bound (the
  third difference, as :mod:`ikopt.transcription.timed`'s).

Being the same grid and the same differences as the free-redundancy transcription
(:class:`~ikopt.transcription.timed.TimedTranscription` with ``objective="time"``), the two
minimum times are comparable node for node; a frozen solution is the free one's warm start.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ikopt.errors import ProblemError
from ikopt.problem.problem import InitialKind, Problem
from ikopt.problem.timing import path_rates
from ikopt.task.waypoints import _sx_piecewise as sx_piecewise
from ikopt.transcription import differences
from ikopt.transcription.nlp import CONVERGED, IpoptOptions, _central


@dataclass(frozen=True)
class JointPath:
    """The joint path q(sigma) (module docstring): ``sigma`` (n,) strictly increasing from 0
    [m or s], ``q`` (n, nq) [rad]."""

    sigma: np.ndarray
    q: np.ndarray
    spline: object = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline

        sigma = np.asarray(self.sigma, dtype=float).reshape(-1)
        q = np.asarray(self.q, dtype=float)
        if q.ndim != 2 or q.shape[0] != sigma.size or sigma.size < 4:
            raise ProblemError("JointPath", "q", q.shape, f"expected ({sigma.size}, nq) joint "
                               "positions at 4 or more path parameters")  # fmt: skip
        if not (np.all(np.isfinite(sigma)) and np.all(np.isfinite(q))):
            raise ProblemError("JointPath", "q", "non-finite", "expected finite values")
        if abs(sigma[0]) > 1e-12 or np.any(np.diff(sigma) <= 0):
            raise ProblemError("JointPath", "sigma", f"[{sigma[0]:g}, ..., {sigma[-1]:g}]",
                               "must start at 0 and increase strictly")  # fmt: skip
        object.__setattr__(self, "sigma", sigma)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "spline", CubicSpline(sigma, q, axis=0, bc_type="not-a-knot"))

    @staticmethod
    def through(sigma, q, step: float = 1e-9) -> JointPath:
        """The path through nodes whose parameters only increase (a rest end repeats the last
        one): of every run of equal parameters (within ``step``) the first node is kept."""
        sigma = np.asarray(sigma, dtype=float).reshape(-1)
        keep = np.concatenate([[True], np.diff(sigma) > step])
        return JointPath(sigma[keep] - sigma[0], np.asarray(q, dtype=float)[keep])

    @property
    def length(self) -> float:
        """L, the last path parameter."""
        return float(self.sigma[-1])

    def __call__(self, sigma, order: int = 0) -> np.ndarray:
        """q(sigma) or its ``order``-th derivative (len(sigma), nq)."""
        s = np.clip(np.asarray(sigma, dtype=float), 0.0, self.length)
        return self.spline(s, order)

    def function(self) -> ca.Function:
        """q(sigma) as a CasADi function (SX, exact derivatives)."""
        s = ca.SX.sym("sigma")
        return ca.Function("joint_path", [s], [sx_piecewise(self.spline, s)], ["sigma"], ["q"])


@dataclass(frozen=True)
class FrozenOutcome:
    """One frozen-path solve: T [s], the path parameters sigma (nodes,), positions Q (nodes, nq)
    [rad], Ipopt's status, iterations, the largest constraint violation, wall time [s]."""

    duration: float
    sigma: np.ndarray
    Q: np.ndarray
    status: str
    iterations: int
    violation: float
    time: float

    @property
    def converged(self) -> bool:
        return self.status in CONVERGED


class FrozenTimeTranscription:
    """The minimum-time NLP along ``path`` (module docstring) on ``intervals`` steps, under the
    constraints of ``problem`` (its robot, limits and start at rest); ``rest``: at rest at the
    end; ``max_jerk`` [rad/s^3]; ``max_speed`` and ``max_acceleration``: bounds on the path
    parameter's rate and its change, as :class:`~ikopt.problem.timing.FreeTiming`'s."""

    def __init__(
        self,
        problem: Problem,
        path: JointPath,
        intervals: int,
        rest: bool = True,
        max_jerk: float | None = None,
        options: IpoptOptions | None = None,
        max_speed: float | None = None,
        max_acceleration: float | None = None,
    ) -> None:
        if problem.initial.kind is InitialKind.CYCLIC:
            problem.fail("initial.kind", "cyclic", "minimum time along a frozen path needs a "
                         "path with two ends")  # fmt: skip
        if path.q.shape[1] != problem.robot.nq:
            raise ProblemError(problem.where, "joint path", path.q.shape,
                               f"expected {problem.robot.nq} joints")  # fmt: skip
        if intervals < 3:
            raise ProblemError(problem.where, "intervals", intervals, "at least 3")
        options = options or IpoptOptions()
        self.problem, self.path, self.intervals = problem, path, intervals
        self.nodes = N1 = intervals + 1
        self.rest, self.max_jerk = rest, max_jerk
        robot, nq, nv = problem.robot, problem.robot.nq, problem.robot.nv
        zero = problem.initial.zero_velocity

        # per-node constraint rows of (q, qd, qdd, qd_central, qdd_central) [and the jerk]
        q, qd, qdd = ca.SX.sym("q", nq), ca.SX.sym("qd", nv), ca.SX.sym("qdd", nv)
        qdc, qddc, dt_s = ca.SX.sym("qd_central", nv), ca.SX.sym("qdd_central", nv), ca.SX.sym("dt")
        self.constraints = problem.path_constraints()
        rows = [c.expression(robot, q, *((qdc, qddc) if _central(c) else (qd, qdd)))
                for c in self.constraints]  # fmt: skip
        lo = [c.bounds()[0] for c in self.constraints]
        hi = [c.bounds()[1] for c in self.constraints]
        if max_jerk is not None:
            rows.append((qddc - qdd) / dt_s)
            lo.append(np.full(nv, -max_jerk))
            hi.append(np.full(nv, max_jerk))
        row_fn = ca.Function("frozen_rows", [q, qd, qdd, qdc, qddc, dt_s],
                             [ca.vertcat(*rows) if rows else ca.SX(0, 1)])  # fmt: skip
        self.row_lo = np.concatenate(lo) if lo else np.zeros(0)
        self.row_hi = np.concatenate(hi) if hi else np.zeros(0)

        x = ca.MX.sym("x", N1 + 1)
        sigma, T = x[:N1], x[N1]
        dt = T / intervals
        Q = path.function().map(N1)(sigma.T)  # (nq, nodes)
        QD = differences.velocities(Q.T, dt, zero, False)
        QDD = differences.accelerations(QD, dt, False)
        QDC, QDDC = differences.central(Q.T, dt, zero, False)
        g = [sigma[1:] - sigma[:-1]]  # monotone
        lbg, ubg = [np.zeros(intervals)], [np.full(intervals, np.inf)]
        if len(self.row_lo):
            g.append(ca.vec(row_fn.map(N1)(Q, QD.T, QDD.T, QDC.T, QDDC.T, ca.repmat(dt, 1, N1))))
            lbg.append(np.tile(self.row_lo, N1))
            ubg.append(np.tile(self.row_hi, N1))
        rate = path_rates(sigma, dt, False, rest or zero)
        if max_speed is not None:
            g.append(rate[1:])
            lbg.append(np.zeros(intervals))
            ubg.append(np.full(intervals, max_speed))
        if max_acceleration is not None:
            g.append((rate[1:] - rate[:-1]) / dt)
            lbg.append(np.full(intervals, -max_acceleration))
            ubg.append(np.full(intervals, max_acceleration))
        g = ca.vertcat(*g)
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        L = path.length
        self.lbx = np.concatenate([np.zeros(N1), [0.0]])
        self.ubx = np.concatenate([np.full(N1, L), [np.inf]])
        self.ubx[0] = 0.0
        self.lbx[N1 - 1] = L
        if rest:
            self.lbx[N1 - 2] = L
        self.lbx[N1] = 1e-6  # T [s]: the shortest duration a task may have
        opts = {
            "expand": False,
            "print_time": False,
            "ipopt": {"print_level": 0, "sb": "yes", "tol": options.tol,
                      "constr_viol_tol": options.constr_viol_tol,
                      "acceptable_tol": options.acceptable_tol, "max_iter": options.max_iter,
                      "linear_solver": options.linear_solver, "mu_strategy": "adaptive"},
        }  # fmt: skip
        self.solver = ca.nlpsol("frozen_minimum_time", "ipopt", {"x": x, "f": T, "g": g}, opts)
        self.positions = ca.Function("frozen_positions", [x], [Q.T])

    def guess(self, duration: float) -> np.ndarray:
        """A start: the smooth rest-to-rest profile (10 u^3 - 15 u^4 + 6 u^5) of the path over
        ``duration`` [s], at rest at the end."""
        u = np.linspace(0.0, 1.0, self.nodes)
        sigma = self.path.length * (10 * u**3 - 15 * u**4 + 6 * u**5)
        if self.rest:
            sigma[-2] = self.path.length
        return np.append(sigma, duration)

    def solve(self, duration: float, sigma: np.ndarray | None = None) -> FrozenOutcome:
        """Minimum time from the guess T = ``duration`` [s] (and ``sigma``, None: :meth:`guess`)."""
        start = time.perf_counter()
        x0 = self.guess(duration)
        if sigma is not None:
            x0[:-1] = np.asarray(sigma, dtype=float)
        x0 = np.clip(x0, self.lbx, self.ubx)
        sol = self.solver(x0=x0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        stats = self.solver.stats()
        x, gv = np.asarray(sol["x"]).reshape(-1), np.asarray(sol["g"]).reshape(-1)
        viol = max(np.max(self.lbx - x, initial=0.0), np.max(x - self.ubx, initial=0.0),
                   np.max(self.lbg - gv, initial=0.0), np.max(gv - self.ubg, initial=0.0))  # fmt: skip
        return FrozenOutcome(
            duration=float(x[-1]),
            sigma=x[:-1].copy(),
            Q=np.asarray(self.positions(x)),
            status=str(stats.get("return_status", "unknown")),
            iterations=int(stats.get("iter_count", -1)),
            violation=float(viol),
            time=time.perf_counter() - start,
        )
