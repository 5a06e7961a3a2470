"""Minimum time along three IBGKP optima's paths: ikopt's frozen-redundancy minimum time against
TOPP-RA's on the same joint path and limits, and ikopt's free-redundancy minimum time.

For each problem (the validation line, the Panda pose line, the UR5 torch) IBGKP plans the
kinetic-energy optimum at the task's own law; its joint path q(sigma), the not-a-knot cubic
spline through its nodes at their arc length sigma, is then timed for minimum T under the joint
velocity and torque limits (the Panda's and the UR5's URDF limits, as their problems have them;
on the validation line, whose problem has none, |qd| <= 2 rad/s and |tau| <= (1.0, 0.5, 0.2)
N m): by TOPP-RA (``scripts/bench/toppra_reference.py``, torque constraint by collocation and by
interpolation) on N uniform grid points of sigma, by ikopt's frozen-path transcription
(``ikopt.minimum_time(..., redundancy="frozen")``) on N uniform time steps, and by ikopt with
the redundancy free as well (``redundancy="free"``, warm-started from the frozen optimum).
Every limit of the ikopt solutions is checked by ``ikopt.evaluate`` on the optimised timing.

    python -m scripts.bench.bench_minimum_time [--write] [--grids 100 400]

``--write`` puts the table into BENCHMARKS.md (its ``bench_minimum_time`` section).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = (
    ("validation line", "problems/validation_line.yaml", dict(first_dt=0.1, final_dt=0.01)),
    ("Panda pose line", "problems/spatial/panda_pose_line.yaml",
     dict(first_dt=0.1, final_dt=0.02, initial_configurations=8, n_runs=8)),
    ("UR5 torch", "problems/spatial/ur5_torch.yaml",
     dict(first_dt=0.1, final_dt=0.02, initial_configurations=8, n_runs=8)),
)  # fmt: skip
#: The validation line's limits (its problem has none): |qd| [rad/s], |tau| [N m].
PLANAR_VELOCITY, PLANAR_TORQUE = 2.0, (1.0, 0.5, 0.2)


def timed_problem(name: str, path: str):
    """The problem of ``path`` (the validation line with the limits above)."""
    import ikopt
    from ikopt.config.loader import load_problem

    problem = load_problem(ROOT / path)
    if name == "validation line":
        limits = (ikopt.JointVelocityLimit(np.full(3, PLANAR_VELOCITY)),
                  ikopt.JointTorqueLimit(np.array(PLANAR_TORQUE)))  # fmt: skip
        return problem, dataclasses.replace(problem, constraints=(*problem.constraints, *limits))
    return problem, problem


def limit_violation(ev) -> float:
    """The largest limit violation of an evaluation (0 when every limit holds)."""
    return max([0.0, *(float(v) for v in ev.violations.values())])


def run(grids: list[int]) -> list[dict]:
    import ikopt
    from ikopt.planners.minimum_time import start_path
    from scripts.bench.toppra_reference import toppra_minimum_time

    rows = []
    for name, path, settings in PROBLEMS:
        planned, problem = timed_problem(name, path)
        start = time.perf_counter()
        result = ikopt.plan(planned, "ibgkp", processes=1, **settings)
        plan_s = time.perf_counter() - start
        print(f"{name}: IBGKP {result.status.value} {result.evaluation.objective:.6g} in "
              f"{plan_s:.1f} s, {len(result.trajectory.t)} nodes", flush=True)  # fmt: skip
        joint_path = start_path(problem, result.trajectory)
        for n in grids:
            colloc, colloc_s = toppra_minimum_time(problem, joint_path, n, "collocation")
            interp, interp_s = toppra_minimum_time(problem, joint_path, n, "interpolation")
            frozen = ikopt.minimum_time(problem, result.trajectory, "frozen", intervals=n)
            free = ikopt.minimum_time(problem, result.trajectory, "free", intervals=n)
            row = {
                "problem": name, "nodes": len(result.trajectory.t), "N": n,
                "toppra_colloc": colloc, "toppra_interp": interp,
                "toppra_s": colloc_s + interp_s,
                "frozen": frozen.duration, "frozen_status": frozen.status,
                "frozen_s": frozen.time, "frozen_violation": limit_violation(frozen.evaluation),
                "free": free.duration, "free_status": free.status, "free_s": free.time,
                "free_violation": limit_violation(free.evaluation),
                "free_tracking": float(free.evaluation.tracking_error.max()),
            }  # fmt: skip
            rows.append(row)
            print(row, flush=True)
    return rows


def table(rows: list[dict]) -> list[str]:
    out = [
        "| path (IBGKP optimum, nodes) | N | TOPP-RA T [s] collocation / interpolation | ikopt "
        "frozen T [s] | frozen vs TOPP-RA interp. | ikopt free T [s] | free vs frozen | largest "
        "limit violation frozen / free | wall [s] TOPP-RA (both) / frozen / free (with its frozen "
        "start) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        ok = "" if r["frozen_status"] == r["free_status"] == "Solve_Succeeded" else (
            f" ({r['frozen_status']}, {r['free_status']})")  # fmt: skip
        out.append(
            f"| {r['problem']} ({r['nodes']}) | {r['N']} | {r['toppra_colloc']:.5f} / "
            f"{r['toppra_interp']:.5f} | {r['frozen']:.5f} | "
            f"{100 * (r['frozen'] / r['toppra_interp'] - 1):+.3f} % | {r['free']:.5f}{ok} | "
            f"{100 * (r['free'] / r['frozen'] - 1):+.1f} % | {r['frozen_violation']:.1e} / "
            f"{r['free_violation']:.1e} | {r['toppra_s']:.2f} / {r['frozen_s']:.1f} / "
            f"{r['free_s']:.1f} |"
        )
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--write", action="store_true", help="write the table into BENCHMARKS.md")
    ap.add_argument("--grids", type=int, nargs="+", default=[100, 400])
    args = ap.parse_args(argv)
    rows = run(args.grids)
    lines = table(rows)
    print("\n".join(lines))
    if args.write:
        from scripts.report import commit, machine, write_section

        grids = " ".join(str(n) for n in args.grids)
        body = "\n".join([
            "### Minimum time: frozen redundancy against TOPP-RA, and free redundancy",
            "",
            f"Command: `python -m scripts.bench.bench_minimum_time --write --grids {grids}` — "
            f"commit {commit()}, {machine()}. Each path is an IBGKP kinetic-energy optimum at "
            "the task's own law (its node count in brackets), frozen as the not-a-knot cubic "
            "spline q(sigma) through its nodes at their arc length; N: TOPP-RA's grid steps "
            "along sigma, ikopt's time steps (t_k = k T / N). Limits: the URDF's joint velocity "
            "and torque for the Panda and the UR5 (gravity on), |qd| <= "
            f"{PLANAR_VELOCITY:g} rad/s and |tau| <= {PLANAR_TORQUE} N m on the validation "
            "line. Rest to rest. Violations: `ikopt.evaluate` on the optimised timing (joint "
            "velocity [rad/s], torque [N m]).",
            "",
            *lines,
        ])  # fmt: skip
        write_section(ROOT / "BENCHMARKS.md", "bench_minimum_time", body)


if __name__ == "__main__":
    main()
