"""PMKE/PMCI/pmke_global prediction latency: median and 99th-percentile time per update (the whole
update: warm-start guess, SQP solve, spline fit) on planar3r and the Panda, its ratio to one LSV
step (LSV's whole trajectory over its 1000 steps, measured in the same repeat), pmke_global's
first prediction (the multi-start at t = 0, before the arm moves), and the wall time of a whole
1 s trajectory at dt = 0.001 s. Every repeat runs the trajectory with the compiled prediction
solve (ikopt.local.prediction_solver, when available) and, interleaved, with the interpreted
solver; the per-part medians (Gauss-Newton guess, solve) come from timers around those calls in
the same runs.

Usage: python scripts/bench_pmke.py [--repeats 5] [--write]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _report import ROOT, commit, machine, write_section

from ikopt.local import LSV, EngineSettings, run_batch
from ikopt.local.predictive import PredictiveSecondary
from ikopt.local.predictive_variants import GlobalPredictiveSecondary
from ikopt.model import load_builtin
from ikopt.planners.local import LocalSettings
from ikopt.task import Line, PositionTask, SmoothProfile

CASES = {
    "planar3r": (
        np.array([-0.2014, 0.6027588142, -0.6478515673]),
        np.array([-0.9239, 0.3827]),
        0.4,
    ),
    "panda": (np.array([-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]), np.array([0.0, 1.0, 0.0]), 0.1),
}
VARIANTS = {  # label: the local planner's settings (the planner builds the same secondary)
    "PMKE (Table 6-2: h = 2, dT = 0.1 s, I = 0.05 s)": dict(method="pmke"),
    "PMKE tuned (h = 4, hard tracking)": dict(method="pmke", horizon=4, hard_tracking=True),
    "PMKE hard tracking, h = 10": dict(method="pmke", horizon=10, hard_tracking=True),
    "PMCI (h = 1)": dict(method="pmci"),
    "pmke_global (h = 20 over the whole path, soft)": dict(method="pmke_global"),
    "pmke_global, h = 10": dict(method="pmke_global", horizon=10),
    "pmke_global, h = 5": dict(method="pmke_global", horizon=5),
}


def target_of(robot_name: str, label: str) -> str:
    """The latency target of a row (issues 7, 13 and 18)."""
    if label.startswith("pmke_global"):
        return "<= 1 ms (issue 18)" if robot_name == "planar3r" else "<= 2 ms (issue 18)"
    if label.startswith("PMKE (Table"):
        return "<= 1 ms (thesis 44.9 ms)" if robot_name == "planar3r" else "<= 0.5 ms (issue 13)"
    return "-"


def secondary(robot, task, settings: LocalSettings):
    """The predictive secondary task the local planner builds for ``settings``."""
    start = settings.global_start()
    if start is None:
        return PredictiveSecondary(robot, [task], settings.prediction(), 0.001)
    return GlobalPredictiveSecondary(robot, [task], settings.prediction(), 0.001, start)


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
    from ikopt.local import prediction_solver

    rows, parts = [], []
    for robot_name, (q0, direction, length) in CASES.items():
        robot = load_builtin(robot_name)
        axes = robot.task_space.rows
        start = robot.frame_placement(q0).translation[list(axes)]
        line = Line(start, direction / np.linalg.norm(direction), SmoothProfile(length, 1.0))
        task = PositionTask(line, axes=axes)
        for label, kw in VARIANTS.items():
            got = {
                mode: {"updates": [], "walls": [], "guess": [], "solve": [], "cpu": [],
                       "firsts": []}
                for mode in MODES
            }  # fmt: skip
            lsv_walls = []
            for _ in range(args.repeats):
                for mode in MODES:
                    sec = secondary(robot, task, LocalSettings(**kw))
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
                    got[mode]["firsts"] += getattr(sec, "first_times", [])
                    fired = run.fired[0]
                t0 = time.perf_counter()
                run_batch(robot, LSV(), [task], q0[None], EngineSettings(indices=False))
                lsv_walls.append(time.perf_counter() - t0)
            steps = round(task.duration / 0.001)
            lsv_step = np.median(lsv_walls) / steps  # [s] one LSV step of the same run
            for mode in MODES:
                g = got[mode]
                u = np.array(g["updates"])
                if not len(u):
                    continue
                rows.append((robot_name, label, mode, len(u) // args.repeats, 1e3 * np.median(u),
                             1e3 * np.percentile(u, 99), np.median(g["walls"]),
                             np.median(lsv_walls), "completed" if fired is None
                             else f"{fired[0].value} rule at {fired[1]:.3f} s",
                             np.median(u) / lsv_step,
                             1e3 * np.median(g["firsts"]) if g["firsts"] else None))  # fmt: skip
                parts.append((robot_name, label, mode, 1e3 * np.median(g["guess"]),
                              1e3 * np.median(g["solve"]), 1e3 * np.median(u),
                              1e3 * np.median(g["cpu"])))  # fmt: skip
                print(*rows[-1], sep=" | ", flush=True)
    lines = [
        "### PMKE / PMCI / pmke_global prediction latency (issues 7, 18)",
        "",
        f"Command: `python scripts/bench_pmke.py --repeats {args.repeats} --write` — commit "
        f"{commit()}, {machine()}. Time per update = warm-start guess + SQP (CasADi `sqpmethod`, "
        "`qrqp`, exact Hessian) + spline fit; planar3r on the 0.40 m line from configuration 4, "
        "the Panda on a 0.1 m line; 1 s trajectories at dt = 0.001 s, medians over repeats. "
        f"Solve: {prediction_solver.describe()}; 'interpreted' is CasADi's sqpmethod object "
        "called from Python (the path without a compiler), interleaved in the same run.",
        "",
        "| robot | method | solve | updates per trajectory | median update [ms] | "
        "p99 update [ms] | median update / LSV step | first prediction [ms] | "
        "whole trajectory [s] | LSV alone [s] | trajectory | target (median update) |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- |",
    ]
    for robot_name, label, mode, n, med, p99, wall, lsv, end, ratio, first in rows:
        first_cell = "-" if first is None else f"{first:.0f}"
        lines.append(
            f"| {robot_name} | {label} | {mode} | {n} | {med:.3f} | {p99:.3f} | {ratio:.1f} | "
            f"{first_cell} | {wall:.3f} | {lsv:.3f} | {end} | {target_of(robot_name, label)} |"
        )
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
    lines += ["", "Issue 18's latency targets for pmke_global (median update, this run; its p99 is "
              "the t = 0 multi-start, counted as an update; the machine is shared, so the ratio "
              "to the same run's LSV step and to Table 6-2's PMKE update is the stable "
              "measure):", ""]  # fmt: skip
    pmke = {(r[0], r[2]): r[4] for r in rows if r[1].startswith("PMKE (Table 6-2")}
    for robot_name, label, mode, _, med, _, _, _, _, ratio, first in rows:
        if not label.startswith("pmke_global"):
            continue
        limit = 1.0 if robot_name == "planar3r" else 2.0
        verdict = "met" if med <= limit else "not met"
        lines.append(f"* {robot_name}, {label}, {mode} solve: {med:.3f} ms = {ratio:.1f} LSV "
                     f"steps = {med / pmke[(robot_name, mode)]:.2f} x Table 6-2 PMKE's update "
                     "(target "
                     f"<= {limit:g} ms: {verdict}); the t = 0 multi-start {first:.0f} ms, once, "
                     "before the arm moves.")  # fmt: skip
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_pmke", text)


if __name__ == "__main__":
    main()
