"""IBGKP timing on the validation line (case 1a): the full run (wall time and per level, with the
multi-start in parallel processes and in one process), and the first-level NLP solved from the
same multi-start starts by Ipopt with exact derivatives and by scipy's SLSQP with
finite-difference gradients (what the thesis's fmincon did), as a ratio. Then every case's time.

Usage: python -m scripts.bench.bench_global [--repeats 3] [--slsqp-starts 48] [--write]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np
from scipy.optimize import minimize

from ikopt.config import load_run
from ikopt.planners.ibgkp import IbgkpPlanner
from ikopt.transcription.nlp import Transcription
from scripts.report import ROOT, commit, machine, write_section

CASES = [f"{c}{r}" for r in "abcde" for c in "123"]


def timed_run(cfg, processes: int, seed: int):
    planner = IbgkpPlanner(dataclasses.replace(cfg.settings, processes=processes), seed=seed)
    start = time.perf_counter()
    result = planner.solve(cfg.problem)
    return time.perf_counter() - start, result, planner


def slsqp(trans: Transcription, Q0: np.ndarray):
    p = trans.x_ref.reshape(-1, order="F")

    def f(x):
        return float(trans.evaluate_fn(x, p)[0])

    def g(x):
        return np.asarray(trans.evaluate_fn(x, p)[1]).ravel()[: trans.n_track]

    start = time.perf_counter()
    res = minimize(
        f, trans.variables(Q0), method="SLSQP", constraints=[{"type": "eq", "fun": g}],
        options={"maxiter": 1000, "ftol": 1e-12},
    )  # fmt: skip
    return time.perf_counter() - start, res


def planner_runs(cfg, args):
    """IBGKP on case 1a with two processes and one, args.repeats times each: {processes: (walls
    [s], last result, last planner)}."""
    runs = {}
    for processes in (2, 1):
        walls, last = [], None
        for rep in range(args.repeats):
            wall, result, planner = timed_run(cfg, processes, seed=rep)
            walls.append(wall)
            last = (result, planner)
        runs[processes] = (walls, *last)
        print(f"processes={processes}: median {statistics.median(walls):.3f} s over {walls}")
    return runs


def first_level_solvers(cfg, args, runs):
    """The first level solved from the multi-start's guesses by Ipopt and by SLSQP with finite
    differences (times [s], objectives, SLSQP successes)."""
    result, planner = runs[1][1], runs[1][2]
    trans = Transcription(cfg.problem, result.details["levels_intervals"][0])
    starts = planner.multi_start_guesses[: args.slsqp_starts]
    ip_time, sq_time, ip_obj, sq_obj, sq_ok = 0.0, 0.0, [], [], 0
    for Q0 in starts:
        out = trans.solve(Q0)
        ip_time += out.time
        ip_obj.append(out.objective)
        wall, res = slsqp(trans, Q0)
        sq_time += wall
        sq_obj.append(res.fun)
        sq_ok += bool(res.success)
    ratio = sq_time / ip_time
    print(f"first level from {len(starts)} starts: Ipopt {ip_time:.3f} s, SLSQP+FD {sq_time:.3f} s")
    return ip_obj, ip_time, ratio, sq_obj, sq_ok, sq_time, starts, trans


def case_walls():
    """One IBGKP solve of each validation case: (case, wall [s], status, best objective)."""
    case_rows = []
    for case in CASES:
        c = load_run(ROOT / f"configs/global/case_{case}.yaml")
        wall, res, _ = timed_run(c, c.settings.processes, seed=0)
        case_rows.append((case, wall, res.status.value, res.details["optima"][0]["objective"]))
        print(f"{case}: {wall:.2f} s {res.status.value}")
    return case_rows


def table_lines(
    starts, ratio, trans, args, runs, ip_obj, sq_ok, sq_time, sq_obj, ip_time, case_rows
):
    """The section's lines from the measurements."""
    med2, med1 = statistics.median(runs[2][0]), statistics.median(runs[1][0])
    timings = runs[2][1].timings
    lines = [
        "### Global planner IBGKP",
        "",
        f"Command: `python -m scripts.bench.bench_global --repeats {args.repeats} --slsqp-starts "
        f"{args.slsqp_starts} --write` — commit {commit()}, {machine()}.",
        "",
        "Full IBGKP run on the validation line (case 1a), thesis settings (66 start "
        "configurations, 1764 candidates, 48 multi-start runs, levels 13/25/50/100 intervals), "
        f"median of {args.repeats} seeds:",
        "",
        "| multi-start processes | median wall [s] | runs [s] | target [s] | thesis [s] |",
        "| ---: | ---: | --- | ---: | ---: |",
        f"| 2 | {med2:.3f} | {', '.join(f'{w:.3f}' for w in runs[2][0])} | 1.5 (stretch 0.5) | ~300 |",
        f"| 1 | {med1:.3f} | {', '.join(f'{w:.3f}' for w in runs[1][0])} | 1.5 (stretch 0.5) | ~300 |",
        "",
        "Per phase of the last 2-process run [s]:",
        "",
        "| " + " | ".join(timings) + " |",
        "| " + " | ".join("---:" for _ in timings) + " |",
        "| " + " | ".join(f"{v:.3f}" for v in timings.values()) + " |",
        "",
        f"First-level NLP ({trans.n_variables} variables) from the same {len(starts)} "
        "multi-start starts, one process:",
        "",
        "| solver | total [s] | per start [ms] | best objective [J s] | converged |",
        "| --- | ---: | ---: | ---: | ---: |",
        f"| Ipopt, exact derivatives (CasADi) | {ip_time:.3f} | {1e3 * ip_time / len(starts):.1f} "
        f"| {min(ip_obj):.6f} | {len(starts)} |",
        f"| SLSQP, finite-difference gradients (scipy) | {sq_time:.3f} | "
        f"{1e3 * sq_time / len(starts):.1f} | {min(sq_obj):.6f} | {sq_ok} |",
        f"| ratio SLSQP / Ipopt | {ratio:.0f}x | | | |",
        "",
        "Every case (one run each, seed 0, default processes; target 10 s each):",
        "",
        "| case | wall [s] | status | best objective |",
        "| --- | ---: | --- | ---: |",
    ]
    lines += [f"| {c} | {w:.2f} | {s} | {o:.6g} |" for c, w, s, o in case_rows]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--slsqp-starts", type=int, default=48)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    cfg = load_run(ROOT / "configs/global/case_1a.yaml")
    runs = planner_runs(cfg, args)
    ip_obj, ip_time, ratio, sq_obj, sq_ok, sq_time, starts, trans = first_level_solvers(
        cfg, args, runs
    )
    case_rows = case_walls()
    lines = table_lines(
        starts, ratio, trans, args, runs, ip_obj, sq_ok, sq_time, sq_obj, ip_time, case_rows
    )
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_global", text)


if __name__ == "__main__":
    main()
