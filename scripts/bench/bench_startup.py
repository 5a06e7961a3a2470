"""Start-up overhead of the CLI: fresh `ikopt run CONFIG --no-figures` processes (case 1a by
default), each one's whole-process wall and CPU time against the planner's own wall time
(`timings_s.total` in its result.json); the overhead is the rest (interpreter, imports, loading
and checking the problem, evaluation, writing the result folder with its 3-D view). Also the
wall time of `python -c "import ikopt.cli"` alone. Minimum and median over the repeats: the
machine is shared, so the minimum is the figure least disturbed by other jobs.

Usage: python -m scripts.bench.bench_startup [--repeats 7] [--config configs/global/case_1a.yaml] [--write]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from scripts.report import ROOT, commit, machine, write_section


def run_once(argv: list[str]) -> tuple[float, float]:
    """(wall [s], CPU user + system [s]) of one fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(argv, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--config", default="configs/global/case_1a.yaml")
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    ikopt = str(Path(sys.executable).with_name("ikopt"))
    imports, rows = [], []
    for _ in range(args.repeats):
        imports.append(run_once([sys.executable, "-c", "import ikopt.cli"])[0])
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "run"
            wall, cpu = run_once([ikopt, "run", args.config, "--no-figures", "--out", str(out)])
            planner = json.loads((out / "result.json").read_text())["timings_s"]["total"]
        rows.append((wall, cpu, planner, wall - planner))
        print(f"wall {wall:.3f} s  cpu {cpu:.3f} s  planner {planner:.3f} s  "
              f"overhead {wall - planner:.3f} s", flush=True)  # fmt: skip
    load = os.getloadavg()[0]

    def stat(values):
        return f"{min(values):.3f} | {statistics.median(values):.3f}"

    lines = [
        "### Start-up overhead of `ikopt run --no-figures`",
        "",
        f"Command: `python -m scripts.bench.bench_startup --repeats {args.repeats} --write` — commit "
        f"{commit()}, {machine()}; load average (1 min) {load:.1f} at the end (on a shared "
        "machine the minimum is the least disturbed figure). Fresh processes of "
        f"`ikopt run {args.config} --no-figures` (the result folder with trajectory files, "
        "result.json, the problem's copy and view.html, no PNG figures); overhead = process wall "
        "- the planner's own wall time (result.json `timings_s.total`).",
        "",
        "| measure | min [s] | median [s] |",
        "| --- | ---: | ---: |",
        f'| `python -c "import ikopt.cli"` wall | {stat(imports)} |',
        f"| `ikopt run` process wall | {stat([r[0] for r in rows])} |",
        f"| `ikopt run` process CPU (user + system) | {stat([r[1] for r in rows])} |",
        f"| planner wall (timings_s.total) | {stat([r[2] for r in rows])} |",
        f"| **overhead beyond the planner** (target <= 1 s) | {stat([r[3] for r in rows])} |",
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_startup", text)


if __name__ == "__main__":
    main()
