"""Beyond the thesis: every method on a drifting spacecraft (the shipped space problems
spacecraft_line_drift and spacecraft_line_wheels_drift: the Panda on panda_spacecraft with a
nonzero initial momentum h_0). LSV, LMKE and LSE with the base attitude free and held, the global
planner free and with an attitude limit; per run the whole system's kinetic-energy integral
[J s], the base's largest rotation from its start [rad], the largest tracking error [m], the
status, the gap to the global optimum and the momentum error: the largest relative distance of
Pinocchio's centroidal momentum (about the inertial origin) from h_0 over the plan's nodes.
Writes the ``space_drift`` section of REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_space_drift [--write] [--intervals N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

import ikopt
from ikopt.model.floating import momentum_base_velocity
from ikopt.planners import FloatingIbgkpPlanner, FloatingIbgkpSettings, LocalPlanner, LocalSettings
from scripts.report import ROOT, commit, machine, write_section

PROBLEMS = ("spacecraft_line_drift", "spacecraft_line_wheels_drift")
LOCAL = ("lsv", "lmke", "lse")
LIMIT = 1e-3  # [rad] the attitude limit of the global planner's limited runs


def momentum(robot, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Pinocchio's system momentum (6) about the inertial origin [N s, N m s]."""
    data = robot.model.createData()
    pin.computeCentroidalMomentum(robot.model, data, q, v)
    h, c = data.hg, data.com[0]
    return np.concatenate([h.linear, h.angular + np.cross(c, h.linear)])


def momentum_error(result) -> float:
    """max over the nodes of |h(q, v) - h_0| / |h_0| (Pinocchio's momentum of the plan)."""
    robot, traj = result.problem.robot, result.trajectory
    h0 = np.asarray(robot.momentum, dtype=float)
    h = np.array([momentum(robot, q, v) for q, v in zip(traj.q, traj.qd)])
    return float(np.max(np.linalg.norm(h - h0, axis=1)) / np.linalg.norm(h0))


def drift_energy(problem) -> float:
    """The kinetic-energy integral [J s] of the drift alone: the arm and wheels still, the
    system a rigid body carrying h_0 (its energy constant), over the task's duration."""
    robot = problem.robot
    q = np.asarray(problem.initial.configuration, dtype=float)
    v = np.zeros(robot.nv)
    v[:6] = momentum_base_velocity(robot, q)
    ke = 0.5 * v @ pin.crba(robot.model, robot.model.createData(), q) @ v
    return float(ke * problem.task.duration)


def row(name, label, attitude, r):
    ev = r.evaluation.summary()
    return {"problem": name, "method": label, "attitude": attitude, "status": r.status.value,
            "energy": float(r.evaluation.cost_integrals["kinetic_energy"]),
            "deviation": float(r.details["max_attitude_deviation_rad"]),
            "tracking": float(ev["max_tracking_norm"]), "momentum": momentum_error(r)}  # fmt: skip


def runs(name: str, intervals: int) -> list[dict]:
    """Every method on one problem: the local methods free and held, the global planner free
    and limited."""
    p = ikopt.load_problem(ROOT / "problems" / "space" / f"{name}.yaml")
    out = []
    for hold in (False, True):
        for m in LOCAL:
            r = LocalPlanner(LocalSettings(method=m, hold_attitude=hold, dt=0.001)).plan(p)
            out.append(row(name, f"local {m}", "held" if hold else "free", r))
            print(out[-1], flush=True)
    for limit in (np.inf, LIMIT):
        s = FloatingIbgkpSettings(intervals=intervals, max_attitude_deviation=limit)
        r = FloatingIbgkpPlanner(s).solve(p)
        label = "free" if limit == np.inf else f"<= {limit:g} rad"
        out.append(row(name, "ibgkp_floating", label, r))
        print(out[-1], flush=True)
    return out


def table(rows: list[dict]) -> list[str]:
    best = {r["problem"]: r["energy"] for r in rows
            if r["method"] == "ibgkp_floating" and r["attitude"] == "free"}  # fmt: skip
    lines = [
        "| problem | method | attitude | status | energy [J s] | gap | max attitude deviation "
        "[rad] | max tracking error [m] | momentum error |",
        "| --- | --- | --- | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        gap = "" if r["method"] == "ibgkp_floating" else \
            f"{(r['energy'] - best[r['problem']]) / best[r['problem']]:+.1%}"
        lines.append(f"| {r['problem']} | {r['method']} | {r['attitude']} | {r['status']} | "
                     f"{r['energy']:.5f} | {gap} | {r['deviation']:.3g} | {r['tracking']:.2g} | "
                     f"{r['momentum']:.1e} |")  # fmt: skip
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--write", action="store_true", help="write REPRODUCTION.md's section")
    ap.add_argument("--intervals", type=int, default=20, help="the global planner's grid N")
    args = ap.parse_args()
    start = time.perf_counter()
    rows = [r for name in PROBLEMS for r in runs(name, args.intervals)]
    wall = time.perf_counter() - start
    p = ikopt.load_problem(ROOT / "problems" / "space" / f"{PROBLEMS[0]}.yaml")
    h0 = ", ".join(f"{x:g}" for x in p.robot.momentum)
    body = "\n".join([
        f"Command: `python -m scripts.reproduce.reproduce_space_drift --write` — commit "
        f"{commit()}, {machine()}; {wall:.0f} s wall.",
        "",
        "The spacecraft of \"Every method on the spacecraft with an arm\" (without and with "
        f"the three wheels) on its 0.2 m line, drifting: h_0 = ({h0}) [N s, N m s] (linear, angular about the inertial "
        "origin; illustrative, stated in the problems' files). Local methods at dt = 0.001 s, "
        "the attitude free or held; ibgkp_floating on N = "
        f"{args.intervals} intervals, attitude free or within {LIMIT:g} rad of its start at "
        "every node. Energy: the whole system's kinetic-energy integral (Pinocchio, on each "
        "plan's own grid), which includes the drift's own: "
        f"{drift_energy(p):.5f} J s with the arm and wheels still. Gap: (local - global) / "
        "global against the free-attitude global optimum of the same problem. Momentum error: "
        "max over the nodes of |h - h_0| / |h_0|, h Pinocchio's centroidal momentum of the plan "
        "(a failed run's row describes the trajectory the planner returns, not a plan).",
        "",
        *table(rows),
    ])  # fmt: skip
    print(body)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "space_drift", body)


if __name__ == "__main__":
    main()
