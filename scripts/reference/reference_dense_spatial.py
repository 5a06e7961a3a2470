"""Dense multi-start references for the spatial problems with one degree of redundancy beside
IBGKP's best over 5 seeds.

For each config: IBGKP with seeds 0-4, then the dense reference of scripts/reference/dense_spatial.py
(>= 256 starts at equal arc length over every curve of the start value's self-motion manifold,
traced by null-space continuation; each start solved on its own at IBGKP's final grid). Prints a
Markdown table; --write puts it into REPRODUCTION.md.

Usage: python -m scripts.reference.reference_dense_spatial [--write] [--processes 2] [--configs NAME ...]
"""

from __future__ import annotations

import argparse
import time

from ikopt.config import load_run
from ikopt.planners import make_planner
from scripts.reference.dense_spatial import STARTS, dense_reference
from scripts.report import ROOT, commit, machine, write_section

CONFIGS = ("panda_pose_line", "ur5_torch")
SEEDS = (0, 1, 2, 3, 4)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--configs", nargs="+", default=list(CONFIGS))
    args = parser.parse_args()
    for name in args.configs:
        body = reference(name, args.processes)
        print(body, flush=True)
        if args.write:
            write_section(ROOT / "REPRODUCTION.md", f"reference_dense_spatial_{name}", body)


def reference(name: str, processes: int) -> str:
    """The Markdown section of one config: IBGKP over the seeds beside the dense reference."""
    cfg = load_run(ROOT / f"configs/spatial/{name}.yaml")
    bests, walls = [], []
    for seed in SEEDS:
        start = time.perf_counter()
        planner = make_planner(cfg.planner, cfg.settings, seed=seed)
        res = planner.solve(cfg.problem)
        walls.append(time.perf_counter() - start)
        bests.append(res.details["optima"][0]["objective"])
        print(f"{name} seed {seed}: {bests[-1]:.6f} ({walls[-1]:.1f} s)", flush=True)
    levels = res.details["levels_intervals"]
    ref = dense_reference(cfg.problem, levels[-1], processes=processes)
    dense = ref.best_objective
    gaps = [(b - dense) / dense for b in bests]
    row = (
        f"| {name} | {len(ref.curves)} | {len(ref.starts)} | {len(ref.outcomes)} | "
        f"{int(ref.feasible().sum())} | {dense:.6f} | "
        + " / ".join(f"{b:.6f}" for b in bests)
        + f" | {max(gaps):+.2e} | {sum(walls) / len(walls):.1f} | {ref.time:.1f} |"
    )
    lines = [
        f"### Dense reference for {name}",
        "",
        f"Command: `python -m scripts.reference.reference_dense_spatial --write --configs {name}` — "
        f"commit {commit()}, "
        f"{machine()}. Reference (scripts/reference/dense_spatial.py, no code shared with ikopt's candidate "
        f"generator): the start value's self-motion manifold traced by null-space continuation "
        f"from 200 random projections (every curve found), {STARTS} starts at equal joint-space arc "
        "length over all curves within the joint limits, each solved on its own at IBGKP's final "
        "grid from an LSV guess (Ipopt, tol 1e-10). IBGKP: the config as shipped, seeds 0-4. "
        "Worst gap = max over seeds of (IBGKP best - dense best) / dense best; the target is "
        "at most +0.5 %. Objectives: kinetic-energy integral [J s].",
        "",
        "| config | curves | starts | solves | converged | dense best | IBGKP best, seeds 0-4 "
        "| worst gap | IBGKP mean time [s] | dense time [s] |",
        "| --- | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: |",
        row,
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
