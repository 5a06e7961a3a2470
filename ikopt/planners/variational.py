"""Nedungadi's variational method (thesis §4.4.2): the kinetic-energy-optimal motion along the
task path from the Euler-Lagrange conditions, as a two-point boundary value problem, with every
solution found by a scan of the free start parameter.

Stationarity of int 1/2 qd^T M qd dt subject to fk(q) = x_ref(t) gives M qdd + n = J^T lambda
(n: Coriolis and centrifugal torques; gravity does not enter the kinetic energy). With
J qdd = xdd - Jdot qd this is

    qdd = J_M+ (xdd - Jdot qd) - (I - J_M+ J) M^-1 n,    J_M+ = M^-1 J^T (J M^-1 J^T)^-1

(eq. 4-24 prints the last term with a plus: its n carries the opposite sign). The task terms
are stabilised (Baumgarte) so the integrated motion stays on the path: the correction vanishes
on exact solutions.

Boundary conditions: fk(q(0)) = x0, qd(0) = 0 (eq. 4-7), qd(T) = 0 (eq. 4-25). The task makes
all but one degree of redundancy's worth of them redundant: with one degree of redundancy the
free parameter is the position s on the self-motion manifold of x0, and the single condition left
is that the null-space velocity at T vanishes, F(s) = nu(q(T))^T qd(T) = 0, where nu is the
generalised cross product of the rows of J (a smooth null-space vector with a consistent sign).
The manifold is traced by predictor-corrector continuation from seeds spread over all of it;
F is scanned along it, every sign change is refined by Brent's method, and every root is
classified by the second-order behaviour of the cost: sampled on a grid of ``check_intervals``
steps, the reduced Hessian of the transcribed problem's Lagrangian (multipliers fitted by least
squares) must be positive definite for a minimum. The transcribed NLP is also solved from each
solution, to report the nearest discrete optimum beside it.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.costs import KineticEnergy
from ikopt.evaluation import JointTrajectory, evaluate
from ikopt.planners.base import Planner, Result, Status
from ikopt.planners.candidates import start_configurations
from ikopt.planners.sizes import MAX_NLP_NODES, MAX_STARTS, MAX_STEPS, check_count, check_grid
from ikopt.problem.problem import InitialKind, Problem
from ikopt.settings import Settings, field, positive
from ikopt.task.projection import gauss_newton
from ikopt.transcription.nlp import Transcription


@dataclass(frozen=True)
class VariationalSettings(Settings):
    dt: float = field(0.001, unit="[s]", check=positive, reason="must be positive",
                      doc="output grid of the solutions")  # fmt: skip
    scan_points: int = field(240, check=positive, reason="must be positive",
                             doc="samples of the start parameter along the manifold")  # fmt: skip
    manifold_step: float = field(0.005, unit="[rad]", check=positive, reason="must be positive")
    stabilisation: float = field(20.0, unit="[1/s]", check=positive, reason="must be positive",
                                 doc="Baumgarte rate (kd = 2 rate, kp = rate^2)")  # fmt: skip
    rtol: float = field(1e-11, check=positive, reason="must be positive", doc="ODE tolerance")
    check_intervals: int = field(100, check=positive, reason="must be positive",
                                 doc="grid of the NLP that classifies each root")  # fmt: skip
    seeds: int = field(66, check=positive, reason="must be positive",
                       doc="seed configurations to find every manifold component")  # fmt: skip


def null_vector(J: np.ndarray) -> np.ndarray:
    """Generalised cross product of the m rows of an m x (m+1) Jacobian: spans its null space,
    smooth in J and with a consistent sign."""
    n = J.shape[1]
    return np.array([(-1) ** i * np.linalg.det(np.delete(J, i, axis=1)) for i in range(n)])


class ManifoldProjector:
    """Exact Gauss-Newton projection of one configuration onto the task value ``x0`` (the start
    point's self-motion manifold), and the task Jacobian there (Pinocchio numerics)."""

    def __init__(self, robot, task, x0) -> None:
        self.robot, self.task, self.x0 = robot, task, x0

    def __call__(self, q: np.ndarray) -> np.ndarray:
        return gauss_newton(self.robot, self.task, q, self.x0, iterations=50, tol=1e-14)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        return self.task.jacobian(self.robot, q)


def trace_manifold(
    proj: ManifoldProjector, seed, step: float, max_steps: int = 20000
) -> tuple[np.ndarray, bool]:
    """Points (K, n) along the self-motion manifold through ``seed``, step ``step`` [rad], until
    the curve closes (or ``max_steps``), and whether it closed. Revolute joints are compared
    modulo 2 pi: a curve that winds once round a joint closes where every joint is back to its
    start position."""
    q = proj(seed.copy())
    points = [q]
    for k in range(max_steps):
        nu = null_vector(proj.jacobian(q))
        nu /= np.linalg.norm(nu)
        q = proj(q + step * nu)
        d = proj.robot.angle_difference(points[0], q)
        if k > 10 and np.linalg.norm(d) < 0.75 * step:
            return np.array(points), True
        points.append(q)
    return np.array(points), False


class Shooter:
    """Integrates the Euler-Lagrange ODE from rest at a configuration (CasADi CVODES)."""

    def __init__(self, problem: Problem, settings: VariationalSettings) -> None:
        robot, S = problem.robot, problem.robot.symbolic
        task = problem.task.functions(robot)
        n = robot.nv
        q, qd, t = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("t")
        x, xd, xdd = problem.task.symbolic_reference(t)
        M, J = S.mass_matrix(q), task.jacobian(q)
        coriolis = S.nonlinear(q, qd) - S.gravity(q)
        rate = settings.stabilisation
        # Baumgarte-stabilised task acceleration; -error(q, x) is the way back to the reference
        a = xdd - task.drift(q, qd) + 2 * rate * (xd - J @ qd) - rate**2 * task.error(q, x)
        Minv_JT = ca.solve(M, J.T)
        Minv_n = ca.solve(M, coriolis)
        qdd = Minv_JT @ ca.solve(J @ Minv_JT, a + J @ Minv_n) - Minv_n
        z = ca.vertcat(q, qd)
        self.rhs = ca.Function("euler_lagrange", [t, z], [ca.vertcat(qd, qdd)], ["t", "z"], ["dz"])
        self.n, self.T = n, problem.task.duration
        dae = {"x": z, "t": t, "ode": ca.vertcat(qd, qdd)}
        opts = {
            "abstol": settings.rtol * 1e-2,
            "reltol": settings.rtol,
            "max_num_steps": 100000,
            "disable_internal_warnings": True,  # failed shots are results, not console noise
        }
        self.final = ca.integrator("shoot", "cvodes", dae, 0.0, self.T, opts)
        self.grid = np.linspace(0.0, self.T, round(self.T / settings.dt) + 1)
        self.dense = ca.integrator("dense", "cvodes", dae, 0.0, self.grid[1:], opts)

    def end_state(self, q0: np.ndarray) -> np.ndarray:
        z0 = np.concatenate([q0, np.zeros(self.n)])
        try:
            return np.asarray(self.final(x0=z0)["xf"]).ravel()
        except RuntimeError:  # the integrator failed (e.g. through a singularity)
            return np.full(2 * self.n, np.nan)

    def trajectory(self, q0: np.ndarray) -> JointTrajectory:
        z0 = np.concatenate([q0, np.zeros(self.n)])
        Z = np.column_stack([z0, np.asarray(self.dense(x0=z0)["xf"])]).T
        q, qd = Z[:, : self.n], Z[:, self.n :]
        qdd = np.array([np.asarray(self.rhs(t, z)).ravel()[self.n :] for t, z in zip(self.grid, Z)])
        return JointTrajectory(self.grid, q, qd, qdd)


class VariationalPlanner(Planner):
    """Finds every solution of the two-point boundary value problem; reports each optimum."""

    kind = "variational"
    settings_class = VariationalSettings

    def check(self, problem: Problem) -> None:
        s = self.settings
        check_count(s, "dt", check_grid(s, "dt", problem.task.duration) + 1, MAX_STEPS,
                    "nodes of the output grid")  # fmt: skip
        check_count(s, "check_intervals", s.check_intervals + 1, MAX_NLP_NODES,
                    "nodes of the classifying NLP")  # fmt: skip
        check_count(s, "scan_points", s.scan_points, MAX_STARTS, "scan points")
        costs = problem.costs
        if len(costs) != 1 or not isinstance(costs[0][1], KineticEnergy):
            problem.fail("cost", problem.cost_names,
                         "the variational method solves the kinetic-energy problem only")  # fmt: skip
        if problem.initial.kind is not InitialKind.FREE or not problem.initial.zero_velocity:
            problem.fail("initial.kind", problem.initial.kind.value,
                         "the variational method needs a free start at rest")  # fmt: skip
        if problem.fixed_end:  # the shooting ends free on the end's self-motion manifold
            problem.fail("final.configuration", problem.final.configuration.tolist(),
                         "the variational method cannot hold a fixed end configuration; "
                         "use ibgkp")  # fmt: skip
        if problem.constraints:
            problem.fail("constraints", [c.name for c in problem.constraints],
                         "the variational method cannot take inequality constraints")  # fmt: skip
        if problem.redundancy != 1 or not np.all(problem.robot.actuated):
            problem.fail("robot", problem.robot.name,
                         "the scan needs a fixed-base arm with one degree of redundancy")  # fmt: skip
        ends = problem.task.reference([0.0, problem.task.duration]).velocity
        if np.max(np.abs(ends)) > 1e-12:
            problem.fail("task", problem.task.describe(),
                         "the task must start and end at rest (qd(0) = qd(T) = 0)")  # fmt: skip

    def plan(self, problem: Problem, progress=None) -> Result:
        s: VariationalSettings = self.settings
        proj = ManifoldProjector(problem.robot, problem.task, problem.task.start_value)
        timings = {}  # [s] per step
        t0 = time.perf_counter()
        shooter = Shooter(problem, s)
        timings["build"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        curves, closed = self._manifold(problem, proj)
        timings["manifold"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        total = sum(len(c) for c in curves)
        residual = _EndResidual(shooter, proj, problem.robot.nv)
        roots = self._scan(curves, closed, total, residual, proj, progress)
        timings["scan"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        optima = self._classify(problem, shooter, roots)
        timings["classify"] = time.perf_counter() - t0
        unique = _merge_duplicates(problem.robot, optima)
        minima = [o for o in unique if o["minimum"]]
        timings["total"] = sum(timings.values())
        summary = {
            "manifold_components": len(curves),
            "manifold_points": int(total),
            "solutions": len(unique),
            "minima": len(minima),
        }
        return self._report(problem, unique, minima, timings, summary)

    def _manifold(self, problem: Problem, proj: ManifoldProjector):
        """The self-motion manifold of the start point, every component: curves (K, n) [rad]
        traced at ``manifold_step`` from the seeds not already on a traced one, and whether
        each closed."""
        s: VariationalSettings = self.settings
        seeds = start_configurations(problem, s.seeds, np.random.default_rng(self.seed))
        curves: list[np.ndarray] = []
        closed: list[bool] = []
        for seed in seeds:
            near = (np.linalg.norm(problem.robot.angle_difference(c, seed), axis=1) for c in curves)
            if any(np.min(d) < 10 * s.manifold_step for d in near):
                continue
            curve, is_closed = trace_manifold(proj, seed, s.manifold_step)
            curves.append(curve)
            closed.append(is_closed)
        return curves, closed

    def _scan(self, curves, closed, total: int, residual, proj, progress) -> list[np.ndarray]:
        """The scan: F sampled along each curve (``scan_points`` shared by length, at least 8
        per curve; ``progress(done, scan_points)`` after each), every sign change refined by
        Brent's method; the roots' start configurations [rad]."""
        s: VariationalSettings = self.settings
        roots = []
        done = 0
        for curve, is_closed in zip(curves, closed):
            count = max(8, round(s.scan_points * len(curve) / total))
            idx = np.unique(np.linspace(0, len(curve), count, endpoint=False).astype(int))
            F = np.array([residual(curve[i]) for i in idx])
            done += len(idx)
            if progress is not None:
                progress(done, s.scan_points)
            roots += _bracket_roots(curve, is_closed, idx, F, residual, proj)
        return roots

    def _classify(self, problem: Problem, shooter: Shooter, roots) -> list[dict]:
        """Solutions and their classification: each distinct root (to 1e-8 rad) shot densely,
        kept if it ends at rest (1e-6 rad/s) on the path (1e-5 m), and classified by the reduced
        Hessian on the ``check_intervals`` grid, beside the nearest discrete optimum."""
        check = Transcription(problem, self.settings.check_intervals)
        distinct_roots: list[np.ndarray] = []
        for q0 in roots:  # one root reached from two brackets is solved once
            if not any(np.abs(q0 - r).max() < 1e-8 for r in distinct_roots):
                distinct_roots.append(q0)
        optima = []
        for q0 in distinct_roots:
            solution = self._solution(problem, shooter, check, q0)
            if solution is not None:
                optima.append(solution)
        return optima

    def _solution(self, problem: Problem, shooter: Shooter, check: Transcription, q0):
        """One root's solution from start configuration q0 [rad], with its objective [J s], its
        classification, the discrete optimum's objective and mean distance [rad], end speed
        [rad/s] and tracking error [m]; None when it is no usable solution."""
        try:
            traj = shooter.trajectory(q0)
        except RuntimeError:  # the dense integration failed: not a usable solution
            return None
        ev = evaluate(problem, traj)
        end_speed = float(np.abs(traj.qd[-1]).max())
        if not np.isfinite(end_speed) or end_speed > 1e-6 or ev.tracking_error.max() > 1e-5:
            return None  # a sign change across a pole, not a root
        idx = np.round(check.t / self.settings.dt).astype(int)
        guess = traj.q[idx]
        eig = check.reduced_hessian_eigenvalues(guess)
        is_min = bool(eig.min() > 0)
        polished = check.solve(guess)  # the discrete optimum nearest to it, for comparison
        moved = float(np.mean(np.abs(polished.Q - guess)))
        return {
            "objective": ev.kinetic_energy_integral,
            "minimum": is_min,
            "classification": "minimum" if is_min else "not a minimum",
            "min_reduced_hessian_eigenvalue": float(eig.min()),
            "discrete_objective": polished.objective,
            "discrete_mean_joint_difference_rad": moved,
            "start_configuration": q0.tolist(),
            "final_speed_rad_s": end_speed,
            "max_tracking_error_m": float(ev.tracking_error.max()),
            "_trajectory": traj,
            "_evaluation": ev,
        }

    def _report(self, problem: Problem, unique, minima, timings, summary) -> Result:
        """The result: the best minimum (else the lowest solution) with every solution ranked
        by objective [J s]; a failed result at rest at the seed when the scan found none."""
        best = (minima or unique or [None])[0]
        if best is None:
            q0 = problem.seed_configuration
            traj = JointTrajectory.from_positions(
                np.linspace(0, problem.task.duration, 3), np.repeat(q0[None], 3, 0)
            )
            return Result(self.kind, Status.FAILED, traj, evaluate(problem, traj),
                          message="the scan found no solution", timings=timings,
                          details={**summary, "optima": []})  # fmt: skip
        reports = []
        for rank, o in enumerate(unique):
            reports.append(
                {"rank": rank + 1, **{k: v for k, v in o.items() if not k.startswith("_")}}
            )
        if minima and not best["_evaluation"].continuity.ok():
            status = Status.DISCONTINUOUS
            message = f"best minimum {best['objective']:.6g}: " + (
                best["_evaluation"].continuity.message())
        elif minima:
            status = Status.SUCCESS
            message = (
                f"{len(unique)} solutions, {len(minima)} minima; best minimum "
                f"{best['objective']:.6g}"
            )
        else:
            status = Status.FAILED
            message = f"{len(unique)} solutions, none a minimum; lowest {best['objective']:.6g}"
        return Result(
            planner=self.kind,
            status=status,
            trajectory=best["_trajectory"],
            evaluation=best["_evaluation"],
            message=message,
            timings=timings,
            details={**summary, "optima": reports},
            optima=[o["_trajectory"] for o in unique],
        )


class _EndResidual:
    """F(q0) = nu(q(T))^T qd(T) / |nu| [rad/s]: the null-space velocity at T of the shot from
    rest at q0 [rad] (NaN when the shot fails)."""

    def __init__(self, shooter: Shooter, proj: ManifoldProjector, nv: int) -> None:
        """F for ``shooter``'s ODE, nu from ``proj``'s Jacobian, nv joint velocities."""
        self.shooter, self.proj, self.nv = shooter, proj, nv

    def __call__(self, q0: np.ndarray) -> float:
        """F(q0) [rad/s]."""
        z = self.shooter.end_state(q0)
        q, qd = z[: self.nv], z[self.nv :]
        if not np.all(np.isfinite(z)):
            return np.nan
        nu = null_vector(self.proj.jacobian(q))
        return float(nu @ qd / np.linalg.norm(nu))


def _bracket_roots(curve, is_closed: bool, idx, F, residual, proj) -> list[np.ndarray]:
    """The roots of F along one curve (K, n) [rad] sampled at indices ``idx`` with values F:
    each sign change (the wrap-around too on a closed curve) refined by Brent's method on the
    curve's parameter (xtol 1e-12), re-projected onto the manifold."""
    from scipy import optimize  # imported on use: start-up stays short

    def at(u):
        """The manifold point at curve parameter u (a fractional node index), re-projected."""
        k = int(np.floor(u)) % len(curve)
        w = u - np.floor(u)
        q = (1 - w) * curve[k] + w * curve[(k + 1) % len(curve)]
        return proj(q)

    roots = []
    brackets = range(len(idx) + 1) if is_closed else range(len(idx))
    for a, b in itertools.pairwise(brackets):
        ia, ib = idx[a % len(idx)], idx[b % len(idx)] + (len(curve) if b == len(idx) else 0)
        fa, fb = F[a % len(idx)], F[b % len(idx)]
        if not (np.isfinite(fa) and np.isfinite(fb)) or fa * fb > 0:
            continue
        try:
            u = optimize.brentq(lambda u: residual(at(u)), ia, ib, xtol=1e-12, rtol=1e-14)
        except ValueError:  # the bracket holds a point where the shot fails
            continue
        roots.append(at(u))
    return roots


def _merge_duplicates(robot, optima: list[dict]) -> list[dict]:
    """The solutions by objective, duplicates merged: trajectories within 1e-6 rad, revolute
    joints compared modulo 2 pi (the same root reached from two intervals, or from two 2 pi
    copies of the manifold on joints without limits)."""
    unique = []
    for o in sorted(optima, key=lambda o: o["objective"]):
        q = o["_trajectory"].q
        if not any(
            np.abs(robot.angle_difference(u["_trajectory"].q, q)).max() < 1e-6 for u in unique
        ):
            unique.append(o)
    return unique
