"""Free timing along the path with the duration fixed: how much lower the optimum goes than on
the task's own time law, from the same redundancy start, on the validation line
(problems/validation_line.yaml, the quick start's problem) and the Panda pose line
(problems/spatial/panda_pose_line.yaml), and what the kinetic energy does with the timing free;
into REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_timing [--write]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from ikopt.config import load_problem
from ikopt.evaluation import JointTrajectory, evaluate
from ikopt.planners.ibgkp import IbgkpPlanner, IbgkpSettings
from ikopt.problem.timing import FreeTiming
from ikopt.task.projection import project
from ikopt.transcription.nlp import Transcription
from ikopt.transcription.timed import TimedTranscription
from scripts.report import ROOT, commit, machine, write_section

LINES = (  # label, problem, intervals
    ("validation line (planar 3R, 0.40 m, 1 s)", "problems/validation_line.yaml", 100),
    ("Panda pose line (0.30 m, 1 s, limits)", "problems/spatial/panda_pose_line.yaml", 40),
    (
        "xArm7 waypoint pose path (2 s, limits; s in [s])",
        "problems/spatial/xarm7_waypoints.yaml",
        20,
    ),
    (
        "validation line, electrical energy [J] (actuator model)",
        "problems/electrical/validation_line.yaml",
        100,
    ),
)
QUICKSTART = IbgkpSettings(first_dt=0.08, final_dt=0.01, initial_configurations=66, n_runs=48)
ACCELERATIONS = (None, 5.0, 2.0)  # [m/s^2] path acceleration bounds of the third table


def start_trajectory(problem, trans: Transcription) -> np.ndarray:
    """The redundancy start: the problem's seed configuration carried along the fixed law's
    reference by Gauss-Newton projection (nodes, nq) [rad]."""
    Q, q = [], problem.seed_configuration
    for x in trans.x_ref.T:
        q, _ = project(problem.robot, problem.task, q, x)
        Q.append(q)
    return np.array(Q)


def checked(problem, trans, out) -> dict:
    """A solve's objective, Pinocchio's evaluation of it (tracking against p(s_k), objective),
    the smallest step of s, the path speed's peak and the largest path acceleration."""
    traj = JointTrajectory.from_positions(trans.t, out.Q, problem.initial.zero_velocity)
    if out.timing is not None:
        traj = dataclasses.replace(traj, path_parameter=out.timing)
    ev = evaluate(problem, traj)
    row = {"objective": out.objective, "evaluated": ev.objective, "status": out.status,
           "iterations": out.iterations, "time": out.time,
           "tracking": float(ev.tracking_error.max()), "violation": out.violation}  # fmt: skip
    if out.timing is not None:
        r = trans.rates(out.timing)
        row["min_step"] = float(np.min(np.diff(out.timing)))
        row["peak_rate"] = float(r.max())
        row["max_acc"] = float(np.abs(np.diff(r) / trans.dt).max())
    return row


