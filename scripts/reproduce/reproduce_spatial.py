"""Every spatial problem (problems/spatial/) with every planner: IBGKP (the shipped config in
configs/spatial/), and the local methods at dt = 0.001 s with error feedback K = 50 1/s (LSV,
LMKE, LSE, each damped, PMKE, PMCI). A table per problem: kinetic-energy and torque integrals,
gap to IBGKP's best (the global optimum found), the largest position and orientation tracking
errors (Pinocchio, through the evaluation) and wall time; --write puts it into REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_spatial [--write] [--problems NAME ...]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import ikopt
from ikopt.config import load_run
from ikopt.planners import make_planner
from ikopt.planners.local import start_configuration
from ikopt.problem import InitialCondition, InitialKind
from scripts.report import ROOT, commit, machine, write_section

PROBLEMS = ("panda_pose_line", "panda_pose_turn", "panda_pose_circle", "xarm7_waypoints",
            "ur5_torch")  # fmt: skip
LOCAL = {
    "LSV": {"method": "lsv"},
    "LMKE": {"method": "lmke"},
    "LSE": {"method": "lse"},
    "LSV damped (0.01)": {"method": "lsv", "damping": 0.01},
    "LMKE damped (0.01)": {"method": "lmke", "damping": 0.01},
    "LSE damped (0.01)": {"method": "lse", "damping": 0.01},
    "PMKE": {"method": "pmke"},
    "PMCI": {"method": "pmci"},
}
GAIN = 50.0  # [1/s]


def row(label: str, res, best: float | None, same_start: float | None, wall: float) -> str:
    s = res.evaluation.summary()
    ke = s["kinetic_energy_integral_Js"]
    gaps = ["-" if b is None else f"{(ke - b) / b:+.1%}" for b in (best, same_start)]
    return (
        f"| {label} | {res.status.value} | {ke:.4f} | {s['torque_integral_N2m2s']:.1f} | "
        f"{gaps[0]} | {gaps[1]} | "
        f"{s['max_tracking_error_m']:.1e} | {s['max_tracking_error_orientation_rad']:.1e} | "
        f"{s['max_limit_violation']:.1e} | {wall:.1f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--problems", nargs="+", default=list(PROBLEMS))
    args = parser.parse_args()
    for name in args.problems:
        body = reproduce(name)
        print(body, flush=True)
        if args.write:
            write_section(ROOT / "REPRODUCTION.md", f"reproduce_spatial_{name}", body)


def reproduce(name: str) -> str:
    """The Markdown section of one problem: every planner's row."""
    cfg = load_run(ROOT / f"configs/spatial/{name}.yaml")
    problem = cfg.problem
    start = time.perf_counter()
    glob = make_planner(cfg.planner, cfg.settings, seed=cfg.seed).solve(problem)
    wall = time.perf_counter() - start
    best = glob.evaluation.kinetic_energy_integral
    rows = [row(f"IBGKP ({len(glob.optima)} optima)", glob, None, None, wall)]
    print(rows[-1], flush=True)
    q0 = start_configuration(problem)  # where the local methods start
    fixed = dataclasses.replace(
        problem, initial=InitialCondition(InitialKind.FIXED, q0), check_reach=False
    )
    start = time.perf_counter()
    same = make_planner(cfg.planner, cfg.settings, seed=cfg.seed).solve(fixed)
    same_best = same.evaluation.kinetic_energy_integral
    rows.append(row("IBGKP, fixed start q0", same, best, None, time.perf_counter() - start))
    print(rows[-1], flush=True)
    for label, settings in LOCAL.items():
        start = time.perf_counter()
        try:
            res = ikopt.plan(problem, "local", feedback_gain=GAIN, indices=False, **settings)
        except ikopt.IkoptError as exc:
            rows.append(f"| {label} | error: {exc} | | | | | | | | |")
            continue
        rows.append(row(label, res, best, same_best, time.perf_counter() - start))
        print(rows[-1], flush=True)
    lines = [
        f"### Spatial problem {name}: every planner",
        "",
        f"Command: `python -m scripts.reproduce.reproduce_spatial --write --problems {name}` — commit "
        f"{commit()}, {machine()}. IBGKP: configs/spatial/{name}.yaml (first_dt 0.08 s, "
        "final_dt 0.01 s, 66 starts, 48 runs, seed 0); local methods at dt = 0.001 s with "
        f"feedback K = {GAIN:g} 1/s (PMKE/PMCI: Table 6-2's settings), all from the problem's "
        "start configuration q0. Gap = (KE - IBGKP best) / IBGKP best, against IBGKP with the "
        "start free on the self-motion manifold (the global optimum) and against IBGKP from the "
        "same fixed q0, both on their own grids (IBGKP's 0.01 s, the local methods' 0.001 s: "
        "the first-order scheme puts IBGKP's optima within 1 % of the continuous ones, "
        "README). Tracking errors: the largest over the nodes, position [m] and orientation "
        "[rad] (pose: |log3(R_ref^T R)|; position_axis: the angle of the tool axis). Wall times "
        "measured with other jobs on the machine: compare within a run only.",
        "",
        f"`problems/spatial/{name}.yaml` ({problem.task.describe()['space']}, "
        f"{problem.robot.name}, redundancy {problem.redundancy}):",
        "",
        "| method | status | KE integral [J s] | torque integral [N²m²s] | gap to IBGKP "
        "| gap to IBGKP from q0 | position error [m] | orientation error [rad] "
        "| limit violation | wall time [s] |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        *rows,
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
