"""Batched local-method throughput: 512 constant-speed lines (0.05 m/s, 19 s, directions pi/256
apart) from configuration 4 on planar3r at dt = 0.001 s, with the workspace stop rules
(joint speed > 2 rad/s, error > 0.03 m) and the 100 W singularity rule, kinematic indices logged
every 10th node. Also the one-by-one engine on a few lines, for the batching speed-up.

Usage: python -m scripts.bench.bench_local [--lines 512] [--duration 19] [--write]
(--write puts the table into BENCHMARKS.md)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ikopt.local import (
    LMKE,
    LSE,
    LSV,
    SINGULARITY_RULES,
    WORKSPACE_RULES,
    EngineSettings,
    run_batch,
)
from ikopt.model import load_builtin
from ikopt.task import ConstantSpeedProfile, Line, PositionTask
from scripts.report import ROOT, commit, machine, write_section

Q0 = np.array([-0.2014, 0.6027588142, -0.6478515673])  # configuration 4 (Table 5-1), on x0
X0 = np.array([0.4678, 0.0])


def lines(count: int, duration: float) -> list[PositionTask]:
    angles = np.arange(count) * (2 * np.pi / count)
    profile = ConstantSpeedProfile(0.05, duration)
    return [
        PositionTask(Line(X0, np.array([np.cos(a), np.sin(a)]), profile), axes=(0, 1))
        for a in angles
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=512)
    parser.add_argument("--duration", type=float, default=19.0)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    robot = load_builtin("planar3r")
    settings = EngineSettings(
        dt=0.001, rules=WORKSPACE_RULES + SINGULARITY_RULES, log_every=10, indices=True
    )
    tasks = lines(args.lines, args.duration)
    rows = []
    for method in (LSV(), LMKE(), LSE()):
        start = time.perf_counter()
        run = run_batch(robot, method, tasks, np.tile(Q0, (len(tasks), 1)), settings)
        wall = time.perf_counter() - start
        node_steps = int(run.nodes.sum())
        # one-by-one reference on 4 lines (same settings), scaled per node step
        few = tasks[:: max(1, len(tasks) // 4)][:4]
        start = time.perf_counter()
        single_steps = 0
        for task in few:
            r1 = run_batch(robot, method, [task], Q0[None], settings)
            single_steps += int(r1.nodes.sum())
        single = (time.perf_counter() - start) / max(single_steps, 1)
        rows.append((method.name, wall, node_steps, wall / node_steps, single, run))
        print(f"{method.name}: {wall:.1f} s, {node_steps} node steps, "
              f"{1e6 * wall / node_steps:.2f} us/step batched vs {1e6 * single:.1f} us/step alone")  # fmt: skip
    body = [
        "### Batched local engine",
        "",
        f"Command: `python -m scripts.bench.bench_local --lines {args.lines} --duration {args.duration:g} --write`"
        f" — commit {commit()}, {machine()}.",
        "",
        f"{args.lines} constant-speed lines (0.05 m/s, {args.duration:g} s, dt = 0.001 s, "
        f"{round(args.duration / 0.001) + 1} nodes each) on planar3r from configuration 4, stop rules on, indices every 10th node. "
        "A line ends when a stop rule fires; the batch keeps stepping all lines until the last one "
        "ends, so the wall time is that of the full study (batch steps = nodes of the longest line).",
        "",
        "| method | wall time [s] | target [s] | batch steps | line steps completed | us per completed line step (batched) | us per line step (one by one) | speed-up | lines stopped early |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    targets = {"lsv": 60, "lmke": 60, "lse": 120}
    for name, wall, steps, per, single, run in rows:
        stopped = int(np.sum(run.nodes < round(args.duration / 0.001) + 1))
        body.append(
            f"| {name} | {wall:.1f} | {targets[name]} | {int(run.nodes.max())} | {steps} | {1e6 * per:.2f} | "
            f"{1e6 * single:.1f} | {single / per:.0f}x | {stopped} |"
        )
    text = "\n".join(body)
    print(text)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_local", text)


if __name__ == "__main__":
    main()