def same_start_table() -> tuple[str, list[dict]]:
    rows, lines = [], []
    lines += [
        "| line | grid | fixed law | free, at rest | drop | free, free end speed | drop | "
        "max node tracking (free) | min s step | solve fixed / free [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, path, n in LINES:
        problem = load_problem(ROOT / path)
        fixed_trans = Transcription(problem, n)
        fixed = fixed_trans.solve(start_trajectory(problem, fixed_trans))
        fx = checked(problem, fixed_trans, fixed)
        results = {}
        for rest in (True, False):
            t0 = time.perf_counter()
            trans = TimedTranscription(problem, n, timing=FreeTiming(rest=rest))
            build = time.perf_counter() - t0
            out = trans.solve(fixed.Q)  # warm start: the fixed-law optimum, s_k = s(t_k)
            results[rest] = {**checked(problem, trans, out), "build": build}
        rest, free = results[True], results[False]
        rows.append({"line": label, "fixed": fx, "rest": rest, "free": free})
        lines.append(
            f"| {label} | {n} intervals | {fx['objective']:.6f} | {rest['objective']:.6f} | "
            f"{100 * (1 - rest['objective'] / fx['objective']):.1f} % | {free['objective']:.6f} "
            f"| {100 * (1 - free['objective'] / fx['objective']):.1f} % | "
            f"{max(rest['tracking'], free['tracking']):.1e} | "
            f"{min(rest['min_step'], free['min_step']):.1e} | "
            f"{fx['time']:.2f} / {rest['time']:.2f} |"
        )
    return "\n".join(lines), rows


def ibgkp_table() -> str:
    problem = load_problem(ROOT / LINES[0][1])
    free = IbgkpPlanner(QUICKSTART, seed=0).solve(dataclasses.replace(problem, timing=FreeTiming()))
    lines = [
        "| optimum | fixed law [J s] | free timing [J s] | drop | status |",
        "|---|---|---|---|---|",
    ]
    for rep in free.details["optima"]:
        f0, f1 = rep["fixed_law_objective"], rep["objective"]
        lines.append(f"| {rep['rank']} | {f0:.6f} | {f1:.6f} | {100 * (1 - f1 / f0):.1f} % | "
                     f"{rep['status']} |")  # fmt: skip
    t = free.timings
    lines.append("")
    lines.append(
        f"Best: {free.evaluation.objective:.6f} J s against the fixed law's best "
        f"{min(r['fixed_law_objective'] for r in free.details['optima']):.6f} J s; max node "
        f"tracking error {free.evaluation.tracking_error.max():.1e} m; the free-timing step "
        f"took {t['build_free_timing']:.2f} s to build and {t['free_timing']:.2f} s for "
        f"{len(free.details['optima'])} solves (total {t['total']:.2f} s)."
    )
    return "\n".join(lines)


def kinetic_spread(problem, trans, out) -> str:
    """The smallest and largest kinetic energy [J] of the nodes 2..N-2 (away from the ends)."""
    traj = JointTrajectory.from_positions(trans.t, out.Q, problem.initial.zero_velocity)
    if out.timing is not None:
        traj = dataclasses.replace(traj, path_parameter=out.timing)
    ke = evaluate(problem, traj).kinetic_energy[2:-2]
    return f"{ke.min():.4f} / {ke.max():.4f}"


def acceleration_table() -> str:
    _, path, n = LINES[0]
    problem = load_problem(ROOT / path)
    fixed_trans = Transcription(problem, n)
    fixed = fixed_trans.solve(start_trajectory(problem, fixed_trans))
    law = fixed_trans.problem.task.trajectory.profile(fixed_trans.t)
    lines = [
        "| timing | objective [J s] | path speed at t = dt [m/s] | peak path speed [m/s] | "
        "largest path acceleration [m/s^2] | kinetic energy over the inner nodes, min / max [J] |",
        "|---|---|---|---|---|---|",
        f"| fixed law (smooth profile) | {fixed.objective:.6f} | {law[1][1]:.4f} | "
        f"{law[1].max():.4f} | {np.abs(law[2]).max():.3f} | "
        f"{kinetic_spread(problem, fixed_trans, fixed)} |",
    ]
    for a in ACCELERATIONS:
        trans = TimedTranscription(problem, n, timing=FreeTiming(max_acceleration=a))
        out = trans.solve(fixed.Q)
        r = trans.rates(out.timing)
        name = "free, at rest" + ("" if a is None else f", max_acceleration {a:g}")
        lines.append(f"| {name} | {out.objective:.6f} | {r[1]:.4f} | {r.max():.4f} | "
                     f"{np.abs(np.diff(r) / trans.dt).max():.3f} | "
                     f"{kinetic_spread(problem, trans, out)} |")  # fmt: skip
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="update REPRODUCTION.md")
    args = parser.parse_args()
    same, _ = same_start_table()
    print(same)
    ibgkp = ibgkp_table()
    print(ibgkp)
    acc = acceleration_table()
    print(acc)
    text = f"""### Free timing along the path, duration fixed

The timing freed on a fixed duration T (`timing: {{kind: free}}`, docs/timing.md): the path
parameter s_k at every node is a decision variable (monotone, s_0 and s_N at the path's ends, at
rest at both ends unless said otherwise), the tracking rows e(q_k, p(s_k)) = 0 with the path's
exact CasADi derivatives. Generated by `python -m scripts.reproduce.reproduce_timing --write` at commit
{commit()} on {machine()}.

**Same redundancy start.** The fixed-law optimum from the problem's seed configuration carried
along the path (Gauss-Newton projection, then Ipopt), then the free-timing NLP warm-started from
it (s_k = the smooth profile's s(t_k)). "At rest": path speed zero at both ends (the last node's
step is zero); "free end speed": only the joints' own qd(0) = 0. On the waypoint path the
parameter is the spline's own time. Objectives: the kinetic-energy integral [J s], but the last
row's, the electrical energy drawn from the supply [J] (copper losses and friction priced). Tracking: Pinocchio's forward
kinematics against p(s_k) at every node. Solve times: both with the per-node structured
derivatives (the node functions compiled and cached by an earlier run).

{same}

**IBGKP** (the quick start's settings: 0.08 s then 0.01 s, 66 start configurations, 48 runs),
the timing freed in the final refinement from each fixed-law optimum:

{ibgkp}

**What kinetic energy does with the timing free.** With T fixed the problem is well posed:
every solve above converged, and the optimum spreads the path more evenly over T than the smooth
profile's bell (peak 2 L / T): its kinetic energy is nearly constant in time away from the ends
(the last column below), as the continuous problem's first integral says it must (the
integrand does not depend on time, so the kinetic energy is conserved along an optimum; the path
speed is then higher where the arm's inertia along the path is lower). It does not
price how the motion starts and stops: at rest the path speed still jumps in the first step (the
path speed at t = dt below) and drops to zero in the last one (the largest path acceleration
below; the zero last step is also why the smallest step of s in the first table is 0); only a
bound on the path acceleration (`max_acceleration`) makes both ends gradual, at a cost. A cost
with copper losses or a torque term, or the limits, is what shapes the timing's ends (validation
line, {LINES[0][2]} intervals, from the same start):

{acc}
"""
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "reproduce_timing", text)


if __name__ == "__main__":
    main()
