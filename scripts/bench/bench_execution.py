"""Executors on the workspace studies: the planar study and the Panda 3-D study (both reduced
to fit this machine) with 1 and 2 local processes and with 1 and 2 Dask workers (a real
``dask scheduler`` and ``dask worker`` processes on 127.0.0.1), the per-task overhead of the
Dask path against local processes (no-op tasks), and an estimate of the full Panda study's
wall time on 64 workers from the measured CPU time per line.

Usage: python -m scripts.bench.bench_execution [--planar-lines 32] [--panda-lines 8]
       [--panda-configurations 2] [--method lmke] [--write]

Both studies are reduced to one method (``--method``), the planar one to its 5 configurations x
``--planar-lines`` lines in 2 batches each, the Panda to its first ``--panda-configurations``
configurations x ``--panda-lines`` directions in batches of 2.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from ikopt.config.loader import load_workspace
from ikopt.execution import InProcessExecutor, ProcessExecutor
from ikopt.execution.dask_executor import DaskExecutor
from ikopt.studies.correlation import workspace_statistics
from ikopt.studies.workspace import plan_batches, run_workspaces
from scripts.report import ROOT, commit, machine, write_section
from tests.dask_cluster import local_cluster

LOAD = os.getloadavg()
NOOP_TASKS = 400
FULL_PANDA = load_workspace(ROOT / "configs" / "workspace_panda.yaml")
WORKERS_ESTIMATE = 64


def noop(context, item):
    """A task that does nothing: what is left of its wall time is the executor's overhead."""
    return item


def warm(executor) -> None:
    """Import the study modules on every Dask worker before timing."""
    import importlib

    executor.client.run(importlib.import_module, "ikopt.studies.workspace")


def study_row(name: str, executor_name: str, workers: int, cfg, executor) -> dict:
    start = time.perf_counter()
    result = run_workspaces(cfg, executor=executor)
    wall = time.perf_counter() - start
    lines = sum(len(w.lines) for w in result.workspaces)
    cpu = sum(w.cpu_s for w in result.workspaces)
    t0 = time.perf_counter()
    for w in result.workspaces:
        workspace_statistics(w)
    stats = time.perf_counter() - t0
    nodes = sum(len(w.points["t"]) for w in result.workspaces)
    signature = [(r.rule, r.nodes, r.total_energy) for w in result.workspaces for r in w.lines]
    return {"study": name, "method": ",".join(cfg.methods), "executor": executor_name,
            "workers": workers, "lines": lines,
            "tasks": len(plan_batches(cfg)), "wall": wall, "cpu": cpu, "stats": stats,
            "nodes": nodes, "signature": signature}  # fmt: skip


