"""A short workspace study as a whole process: `ikopt workspace configs/workspace.yaml --lines L
--out DIR` (figures on, as the config says) of this checkout (A) against a baseline checkout
(B, e.g. `git worktree add /tmp/base <commit>`), run in turn A B A B ... after one warm-up run
of A (which fills the cache with A's compiled code), the ratio A/B taken pair by pair so that a drift of the
machine's speed during the run moves both. Each pair's `workspaces.csv` files are compared
cell by cell (the `cpu_s` column, a timing, aside).

Usage: python -m scripts.bench.bench_workspace_short --baseline /tmp/base [--lines 4 16]
       [--repeats 3] [--write]
"""

from __future__ import annotations

import argparse
import csv
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from scripts.report import ROOT, commit, machine, write_section

CONFIG = "configs/workspace.yaml"


def run_once(checkout: Path, lines: int, out: Path) -> tuple[float, float]:
    """(wall [s], CPU of the process and its workers [s]) of one fresh `ikopt workspace`
    process importing ``checkout``'s ikopt."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    argv = [str(Path(sys.executable).with_name("ikopt")), "workspace", CONFIG, "--lines",
            str(lines), "--out", str(out)]  # fmt: skip
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(argv, check=True, cwd=checkout, env=env, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)  # fmt: skip
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def summary(out: Path) -> list[dict]:
    """The rows of ``workspaces.csv`` without the ``cpu_s`` timing."""
    with open(out / "workspaces.csv", newline="", encoding="utf-8") as f:
        return [{k: v for k, v in row.items() if k != "cpu_s"} for row in csv.DictReader(f)]


def measure(baseline: Path, lines: int, repeats: int) -> dict:
    """A warm-up run of A (it fills the cache with the compiled march; B's stepped march
    compiles nothing), then ``repeats`` pairs (A = this checkout, B = ``baseline``)."""
    pairs, identical = [], True
    with tempfile.TemporaryDirectory() as tmp:
        run_once(ROOT, lines, Path(tmp) / "warm")
        for i in range(repeats):
            a_out, b_out = Path(tmp) / f"a{i}", Path(tmp) / f"b{i}"
            a = run_once(ROOT, lines, a_out)
            b = run_once(baseline, lines, b_out)
            identical &= summary(a_out) == summary(b_out)
            pairs.append((a, b))
            print(f"--lines {lines}: A {a[0]:.1f} s (CPU {a[1]:.1f} s)  B {b[0]:.1f} s "
                  f"(CPU {b[1]:.1f} s)  A/B {a[0] / b[0]:.3f}", flush=True)  # fmt: skip
    return {"pairs": pairs, "identical": identical}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, required=True, help="the checkout to compare")
    parser.add_argument("--lines", type=int, nargs="+", default=[4, 16])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    base_commit = subprocess.run(["git", "-C", str(args.baseline), "rev-parse", "--short", "HEAD"],
                                 capture_output=True, text=True).stdout.strip()  # fmt: skip
    load, results = [os.getloadavg()[0]], {}
    for lines in args.lines:  # the section is written after each line count (a cut run keeps it)
        results[lines] = measure(args.baseline.resolve(), lines, args.repeats)
        text = section(args, base_commit, [*load, os.getloadavg()[0]], results)
        if args.write:
            write_section(ROOT / "BENCHMARKS.md", "bench_workspace_short", text)
    print(text)


def section(args, base_commit: str, load: list[float], results: dict) -> str:
    """The BENCHMARKS.md section of the pairs measured so far."""

    def med(values) -> str:
        return f"{statistics.median(values):.1f}"

    rows = [
        "### Short workspace study, whole process",
        "",
        f"Command: `python -m scripts.bench.bench_workspace_short --baseline BASE --lines "
        f"{' '.join(map(str, args.lines))} --repeats {args.repeats} --write` — commit {commit()} "
        f"(A) against {base_commit or 'the baseline'} (B, the stepped march), {machine()}. Load "
        f"average (1 min) {load[0]:.1f} at the start, {load[1]:.1f} at the end, on 2 cores. "
        f"Fresh `ikopt workspace {CONFIG} --lines L --out DIR` processes (15 workspaces, the 45 "
        "contour maps drawn), the cache filled by a warm-up run of A; A and B in turn, "
        "medians over the pairs; CPU counts the worker processes.",
        "",
        "| lines | A wall [s] | B wall [s] | A/B wall (median of pairs) | A CPU [s] | B CPU [s] | "
        "workspaces.csv identical |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for lines, r in results.items():
        a, b = [p[0] for p in r["pairs"]], [p[1] for p in r["pairs"]]
        ratio = statistics.median(x[0] / y[0] for x, y in zip(a, b))
        rows.append(f"| {lines} | {med([x[0] for x in a])} | {med([y[0] for y in b])} | "
                    f"{ratio:.3f} | {med([x[1] for x in a])} | {med([y[1] for y in b])} | "
                    f"{'yes' if r['identical'] else 'NO'} |")  # fmt: skip
    return "\n".join(rows)


if __name__ == "__main__":
    main()
