"""The ``ibgkp_floating`` planner: IBGKP's exact-tracking NLP for an arm on a free-floating base
(a spacecraft, :mod:`ikopt.model.spacecraft`), seeded by the local methods on the generalised
Jacobian (:mod:`ikopt.local.floating`) in place of the fixed-base GKP candidates.

Grid: N intervals of dt = T / N [s], nodes k = 0..N. Decision variables: the configuration q_k
(nq: base position [m], base quaternion (x, y, z, w), arm joints and wheels [rad]) at every node
(q_0 fixed: the problem's start, at rest) and the base velocity v_b,k (6: linear [m/s], angular
[rad/s], base frame) of each interval k = 1..N. The joint velocities are backward differences
qd_m,k = (q_m,k - q_m,k-1) / dt (eq. 3-20), accelerations the differences of the full velocity
v_k = [v_b,k; qd_m,k] (v_0: the arm at rest, the base at the drift b(q_0) the momentum carries;
zero for zero momentum). Constraints, each with exact CasADi derivatives:

* the base pose integrated on SE(3) between nodes: base_k = base_k-1 exp(dt v_b,k) (Pinocchio's
  free-flyer integration: the attitude stays a unit quaternion on SO(3));
* momentum conservation at every node: the base rows of M(q_k) v_k equal the conserved momentum
  h_0 expressed at the base (zero unless the spacecraft states one);
* exact tracking of the task at every node (eq. 4-8);
* the problem's path constraints (joint speed and torque limits: the wheels' too);
* the base attitude's deviation from its start at every node at most ``max_attitude_deviation``
  [rad], and at the end at most ``final_attitude_deviation`` [rad]: (quat_0 . quat_k)^2 >=
  cos^2(limit / 2).

The objective is the problem's costs on (q_k, v_k, a_k) with the rectangle rule (the whole
system's kinetic energy ``kinetic_energy``, the arm's ``arm_kinetic_energy``, the wheels'
``wheel_kinetic_energy``, ``attitude_deviation``, or any other cost). Every seed (one per local
method) is solved by Ipopt; the best converged optimum is the result.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.evaluation import JointTrajectory, evaluate
from ikopt.model.floating import base_momentum, momentum_base_velocity
from ikopt.model.spatial import base_integrate
from ikopt.planners.base import Planner, Result, Status
from ikopt.problem.problem import Problem
from ikopt.settings import Settings, field, positive


@dataclass(frozen=True)
class FloatingIbgkpSettings(Settings):
    intervals: int = field(40, check=positive, reason="must be positive", doc="grid intervals N")
    max_attitude_deviation: float = field(
        math.inf, unit="[rad]", check=positive, reason="must be positive",
        doc="the base attitude's rotation from its start at every node, at most",
    )  # fmt: skip
    final_attitude_deviation: float = field(
        math.inf, unit="[rad]", check=positive, reason="must be positive",
        doc="the base attitude's rotation from its start at the end, at most",
    )  # fmt: skip
    seeds: tuple[str, ...] = field(("lmke", "lsv"), doc="local methods whose plans seed the NLP")
    hold_attitude_seeds: bool | None = field(
        None, doc="seeds hold the attitude (None: when the robot has reaction wheels)"
    )
    tol: float = field(1e-10, check=positive, reason="must be positive", doc="Ipopt tol")
    max_iter: int = field(300, check=positive, reason="must be positive", doc="Ipopt iterations")
    tracking_tolerance: float = field(1e-8, unit="[m or rad]", check=positive,
                                      reason="must be positive",
                                      doc="success: the task tracked within this")  # fmt: skip


def attitude_row(quat0, q, limit: float):
    """(1 - (quat_0 . quat)^2) / sin^2(limit / 2) <= 1: the base's rotation angle theta from
    quat_0 at most ``limit`` [rad] (1 - c^2 = sin^2(theta / 2); scaled so that Ipopt's
    tolerance is relative to the limit)."""
    c = ca.dot(quat0, q[3:7])
    return (1 - c * c) / math.sin(min(limit, math.pi) / 2) ** 2


def start_velocity(problem: Problem) -> np.ndarray:
    """v_0 (nv) [m/s, rad/s]: the arm and wheels at rest, the base at the velocity the conserved
    momentum carries at the start (zero for zero momentum)."""
    robot = problem.robot
    q0 = np.asarray(problem.initial.configuration, float)
    v0 = np.zeros(robot.nv)
    v0[:6] = momentum_base_velocity(robot, q0)
    return v0


class FloatingIbgkpPlanner(Planner):
    """IBGKP's NLP on a free-floating base (see the module docstring)."""

    kind = "ibgkp_floating"
    settings_class = FloatingIbgkpSettings
    floating_base = True

    def check(self, problem: Problem) -> None:
        robot = problem.robot
        if not robot.floating_base or robot.nq != robot.nv + 1 or robot.actuated[:6].any():
            problem.fail("robot", robot.name, "ibgkp_floating plans a spacecraft (a free-flyer "
                         "base: robot.floating_base); a planar floating base is planned by the "
                         "local methods (lsv, lmke, lse)")  # fmt: skip
        if problem.initial.configuration is None or not problem.initial.zero_velocity:
            problem.fail("initial", problem.initial.kind.value, "ibgkp_floating needs a fixed "
                         "start at rest (the spacecraft's given pose)")  # fmt: skip
        if problem.fixed_end or problem.initial.kind.value == "cyclic":
            problem.fail("initial", problem.initial.kind.value, "ibgkp_floating plans a free end")

    # -- the NLP ---------------------------------------------------------------------------
    def _node_function(self, problem: Problem, dt: float) -> tuple[ca.Function, list, list]:
        """g(q_prev, q, v_prev, v, ref) per interval: SE(3) step (7), momentum (6), tracking (m),
        attitude (1), the problem's constraints; and its bounds (lbg, ubg); plus the cost."""
        robot, task, s = problem.robot, problem.task, self.settings
        nq, nv = robot.nq, robot.nv
        q_prev, q = ca.SX.sym("q_prev", nq), ca.SX.sym("q", nq)
        v_prev, v = ca.SX.sym("v_prev", nv), ca.SX.sym("v", nv)
        ref = ca.SX.sym("ref", task.value_size)
        quat0 = ca.SX.sym("quat0", 4)
        a = (v - v_prev) / dt
        se3 = q[:7] - base_integrate(q_prev[:7], v[:6], dt)
        momentum = (robot.symbolic.mass_matrix(q) @ v)[:6] - base_momentum(robot, q)
        track = task.functions(robot).error(q, ref)
        rows = [se3, momentum, track, attitude_row(quat0, q, s.max_attitude_deviation)]
        lo = [np.zeros(7), np.zeros(6), np.zeros(task.dim), np.array([-np.inf])]
        hi = [np.zeros(7), np.zeros(6), np.zeros(task.dim), np.array([1.0])]
        for c in problem.constraints:
            if c.position_bounds() is not None:  # variable bounds (:meth:`_bounds`)
                continue
            rows.append(c.expression(robot, q, v, a))
            clo, chi = c.bounds()
            lo.append(np.asarray(clo, float).ravel())
            hi.append(np.asarray(chi, float).ravel())
        cost = 0
        for w, c in problem.costs:
            cost = cost + w * c.integrand(robot, q, v, a)
        g = ca.Function("floating_node", [q_prev, q, v_prev, v, ref, quat0],
                        [ca.vertcat(*rows), cost * dt])  # fmt: skip
        return g, np.concatenate(lo), np.concatenate(hi)

    def _solver(self, problem: Problem, N: int, dt: float):
        robot, task = problem.robot, problem.task
        nq = robot.nq
        g_node, lo, hi = self._node_function(problem, dt)
        Q = ca.MX.sym("Q", nq, N + 1)
        VB = ca.MX.sym("VB", 6, N)
        REF = ca.MX.sym("REF", task.value_size, N + 1)
        quat0 = Q[3:7, 0]
        qm = Q[7:, :]
        Vm = (qm[:, 1:] - qm[:, :-1]) / dt
        V = ca.vertcat(VB, Vm)
        V_all = ca.horzcat(ca.DM(start_velocity(problem)), V)
        G, C = g_node.map(N)(Q[:, :-1], Q[:, 1:], V_all[:, :-1], V_all[:, 1:], REF[:, 1:],
                             ca.repmat(quat0, 1, N))  # fmt: skip
        final = attitude_row(quat0, Q[:, -1], self.settings.final_attitude_deviation)
        x = ca.vertcat(ca.vec(Q), ca.vec(VB))
        g = ca.vertcat(ca.vec(G), final)
        lbg = np.concatenate([np.tile(lo, N), [-np.inf]])
        ubg = np.concatenate([np.tile(hi, N), [1.0]])
        opts = {"ipopt.tol": self.settings.tol, "ipopt.constr_viol_tol": 1e-10,
                "ipopt.max_iter": self.settings.max_iter, "ipopt.print_level": 0,
                "print_time": False, "ipopt.sb": "yes", "expand": True}  # fmt: skip
        solver = ca.nlpsol("ibgkp_floating", "ipopt", {"x": x, "f": ca.sum2(C), "g": g,
                                                       "p": ca.vec(REF)}, opts)  # fmt: skip
        return solver, lbg, ubg

    def _bounds(self, problem: Problem, N: int) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds: the problem's position limits (not on the base's pose), q_0 fixed,
        the base velocities free."""
        robot = problem.robot
        q0 = np.asarray(problem.initial.configuration, float)
        lo, hi = np.full((N + 1, robot.nq), -np.inf), np.full((N + 1, robot.nq), np.inf)
        for c in problem.constraints:
            bounds = c.position_bounds()
            if bounds is not None:
                lo[:, 7:] = np.maximum(lo[:, 7:], np.asarray(bounds[0], float)[7:])
                hi[:, 7:] = np.minimum(hi[:, 7:], np.asarray(bounds[1], float)[7:])
        lo[0], hi[0] = q0, q0
        vb = np.full(6 * N, np.inf)
        return (np.concatenate([lo.ravel(), -vb]), np.concatenate([hi.ravel(), vb]))

    def _seeds(self, problem: Problem, t: np.ndarray) -> list[tuple[str, np.ndarray]]:
        """(method, x0) per seed: the local method's plan (at a tenth of the grid's step) at
        the grid's nodes."""
        from ikopt.model.floating import floating_split
        from ikopt.planners.local import LocalPlanner, LocalSettings

        s, robot = self.settings, problem.robot
        hold = s.hold_attitude_seeds
        if hold is None:
            hold = floating_split(robot).momentum_only.size > 0
        out = []
        for method in s.seeds:
            local = LocalSettings(method=method, hold_attitude=hold, dt=(t[1] - t[0]) / 10)
            r = LocalPlanner(local).plan(problem)
            traj = r.trajectory
            idx = np.minimum(np.searchsorted(traj.t, t - 1e-9), len(traj.t) - 1)
            Q, Vd = traj.q[idx], traj.qd[idx]
            out.append((f"{method}{'' if hold else '_free'}",
                        np.concatenate([Q.ravel(), Vd[1:, :6].ravel()])))  # fmt: skip
        return out

    def plan(self, problem: Problem, progress=None) -> Result:
        s = self.settings
        start = time.perf_counter()
        T, N = problem.task.duration, s.intervals
        dt = T / N
        t = np.linspace(0.0, T, N + 1)
        ref = problem.task.reference(t).value
        solver, lbg, ubg = self._solver(problem, N, dt)
        lbx, ubx = self._bounds(problem, N)
        built = time.perf_counter() - start
        robot, best, records = problem.robot, None, []
        for name, x0 in self._seeds(problem, t):
            sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=ref.T.ravel(order="F"))
            stats = solver.stats()
            f = float(sol["f"])
            g = np.asarray(sol["g"]).ravel()
            viol = float(max(np.max(lbg - g, initial=0), np.max(g - ubg, initial=0)))
            ok = stats["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
            records.append({"seed": name, "objective": f, "status": stats["return_status"],
                            "iterations": int(stats["iter_count"]),
                            "max_constraint_violation": viol})  # fmt: skip
            if ok and (best is None or f < best[0]):
                best = (f, np.asarray(sol["x"]).ravel(), stats)
        if best is None:
            best = (float("nan"), x0, solver.stats())
        x = best[1]
        nq = robot.nq
        Q = x[: nq * (N + 1)].reshape(N + 1, nq)
        VB = x[nq * (N + 1):].reshape(N, 6)
        qd = np.zeros((N + 1, robot.nv))
        qd[0] = start_velocity(problem)
        qd[1:, :6] = VB
        qd[1:, 6:] = np.diff(Q[:, 7:], axis=0) / dt
        qdd = np.zeros_like(qd)
        qdd[1:] = np.diff(qd, axis=0) / dt
        traj = JointTrajectory(t, Q, qd, qdd)
        ev = evaluate(problem, traj)
        summary = ev.summary()
        converged = any(r["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
                        for r in records)  # fmt: skip
        if not converged:
            status, message = Status.FAILED, "Ipopt did not converge from any seed"
        elif summary["max_tracking_norm"] > s.tracking_tolerance:
            status, message = Status.FAILED, "the optimum leaves the task"
        elif summary["max_limit_violation"] > 1e-6:
            status, message = Status.INFEASIBLE, "a limit of the problem is violated"
        else:
            status, message = Status.SUCCESS, "ibgkp_floating tracks the task"
        from ikopt.model.floating import attitude_deviation

        deviation = attitude_deviation(robot, Q)
        return Result(
            planner=self.kind, status=status, trajectory=traj, evaluation=ev,
            iterations=int(best[2].get("iter_count", 0)), message=message,
            timings={"build": built, "solve": time.perf_counter() - start - built},
            details={"optima": sorted(records, key=lambda r: r["objective"]),
                     "intervals": N, "max_attitude_deviation_rad": float(np.max(deviation)),
                     "final_attitude_deviation_rad": float(deviation[-1])},
        )  # fmt: skip
