"""How IBGKP's first level reaches a fixed end configuration: the candidates bent onto
it and projected back onto the path (``end_guess: blend``), the rollouts as they are, their
last node set to it by the variable bounds so that Ipopt pulls the rest (``clip``), and half
the multi-start's runs each way (``both``). On
the validation line (free start) and the chapter 6 line c1_line_7_8pi_040 (fixed start), for
end configurations spread over the path end's self-motion manifold (seeded projections of
uniform random configurations, farthest-point thinned), and at the full and a small search
(48 and 6 runs), each variant's multi-start
convergence, mean Ipopt iterations per first-level solve, distinct first-level optima, best
final objective and wall time (one process).

Usage: python -m scripts.bench.bench_end_guess [--ends 8] [--write]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from ikopt.config import load_problem
from ikopt.planners import IbgkpPlanner, IbgkpSettings
from ikopt.planners.candidates import farthest_points, joint_box
from ikopt.planners.ibgkp import EndGuess
from ikopt.problem import FinalCondition
from ikopt.task.projection import BatchProjector
from scripts.report import ROOT, commit, machine, write_section

PROBLEMS = {
    "validation line (free start)": "problems/validation_line.yaml",
    "c1_line_7_8pi_040 (fixed start)": "problems/chapter6/c1_line_7_8pi_040.yaml",
}
#: search -> IBGKP settings (one process): the validation line's (configs/global/case_1a.yaml),
#: and a small search (the tests' size: 100 candidates, 6 runs)
SEARCHES = {
    "48 runs": IbgkpSettings(first_dt=0.08, final_dt=0.01, initial_configurations=66,
                             n_runs=48, processes=1),
    "6 runs": IbgkpSettings(first_dt=0.08, final_dt=0.01, initial_configurations=8, n_runs=6,
                            candidates=100, processes=1),
}  # fmt: skip
#: two best objectives within this (relative) are the same optimum
SAME_RTOL = 1e-6


def end_configurations(problem, count: int, seed: int = 0) -> np.ndarray:
    """``count`` configurations on the path's end (error < 1e-12), spread by farthest-point
    selection from 40 count projected random ones."""
    rng = np.random.default_rng(seed)
    lo, hi = joint_box(problem)
    B = 40 * count
    Q = rng.uniform(lo, hi, size=(B, problem.robot.nq))
    Q, err = BatchProjector(problem.robot, problem.task, B)(
        Q, problem.task.end_value, iterations=60, max_step=0.5, tol=1e-13
    )
    pool = Q[err < 1e-12]
    return pool[farthest_points(pool, count, rng)]


def run(problem, search: str, guess: EndGuess) -> dict:
    settings = dataclasses.replace(SEARCHES[search], end_guess=guess)
    if problem.initial.kind.value == "fixed":
        settings = dataclasses.replace(settings, initial_configurations=1)
    t0 = time.perf_counter()
    res = IbgkpPlanner(settings, seed=0).solve(problem)
    d = res.details
    return {
        "objective": res.evaluation.objective,
        "status": res.status.value,
        "converged": f"{d['multi_start_converged']}/{d['multi_start_runs']}",
        "iterations": float(np.mean(d["multi_start_iterations"])),
        "distinct": d["first_level_distinct_optima"],
        "wall": time.perf_counter() - t0,
        "end": float(res.evaluation.violations["final_configuration"]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ends", type=int, default=8)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    rows, tally = [], []
    for label, path in PROBLEMS.items():
        base = load_problem(ROOT / path)
        for search in SEARCHES:
            lowest = dict.fromkeys(EndGuess, 0)
            for k, q_end in enumerate(end_configurations(base, args.ends)):
                problem = dataclasses.replace(base, final=FinalCondition(q_end))
                out = {g: run(problem, search, g) for g in EndGuess}
                best = min(m["objective"] for m in out.values())
                for g, m in out.items():
                    lowest[g] += m["objective"] <= best + SAME_RTOL * abs(best)
                q = ", ".join(f"{v:.3f}" for v in q_end)
                rows += [
                    f"| {label} | {search} | {k + 1}: ({q}) | {g.value} | {m['objective']:.6f} | "
                    f"{m['status']} | {m['converged']} | {m['iterations']:.1f} | "
                    f"{m['distinct']} | {m['end']:.1e} | {m['wall']:.1f} |"
                    for g, m in out.items()
                ]
            found = ", ".join(f"{g.value} on {n}" for g, n in lowest.items())
            tally.append(f"{label}, {search}: the lowest optimum of the three (within "
                         f"{SAME_RTOL:g} relative) found by {found} of the {args.ends} ends.")  # fmt: skip
    body = "\n".join([
        "### IBGKP's first-level guesses for a fixed end configuration",
        "",
        f"Command: `python -m scripts.bench.bench_end_guess --ends {args.ends} --write` — commit "
        f"{commit()}, {machine()}.",
        "",
        "IBGKP first dt 0.08 s, final dt 0.01 s, seed 0, one process; '48 runs': 66 initial "
        "configurations, the default candidate count; '6 runs': 8 initial configurations, 100 "
        "candidates (1 initial configuration at a fixed start); the end configurations spread "
        "over the end's self-motion manifold. Iterations: mean Ipopt iterations per first-level solve of "
        "the multi-start; distinct: first-level optima after clustering; end: max |q_N - q_T| "
        "[rad] of the reported plan.",
        "",
        "| problem | search | end configuration q_T [rad] | end_guess | best objective [J s] | "
        "status | converged | iterations | distinct | end | wall time [s] |",
        "| --- | --- | --- | --- | ---: | --- | ---: | ---: | ---: | ---: | ---: |",
        *rows,
        "",
        *tally,
    ])  # fmt: skip
    print(body)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_end_guess", body)


if __name__ == "__main__":
    main()
