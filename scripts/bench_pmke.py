"""PMKE/PMCI prediction latency: median and 99th-percentile time per update (the whole update:
warm-start guess, SQP solve, spline fit) on planar3r and the Panda, and the wall time of a whole
1 s trajectory at dt = 0.001 s. Every repeat runs the trajectory with the compiled prediction
solve (ikopt.local.prediction_solver, when available) and, interleaved, with the interpreted
solver; the per-part medians (seed from the last spline, Gauss-Newton guess, solve) come from
timers around those calls in the same runs.

Usage: python scripts/bench_pmke.py [--repeats 5] [--write]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _report import ROOT, commit, machine, write_section

from ikopt.local import LSV, EngineSettings, run_batch
from ikopt.local.predictive import PredictionSettings, PredictiveSecondary
from ikopt.model import load_builtin
from ikopt.task import Line, PositionTask, SmoothProfile

CASES = {
    "planar3r": (
        np.array([-0.2014, 0.6027588142, -0.6478515673]),
        np.array([-0.9239, 0.3827]),
        0.4,
    ),
    "panda": (np.array([-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]), np.array([0.0, 1.0, 0.0]), 0.1),
}
VARIANTS = {
    "PMKE (Table 6-2: h = 2, dT = 0.1 s, I = 0.05 s)": dict(horizon=2),
    "PMKE tuned (h = 4, hard tracking)": dict(horizon=4, hard_tracking=True),
    "PMKE hard tracking, h = 10": dict(horizon=10, hard_tracking=True),
    "PMCI (h = 1)": dict(horizon=1, cost="indices"),
}


MODES = ("compiled", "interpreted")


def timed(sec: PredictiveSecondary, into: dict) -> None:
    """Wrap the secondary's guess and solve calls with timers appending to ``into``, and each
    update (its guess and solve, as ``update_times``) with the thread's CPU clock."""
    onto, solve = sec._onto_path, sec.nlp.solve
    cpu = {}

    def cpu_onto(*args):
        cpu["start"] = time.thread_time()
        return timed_onto(*args)

    def cpu_solve(*args):
        out = timed_solve(*args)
        into["cpu"].append(time.thread_time() - cpu["start"])
        return out

    def timed_onto(*args):
        t0 = time.perf_counter()
        out = onto(*args)
        into["guess"].append(time.perf_counter() - t0)
        return out

    def timed_solve(*args):
        t0 = time.perf_counter()
        out = solve(*args)
        into["solve"].append(time.perf_counter() - t0)
        return out

    sec._onto_path, sec.nlp.solve = cpu_onto, cpu_solve


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    from ikopt.local import prediction_solver  # here: CASES and VARIANTS import on older trees

    rows, parts = [], []
    for robot_name, (q0, direction, length) in CASES.items():
        robot = load_builtin(robot_name)
        axes = robot.task_space.rows
        start = robot.frame_placement(q0).translation[list(axes)]
        line = Line(start, direction / np.linalg.norm(direction), SmoothProfile(length, 1.0))
        task = PositionTask(line, axes=axes)
        for label, kw in VARIANTS.items():
            got = {
                mode: {"updates": [], "walls": [], "guess": [], "solve": [], "cpu": []}
                for mode in MODES
            }
            lsv_walls = []
            for _ in range(args.repeats):
                for mode in MODES:
                    sec = PredictiveSecondary(robot, [task], PredictionSettings(**kw), 0.001)
                    if mode == "interpreted":
                        sec.nlp.compiled = None
                    elif sec.nlp.compiled is None:
                        continue  # not compiled (PMCI, or no compiler)
                    timed(sec, got[mode])
                    t0 = time.perf_counter()
                    run = run_batch(robot, LSV(), [task], q0[None], EngineSettings(indices=False),
                                    secondary=sec)  # fmt: skip
                    got[mode]["walls"].append(time.perf_counter() - t0)
                    got[mode]["updates"] += sec.update_times
                    fired = run.fired[0]
                t0 = time.perf_counter()
                run_batch(robot, LSV(), [task], q0[None], EngineSettings(indices=False))
                lsv_walls.append(time.perf_counter() - t0)
            for mode in MODES:
                u = np.array(got[mode]["updates"])
                if not len(u):
                    continue
                rows.append((robot_name, label, mode, len(u) // args.repeats, 1e3 * np.median(u),
                             1e3 * np.percentile(u, 99), np.median(got[mode]["walls"]),
                             np.median(lsv_walls), "completed" if fired is None
                             else f"{fired[0].value} rule at {fired[1]:.3f} s"))  # fmt: skip
                g, sv = np.median(got[mode]["guess"]), np.median(got[mode]["solve"])
                c = np.median(got[mode]["cpu"])
                parts.append(
                    (robot_name, label, mode, 1e3 * g, 1e3 * sv, 1e3 * np.median(u), 1e3 * c)
                )
                print(*rows[-1], sep=" | ", flush=True)
    lines = [
        "### PMKE / PMCI prediction latency (issue 7)",
        "",
        f"Command: `python scripts/bench_pmke.py --repeats {args.repeats} --write` — commit "
        f"{commit()}, {machine()}. Time per update = warm-start guess + SQP (CasADi `sqpmethod`, "
        "`qrqp`, exact Hessian) + spline fit; planar3r on the 0.40 m line from configuration 4, "
        "the Panda on a 0.1 m line; 1 s trajectories at dt = 0.001 s, medians over repeats. "
        f"Solve: {prediction_solver.describe()}; 'interpreted' is CasADi's sqpmethod object "
        "called from Python (the path without a compiler), interleaved in the same run.",
        "",
        "| robot | method | solve | updates per trajectory | median update [ms] | "
        "p99 update [ms] | whole trajectory [s] | LSV alone [s] | trajectory | target |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | --- | --- |",
    ]
    for robot_name, label, mode, n, med, p99, wall, lsv, end in rows:
        target = {"planar3r": "median < 1 ms, trajectory < 0.5 s (thesis 44.9 ms per update)",
                  "panda": "median <= 0.5 ms (issue 13)"}[robot_name]  # fmt: skip
        if robot_name == "panda" and not label.startswith("PMKE (Table"):
            target = "-"
        lines.append(f"| {robot_name} | {label} | {mode} | {n} | {med:.3f} | {p99:.3f} | "
                     f"{wall:.3f} | {lsv:.3f} | {end} | {target} |")  # fmt: skip
    lines += [
        "",
        "Per part of an update, medians [ms] (guess: the Gauss-Newton steps onto the path with "
        "Pinocchio; solve: the SQP and its checks; the rest of the update is the seed from the "
        "last spline and the bookkeeping; CPU: the thread's CPU time from the guess to the end of "
        "the solve, which leaves out the time the process waited for a core):",
        "",
        "| robot | method | solve | guess [ms] | solve [ms] | whole update [ms] | "
        "guess + solve, CPU [ms] |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    lines += [f"| {r} | {label} | {mode} | {g:.3f} | {sv:.3f} | {u:.3f} | {c:.3f} |"
              for r, label, mode, g, sv, u, c in parts]  # fmt: skip
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_pmke", text)


if __name__ == "__main__":
    main()
