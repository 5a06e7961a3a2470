"""The same transcribed NLP solved by ikopt and by Drake's MathematicalProgram (IPOPT, SNOPT)
from the same starts. Needs the optional ``bench`` extra
(``pip install -e .[bench]``: pydrake).

The NLP (both sides): decision variables the joint positions q_0..q_N on a uniform grid of N
intervals; qd and qdd the backward differences of eq. 3-20 (qd_0 = 0, qdd_0 = qdd_1); cost the
rectangle sum of dt * 1/2 qd_k^T M(q_k) qd_k [J s]; exact tracking of the task at every node;
the joint position limits as bounds; on the Panda the URDF's joint velocity limits (linear in the
variables) and torque limits (rigid-body inverse dynamics with gravity) at every node.

What is the same: the variables, the difference scheme, the cost, the constraints and their
bounds, the starts (weighted-pseudoinverse trajectories of ikopt's GKP, seed 0), Ipopt's tol,
constr_viol_tol and max_iter where the solver takes them. What differs: Drake's dynamics and
kinematics come from its own MultibodyPlant, built from a URDF this script writes from the robot's
Pinocchio model (the same joint placements, axes, masses, centres of mass and inertias; checked
against Pinocchio at a random state below), differentiated by Drake's AutoDiffXd; Drake's IPOPT
gets no Hessian (MathematicalProgram has none: limited-memory quasi-Newton), SNOPT is SQP with
quasi-Newton; the pose's orientation is held by the skew part of R_ref^T R(q) = 0 (3 rows, zero
exactly where R = R_ref near it) where ikopt uses its own rotation error. ikopt: exact Hessians
from the per-node derivatives, Ipopt with MUMPS.

    python -m scripts.bench.bench_peers --write
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

from ikopt.config import load_problem
from ikopt.local.methods import random_spd
from ikopt.planners.candidates import start_configurations, weighted_trajectories
from ikopt.transcription.nlp import IpoptOptions, Transcription
from scripts.report import ROOT, commit, machine, write_section

CASES = {
    "validation line (planar3r)": ROOT / "problems" / "validation_line.yaml",
    "Panda pose line": ROOT / "problems" / "spatial" / "panda_pose_line.yaml",
}


def urdf_from_model(model: pin.Model) -> str:
    """A URDF of the revolute chain ``model`` (bodies body_0..body_n, joints j_1..j_n)."""
    parts = ['<?xml version="1.0"?>', '<robot name="ikopt_model">', '<link name="body_0"/>']
    for i in range(1, model.njoints):
        kind = model.joints[i].shortname()
        if kind not in ("JointModelRZ", "JointModelRY", "JointModelRX"):
            raise ValueError(f"joint {kind} not written by this script")
        axis = {"X": "1 0 0", "Y": "0 1 0", "Z": "0 0 1"}[kind[-1]]
        Y = model.inertias[i]
        c, In = Y.lever, Y.inertia
        parts.append(
            f'<link name="body_{i}"><inertial><origin xyz="{float(c[0])!r} {float(c[1])!r} {float(c[2])!r}" '
            f'rpy="0 0 0"/><mass value="{float(Y.mass)!r}"/><inertia ixx="{float(In[0, 0])!r}" '
            f'ixy="{float(In[0, 1])!r}" ixz="{float(In[0, 2])!r}" iyy="{float(In[1, 1])!r}" iyz="{float(In[1, 2])!r}" '
            f'izz="{float(In[2, 2])!r}"/></inertial></link>'
        )
        M = model.jointPlacements[i]
        p, rpy = M.translation, pin.rpy.matrixToRpy(M.rotation)
        parts.append(
            f'<joint name="j_{i}" type="continuous"><parent link="body_{model.parents[i]}"/>'
            f'<child link="body_{i}"/><origin xyz="{float(p[0])!r} {float(p[1])!r} {float(p[2])!r}" '
            f'rpy="{float(rpy[0])!r} {float(rpy[1])!r} {float(rpy[2])!r}"/><axis xyz="{axis}"/></joint>'
        )
    parts.append("</robot>")
    return "\n".join(parts)


class DrakeNlp:
    """The transcribed NLP of ``problem`` on ``intervals`` steps as a Drake MathematicalProgram."""

    def _add_tracking_and_limits(self, N, Q, ref, rows, problem, ref_positions, prog):
        """The kinetic-energy cost, the tracking constraints at every node and the path
        constraints (joint velocity and torque limits) of the program."""
        dt = self.dt
        for k in range(1, N + 1):  # KE_0 = 0: qd_0 = 0
            prog.AddCost(lambda x, k=k: dt * self._ke(x), np.concatenate([Q[k], Q[k - 1]]))
        for k in range(N + 1):
            xr = ref_positions[k]
            if self.pose:
                Rr = ref[k, 3:].reshape(3, 3)
                prog.AddConstraint(lambda x, xr=xr, Rr=Rr: self._pose_error(x, xr, Rr),
                                   np.zeros(6), np.zeros(6), Q[k])  # fmt: skip
            else:
                prog.AddConstraint(lambda x, xr=xr: self._position(x)[rows] - xr,
                                   np.zeros(len(rows)), np.zeros(len(rows)), Q[k])  # fmt: skip
        for c in problem.path_constraints():
            lo, hi = c.bounds()
            name = type(c).__name__
            for k in range(1, N + 1):
                if name == "JointVelocityLimit":  # qd_k = (q_k - q_{k-1}) / dt
                    A = np.hstack([np.eye(self.nq), -np.eye(self.nq)]) / dt
                    prog.AddLinearConstraint(A, lo, hi, np.concatenate([Q[k], Q[k - 1]]))
                elif name == "JointTorqueLimit":
                    if k == 1:  # node 0: qd_0 = 0, qdd_0 = qdd_1 = (q_1 - q_0) / dt^2
                        v = np.concatenate([Q[1], Q[0]])
                        prog.AddConstraint(lambda x: self._torque(x, 0), lo, hi, v)
                    v = np.concatenate([Q[j] for j in range(k, max(k - 3, -1), -1)])
                    prog.AddConstraint(lambda x, k=k: self._torque(x, k), lo, hi, v)
                else:
                    raise ValueError(f"{name} is not written by this script")

    def __init__(self, problem, intervals: int) -> None:
        from pydrake.all import (
            AutoDiffXd,
            MathematicalProgram,
            MultibodyForces_,
            MultibodyPlant,
            Parser,
        )

        robot = problem.robot
        model = robot.model
        plant = MultibodyPlant(0.0)
        Parser(plant).AddModelsFromString(urdf_from_model(model), "urdf")
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("body_0"))
        plant.mutable_gravity_field().set_gravity_vector(np.asarray(model.gravity.linear))
        plant.Finalize()
        self.plants = {float: plant, AutoDiffXd: plant.ToAutoDiffXd()}
        self.contexts = {k: p.CreateDefaultContext() for k, p in self.plants.items()}
        self.forces = {float: MultibodyForces_[float](plant),
                       AutoDiffXd: MultibodyForces_[AutoDiffXd](self.plants[AutoDiffXd])}  # fmt: skip
        frame = model.frames[model.getFrameId(robot.ee_frame)]
        self.ee_body = f"body_{frame.parentJoint}"
        self.ee_offset = frame.placement.translation.reshape(3, 1)
        self.ee_rotation = frame.placement.rotation
        self.robot, self.problem = robot, problem
        task = problem.task
        self.nq, N = robot.nq, intervals
        self.dt = task.duration / N
        t = np.linspace(0.0, task.duration, N + 1)
        self.pose = task.dim == 6
        rows = list(robot.task_space.rows) if not self.pose else None
        ref = task.reference(t).value  # pose: position [m], then the rotation row by row
        ref_positions = ref[:, :3] if self.pose else ref
        prog = MathematicalProgram()
        Q = prog.NewContinuousVariables(N + 1, self.nq, "q")
        self.prog, self.Q = prog, Q
        box = problem.position_bounds()
        if box is not None:
            for k in range(N + 1):
                prog.AddBoundingBoxConstraint(box[0], box[1], Q[k])
        self._add_tracking_and_limits(N, Q, ref, rows, problem, ref_positions, prog)
        self.t = t

    def _kind(self, x):
        from pydrake.all import AutoDiffXd

        return float if x.dtype == float else AutoDiffXd

    def _set(self, x_q, x_v=None):
        kind = self._kind(x_q)
        plant, ctx = self.plants[kind], self.contexts[kind]
        plant.SetPositions(ctx, x_q)
        plant.SetVelocities(ctx, x_v if x_v is not None else np.zeros(self.nq, dtype=x_q.dtype))
        return plant, ctx, kind

    def _ke(self, x):
        n = self.nq
        q, qd = x[:n], (x[:n] - x[n:]) / self.dt
        plant, ctx, _ = self._set(q, qd)
        return plant.CalcKineticEnergy(ctx)

    def _position(self, q):
        plant, ctx, _ = self._set(q)
        body = plant.GetFrameByName(self.ee_body)
        p = plant.CalcPointsPositions(
            ctx, body, self.ee_offset.astype(q.dtype), plant.world_frame()
        )
        return p.ravel()

    def _pose_error(self, q, xr, R_ref):
        plant, ctx, _ = self._set(q)
        body = plant.GetFrameByName(self.ee_body)
        R = plant.CalcRelativeRotationMatrix(ctx, plant.world_frame(), body).matrix()
        E = R_ref.T @ (R @ self.ee_rotation)
        skew = 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
        return np.concatenate([self._position(q) - xr, skew])

    def _torque(self, x, k: int):
        """Rigid-body torques [N m] at node k from (q_k, q_{k-1}[, q_{k-2}]); node 0 from
        (q_1, q_0)."""
        n, dt = self.nq, self.dt
        if k == 0:
            q1, q0 = x[:n], x[n:]
            q, qd, qdd = q0, 0 * q0, (q1 - q0) / dt**2
        else:
            qd = (x[:n] - x[n : 2 * n]) / dt
            qd_prev = (x[n : 2 * n] - x[2 * n :]) / dt if k >= 2 else 0 * qd
            q, qdd = x[:n], (qd - qd_prev) / dt
        plant, ctx, kind = self._set(q, qd)
        forces = self.forces[kind]
        forces.SetZero()
        return plant.CalcInverseDynamics(ctx, qdd, forces) - plant.CalcGravityGeneralizedForces(ctx)

    def check_against_pinocchio(self, rng) -> float:
        """Largest |KE, torque, position| difference to Pinocchio at a random state."""
        q, qd, qdd = (rng.uniform(-1, 1, self.nq) for _ in range(3))
        m, d = self.robot.model, self.robot.model.createData()
        tau = pin.rnea(m, d, q, qd, qdd)
        ke = pin.computeKineticEnergy(m, d, q, qd)
        pos = self.robot.frame_placement(q, self.robot.ee_frame).translation
        plant, ctx, _ = self._set(q, qd)
        forces = self.forces[float]
        forces.SetZero()
        tau_d = plant.CalcInverseDynamics(ctx, qdd, forces) - plant.CalcGravityGeneralizedForces(
            ctx
        )
        return float(max(np.max(np.abs(tau - tau_d)), abs(ke - plant.CalcKineticEnergy(ctx)),
                         np.max(np.abs(pos - self._position(q)))))  # fmt: skip

    def solve(self, solver_name: str, Q0: np.ndarray, time_limit: float):
        from pydrake.all import IpoptSolver, SnoptSolver, SolverOptions

        solver = IpoptSolver() if solver_name == "ipopt" else SnoptSolver()
        opts = SolverOptions()
        o = IpoptOptions()
        if solver_name == "ipopt":
            sid = solver.solver_id()
            opts.SetOption(sid, "tol", o.tol)
            opts.SetOption(sid, "constr_viol_tol", o.constr_viol_tol)
            opts.SetOption(sid, "acceptable_tol", o.acceptable_tol)
            opts.SetOption(sid, "max_iter", o.max_iter)
            opts.SetOption(sid, "max_wall_time", time_limit)
            opts.SetOption(sid, "mu_strategy", "adaptive")
        else:
            sid = solver.solver_id()
            opts.SetOption(sid, "Time limit", time_limit)
        t0 = time.perf_counter()
        self.prog.SetInitialGuess(self.Q, Q0)
        res = solver.Solve(self.prog, None, opts)
        el = time.perf_counter() - t0
        Q = res.GetSolution(self.Q)
        return Q, bool(res.is_success()), el


def starts(problem, count: int, intervals: int) -> list[np.ndarray]:
    """``count`` weighted-pseudoinverse trajectories on the grid (ikopt's GKP, seed 0)."""
    rng = np.random.default_rng(0)
    S = start_configurations(problem, count, rng)
    W = random_spd(count, problem.robot.nv, rng)
    return list(weighted_trajectories(problem, S, W, intervals, 4))


def measure(args):
    """Every peer solver and IBGKP on each case: one row each."""
    rows = []
    for label, path in CASES.items():
        problem = load_problem(path)
        count = args.starts if "validation" in label else args.panda_starts
        guesses = starts(problem, count, args.intervals)
        trans = Transcription(problem, args.intervals)
        drake = DrakeNlp(problem, args.intervals)
        check = drake.check_against_pinocchio(np.random.default_rng(1))
        print(f"{label}: Drake vs Pinocchio at a random state: {check:.2e}")
        results = {"ikopt (Ipopt, exact Hessian)": [], "Drake IPOPT": [], "Drake SNOPT": []}
        for Q0 in guesses:
            o = trans.solve(Q0)
            results["ikopt (Ipopt, exact Hessian)"].append(
                (o.time, o.converged, o.objective, o.violation)
            )
            for name, key in (("Drake IPOPT", "ipopt"), ("Drake SNOPT", "snopt")):
                Q, ok, el = drake.solve(
                    key,
                    np.clip(Q0, *(problem.position_bounds() or (-np.inf, np.inf))),
                    args.time_limit,
                )
                x = trans.variables(Q)
                f, g = trans.evaluate_fn(x, trans.x_ref.reshape(-1, order="F"))
                viol, _ = trans.violation(x, np.asarray(g).ravel())
                results[name].append((el, ok, float(f), viol))
            print({k: v[-1] for k, v in results.items()})
        for name, r in results.items():
            times = [a[0] for a in r]
            ok = [a for a in r if a[1] and a[3] <= 1e-6]
            best = min((a[2] for a in ok), default=float("nan"))
            rows.append((label, name, np.median(times), len(ok), len(r), best, check))
    return rows


def table_lines(rows):
    """The section's table and checks from the rows."""
    lines = [
        "| problem | solver | median per solve [s] | successes | best objective [J s] |",
        "| --- | --- | ---: | ---: | ---: |",
    ]
    lines += [f"| {a} | {b} | {c:.3g} | {d}/{e} | {f:.6g} |" for a, b, c, d, e, f, _ in rows]
    checks = {a: g for a, *_, g in rows}
    return checks, lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--intervals", type=int, default=100)
    ap.add_argument("--starts", type=int, default=6, help="starts on the validation line")
    ap.add_argument("--panda-starts", type=int, default=2, help="starts on the Panda pose line")
    ap.add_argument("--time-limit", type=float, default=120.0, help="per Drake solve [s]")
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    rows = measure(args)
    checks, lines = table_lines(rows)
    body = (
        "### The same NLP solved by peers\n\n"
        f"Command: `python -m scripts.bench.bench_peers --starts {args.starts} --panda-starts "
        f"{args.panda_starts} --time-limit {args.time_limit:g} --write` — commit {commit()}, "
        f"{machine()}. {args.intervals} intervals, free start, kinetic-energy cost; the same "
        "starts (weighted-pseudoinverse trajectories, seed 0) for every solver, one process. "
        "A success is a solver-reported success with the solution's largest constraint or bound "
        "violation, evaluated by ikopt's transcription, at most 1e-6; the objective of every "
        "solution is evaluated by ikopt's transcription. Drake's plant against Pinocchio at a "
        "random state (largest |torque|, |KE|, |position| difference): "
        + ", ".join(f"{k} {v:.1e}" for k, v in checks.items())
        + ". What is the same and what differs: the docstring of scripts/bench/bench_peers.py.\n\n"
        + "\n".join(lines)
        + "\n"
    )
    print(body)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_peers", body)


if __name__ == "__main__":
    main()
