"""Dense multi-start references for the global cases 1a-1d beside IBGKP's best.

For each case: IBGKP with the case's config, then the dense reference of tests/dense_reference.py
(256 starts at equal arc length round the whole self-motion manifold of the start point, both
elbow branches, analytic inverse kinematics; per start an LSV guess and, where it keeps the joint
limits, a fixed-last-link-angle guess; each solved on its own coarse-then-final, and for 1a also
directly on the final grid). Prints a Markdown table; --write puts it into REPRODUCTION.md.

With --cases planar_obstacle, the same reference on the validation line past a post
(configs/planar_obstacle_ibgkp.yaml; every guess solved with the obstacle constraint).

Usage: python -m scripts.reference.reference_dense [--write] [--processes 2] [--cases 1a 1b ... | planar_obstacle]
"""

from __future__ import annotations

import argparse
import time

from ikopt.config import load_run
from ikopt.planners import make_planner
from scripts.report import ROOT, commit, machine, write_section
from tests.dense_reference import STARTS, dense_reference

CASES = ("1a", "1b", "1c", "1d")
#: Other planar problems with a dense reference (the validation line past a post); each
#: writes its own REPRODUCTION.md section.
OTHER = {"planar_obstacle": "configs/planar_obstacle_ibgkp.yaml"}


def config_of(case: str) -> str:
    return OTHER.get(case, f"configs/global/case_{case}.yaml")


def solve_cases(args):
    """The dense reference solver on each case: its rows, total time [s] and the cases IBGKP is
    above."""
    rows, total, above = [], 0.0, []
    other = [c for c in args.cases if c in OTHER]
    cases = "" if args.cases == list(CASES) else " --cases " + " ".join(args.cases)
    for case in args.cases:
        cfg = load_run(ROOT / config_of(case))
        start = time.perf_counter()
        res = make_planner(cfg.planner, cfg.settings, seed=cfg.seed).solve(cfg.problem)
        wall = time.perf_counter() - start
        best = res.details["optima"][0]["objective"]
        levels = res.details["levels_intervals"]
        modes = [("coarse-then-final", levels[0]), ("direct", None)] if case == "1a" else []
        for mode, coarse in modes or [("coarse-then-final", levels[0])]:
            ref = dense_reference(cfg.problem, levels[-1], coarse, processes=args.processes)
            total += ref.time
            i = ref.best()
            rel = (best - ref.best_objective) / ref.best_objective
            q0 = ", ".join(f"{v:+.3f}" for v in ref.outcomes[i].Q[0])
            rows.append(
                f"| {case} | {mode} | {best:.6f} | {ref.best_objective:.6f} | {rel:+.1e} | "
                f"{len(ref.starts)} | {len(ref.outcomes)} | {ref.n_converged} | ({q0}) | "
                f"{wall:.1f} | {ref.time:.1f} |"
            )
            print(rows[-1], flush=True)
            if rel > 1e-3:
                above.append(f"{case} ({mode}, {rel:+.1%})")
    return above, cases, other, rows, total


def table_lines(cases, args, rows, above, total, other):
    """The section's lines from the rows."""
    lines = [
        f"### Dense reference for {', '.join(args.cases)}",
        "",
        f"Command: `python -m scripts.reference.reference_dense --write{cases}` — commit {commit()}, "
        f"{machine()}. "
        f"Reference (tests/dense_reference.py, independent of ikopt's candidate generator): {STARTS} "
        "starts at equal joint-space arc length round the whole self-motion manifold of the start "
        "point (both elbow branches, analytic two-link inverse kinematics of the wrist for each "
        "absolute angle of the last link), those outside the case's joint limits dropped; from each "
        "start an LSV guess and, where it keeps the joint limits at every node, one holding the last "
        "link's absolute angle; every guess solved on its own with Ipopt (no ranking, no "
        "clustering): coarse-then-final = IBGKP's first grid (13 intervals), then the final grid "
        "(100 intervals) from the cubic spline of each converged coarse solution; direct = the "
        "final grid only. Relative difference = (IBGKP - dense) / dense: positive means the dense "
        "reference found something lower. tests/test_ibgkp.py asserts it is at most +0.1% on 1a-1d "
        "(the other cases: slow tests). Objectives in J s (cost 1) or N²m²s (costs 2, 3).",
        "",
        "| case | dense mode | IBGKP best | dense best | relative difference | #starts | #solves "
        "| #converged | dense best's q(0) [rad] | IBGKP time [s] | dense time [s] |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: |",
        *rows,
        "",
        f"Total dense time: {total:.1f} s with {args.processes} processes."
        + (
            " The obstacle's clearance rows (ikopt/constraints/clearance.py) are constraints of "
            "every dense solve; IBGKP ranks colliding candidates behind the clear ones."
            if other
            else ""
        ),
        ""
        if other
        else "On 1b-1d only LSV "
        "guesses remain (holding the last link's angle would bend the elbow past 120 deg), and about "
        "half of them (mostly starts with q1 > 0 and the elbow angle q2 < 0) end infeasible at the "
        "coarse level: with Table 4-2's joint limits only part of the manifold leads to a motion "
        "that tracks the whole line (ERRATA.md).",
        "",
        "IBGKP's best lies above the dense reference's by more than 0.1% on: "
        + (", ".join(above) if above else "none")
        + ".",
    ]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--cases", nargs="+", default=list(CASES), help="cases to run (e.g. 2e)")
    args = parser.parse_args()
    above, cases, other, rows, total = solve_cases(args)
    lines = table_lines(cases, args, rows, above, total, other)
    text = "\n".join(lines)
    print(text)
    if args.write:
        section = "reference_dense" + "".join(f"_{c}" for c in other)
        write_section(ROOT / "REPRODUCTION.md", section, text)


if __name__ == "__main__":
    main()