def reduced_configs(args):
    planar = load_workspace(ROOT / "configs" / "workspace.yaml", lines=args.planar_lines)
    planar = dataclasses.replace(planar, lines_per_batch=max(1, args.planar_lines // 2),
                                 methods=(args.method,), figures=False)  # fmt: skip
    keep = list(FULL_PANDA.configurations)[: args.panda_configurations]
    panda = dataclasses.replace(
        FULL_PANDA, directions=args.panda_lines, lines_per_batch=2, methods=(args.method,),
        configurations={k: FULL_PANDA.configurations[k] for k in keep},
        starts={k: FULL_PANDA.starts[k] for k in keep}, figures=False,
    )  # fmt: skip
    return {"planar (configs/workspace.yaml)": planar,
            "Panda 3-D (configs/workspace_panda.yaml)": panda}  # fmt: skip


def overhead(executor, label: str) -> dict:
    items = {f"t{k:05d}": k for k in range(NOOP_TASKS)}
    start = time.perf_counter()
    out = dict(executor.run(noop, {"payload": np.zeros(1000)}, items))
    wall = time.perf_counter() - start
    assert len(out) == NOOP_TASKS
    return {"executor": label, "tasks": NOOP_TASKS, "wall": wall,
            "per_task_ms": 1000 * wall / NOOP_TASKS}  # fmt: skip


@contextlib.contextmanager
def dask_executor(workers: int):
    """A client of a fresh local cluster of ``workers`` workers (stopped afterwards)."""
    with contextlib.ExitStack() as stack:
        tmp = stack.enter_context(tempfile.TemporaryDirectory())
        cluster = stack.enter_context(local_cluster(workers, Path(tmp)))
        yield stack.enter_context(DaskExecutor(cluster.address))


def run_all(args) -> tuple[list[dict], list[dict]]:
    studies = reduced_configs(args)
    rows, over = [], []
    for name, cfg in studies.items():
        print(f"{name}: local processes", flush=True)
        rows.append(study_row(name, "local processes", 1, cfg, InProcessExecutor()))
        rows.append(study_row(name, "local processes", 2, cfg, ProcessExecutor(2)))
    over.append(overhead(ProcessExecutor(2), "local processes (2)"))
    for workers in (1, 2):
        with dask_executor(workers) as ex:
            warm(ex)
            for name, cfg in studies.items():
                print(f"{name}: dask, {workers} workers", flush=True)
                rows.append(study_row(name, "dask", workers, cfg, ex))
            if workers == 2:
                over.append(overhead(ex, "dask (2 workers)"))
    return rows, over


def estimate(rows: list[dict], over: list[dict]) -> str:
    panda = [r for r in rows if r["study"].startswith("Panda")]
    cpu_line = sum(r["cpu"] for r in panda) / sum(r["lines"] for r in panda)
    nodes_line = sum(r["nodes"] for r in panda) / sum(r["lines"] for r in panda)
    stats_node = sum(r["stats"] for r in panda) / sum(r["nodes"] for r in panda)
    dask_task = next(o for o in over if o["executor"].startswith("dask"))["per_task_ms"] / 1000
    cfg = FULL_PANDA
    lines = len(cfg.configurations) * len(cfg.methods) * cfg.directions
    tasks = len(plan_batches(cfg))
    compute = lines * cpu_line
    per_worker = compute / WORKERS_ESTIMATE
    batch_cpu = cpu_line * cfg.lines_per_batch
    waves = int(np.ceil(tasks / WORKERS_ESTIMATE))
    stats = lines * nodes_line * stats_node
    total = waves * batch_cpu + tasks * dask_task + stats
    return (
        f"**Full Panda study on {WORKERS_ESTIMATE} workers (estimate)**: {lines:,} lines "
        f"({len(cfg.configurations)} configurations x {len(cfg.methods)} methods x "
        f"{cfg.directions:,} directions) in {tasks:,} tasks of {cfg.lines_per_batch} lines. "
        f"Measured above on the Panda rows: {cpu_line:.3f} s CPU per line "
        f"(mean over {sum(r['lines'] for r in panda)} lines of the reduced runs), "
        f"{nodes_line:.0f} logged nodes per line, {1e6 * stats_node:.2f} us of client-side "
        f"statistics per logged node, {1000 * dask_task:.2f} ms Dask overhead per task. "
        f"Compute: {compute / 3600:.1f} CPU-hours, {per_worker / 60:.1f} min per worker if "
        f"perfectly balanced; tasks run in {waves} waves of {WORKERS_ESTIMATE}, a task "
        f"{batch_cpu:.0f} s on average, so about {waves} x {batch_cpu:.0f} s + "
        f"{tasks:,} x {1000 * dask_task:.1f} ms (scheduling, serialised on the client) + "
        f"{stats:.0f} s of statistics on the client ~ **{total / 60:.0f} min** wall "
        f"(plus worker start-up and the figures). Lines differ in length (stop rules fire "
        f"anywhere from a few cm to 1.5 m), so the last wave's longest task sets the tail; "
        f"the reduced runs' batches hold 2 lines, the full config's {cfg.lines_per_batch}: "
        f"the cost per line changes with the batch size (a step's fixed cost is shared by "
        f"more lines, but a batch steps until its last line stops), which this estimate does "
        f"not model; the per-line cost of the reduced subset stands for the whole sphere only as far as "
        f"its {panda[0]['lines']} lines ({panda[0]['study'].split(' (')[0]}, method "
        f"{panda[0]['method']}) sample it; the other methods' lines were not measured here."
    )


def table(rows: list[dict], over: list[dict], args) -> str:
    out = [
        f"Command: `python -m scripts.bench.bench_execution --planar-lines {args.planar_lines} "
        f"--panda-lines {args.panda_lines} --panda-configurations {args.panda_configurations} "
        f"--method {args.method} --write` — commit {commit()}, {machine()}. The machine is shared (other jobs ran "
        "during the measurement): wall times are noisy, ratios within one run are what to read; "
        "CPU is the sum of the tasks' process times. Dask: a `dask scheduler` and 1 or 2 "
        "single-threaded `dask worker` processes on 127.0.0.1 (imports warmed before timing). "
        "Engine wall = `run_workspaces` (all tasks, records gathered), without statistics and "
        f"figures. Load average (1 min) of the machine: {LOAD[0]:.1f} at the start, "
        f"{os.getloadavg()[0]:.1f} at the end, on 2 cores: a second process or worker gets "
        "only what the other jobs leave, so the speed-ups below are not the executors' limits.",
        "",
        "| study | executor | workers | lines | tasks | engine wall [s] | CPU [s] | CPU per line [s] | speed-up vs 1 | same lines as serial |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for r in rows:
        ref = next(x for x in rows if x["study"] == r["study"] and x["workers"] == 1
                   and x["executor"] == r["executor"])  # fmt: skip
        serial = next(x for x in rows if x["study"] == r["study"])
        same = "yes" if r["signature"] == serial["signature"] else "NO"
        out.append(
            f"| {r['study']} | {r['executor']} | {r['workers']} | {r['lines']} | {r['tasks']} | "
            f"{r['wall']:.1f} | {r['cpu']:.1f} | {r['cpu'] / r['lines']:.3f} | "
            f"{ref['wall'] / r['wall']:.2f} | {same} |"
        )
    out += ["", f"Per-task overhead ({NOOP_TASKS} no-op tasks, a 8 kB context):", "",
            "| executor | tasks | wall [s] | per task [ms] |", "| --- | ---: | ---: | ---: |"]  # fmt: skip
    for o in over:
        out.append(f"| {o['executor']} | {o['tasks']} | {o['wall']:.2f} | {o['per_task_ms']:.2f} |")
    out += ["", estimate(rows, over)]
    return "\n".join(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planar-lines", type=int, default=32)
    parser.add_argument("--panda-lines", type=int, default=8)
    parser.add_argument("--panda-configurations", type=int, default=2)
    parser.add_argument("--method", default="lmke")
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    rows, over = run_all(args)
    body = "### Executors: local processes and Dask\n\n" + table(rows, over, args)
    print(body)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_execution", body)


if __name__ == "__main__":
    main()
