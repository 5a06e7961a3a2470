"""End-to-end IBGKP timings of fresh ``ikopt run --no-figures --no-view`` processes:
the Panda position line and pose line against case 1a, each with an empty cache and then with
the cache filled by that first run, interleaved in one run of this script; optionally the same
configs run by another source tree (``--baseline-src``, e.g. ``git archive`` of an older commit)
in the same run. Whole-process wall times from ``/usr/bin/time`` (``time.perf_counter`` around
the process when it is missing); ratios are against case 1a in the same cache state. With a
baseline, ``--pairs N`` more rounds follow, each a fresh process of case 1a with this commit
(the cache its first run filled) and with the baseline and of the two Panda lines with this
commit (cache filled): medians over the rounds and the ratios round by round (case 1a this
commit / baseline; Panda / case 1a) are reported, since on a shared machine one process of each
is not enough to compare planner times of a few tenths of a second.

    python -m scripts.bench.bench_ibgkp_speed --write
    python -m scripts.bench.bench_ibgkp_speed --baseline-src /tmp/ikopt-48d4d58 --pairs 5 --write
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from scripts.report import ROOT, commit, machine, write_section

CONFIGS = {
    "case 1a (planar)": "configs/global/case_1a.yaml",
    "Panda position line": "configs/global/panda_line.yaml",
    "Panda pose line": "configs/spatial/panda_pose_line.yaml",
}


def run(config: str, out: Path, env: dict, src: Path | None = None) -> dict:
    """One fresh process; its wall time [s], the planner's phases and the best objective."""
    cmd = [sys.executable, "-m", "ikopt.cli", "run", str(ROOT / config), "--out", str(out),
           "--no-figures", "--no-view"]  # fmt: skip
    env = dict(env)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    timer = shutil.which("time") and Path("/usr/bin/time").exists()
    stamp = out.parent / (out.name + ".time")
    if timer:
        cmd = ["/usr/bin/time", "-f", "%e", "-o", str(stamp), *cmd]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=src or ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 3):
        raise RuntimeError(f"{config}: exit {proc.returncode}\n{proc.stderr[-2000:]}")
    if timer:
        wall = float(stamp.read_text().split()[-1])
    result = json.loads((out / "result.json").read_text())
    details = result.get("details", {})
    best = min(o["objective"] for o in details["optima"])
    return {"wall": wall, "timings": result.get("timings_s", {}), "best": best}


def measure(args):
    """Each case timed with this tree and with the baseline tree, warm and cold cache."""
    rows, caches = [], {}
    with tempfile.TemporaryDirectory(prefix="ikopt-bench-speed-") as tmp:
        tmp = Path(tmp)
        for label, config in CONFIGS.items():
            caches[label] = tmp / f"cache-{len(caches)}"
            env = dict(os.environ, IKOPT_CACHE_DIR=str(caches[label]))
            for state in ("empty", "filled"):
                r = run(config, tmp / f"out-{len(rows)}", env)
                rows.append({"case": label, "code": "this commit", "cache": state, **r})
                print(f"{label:22s} {state:6s} {r['wall']:7.2f} s  best {r['best']:.9g}")
            if args.baseline_src is not None:
                r = run(config, tmp / f"out-{len(rows)}", dict(os.environ), args.baseline_src)
                rows.append({"case": label, "code": "baseline", "cache": "-", **r})
                print(f"{label:22s} baseline {r['wall']:7.2f} s  best {r['best']:.9g}")
        rounds = []  # per round: (label, code) -> (wall [s], planner [s])
        for k in range(args.pairs if args.baseline_src is not None else 0):
            runs = {}
            for label, config in CONFIGS.items():
                env = dict(os.environ, IKOPT_CACHE_DIR=str(caches[label]))
                r = run(config, tmp / f"round-{k}-{len(runs)}", env)
                runs[label, "this commit"] = (r["wall"], r["timings"]["total"])
                if label == "case 1a (planar)":
                    r = run(config, tmp / f"round-{k}-base", dict(os.environ), args.baseline_src)
                    runs[label, "baseline"] = (r["wall"], r["timings"]["total"])
            rounds.append(runs)
            print(f"round {k + 1}: " + ", ".join(f"{a} {b}: {w:.2f} s (planner {p:.3f} s)"
                                                  for (a, b), (w, p) in runs.items()))  # fmt: skip
    return rounds, rows


def table_lines(rounds, args, rows):
    """The section's table and notes from the measured rows."""
    ref = {(r["code"], r["cache"]): r["wall"] for r in rows if r["case"] == "case 1a (planar)"}
    lines = [
        "| case | code | cache | wall [s] | ratio to case 1a (same code and cache) | planner [s] "
        "| candidates [s] | level 0 [s] | final level [s] | best objective |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        t = r["timings"]
        final = max((k for k in t if k.startswith("level_")), default=None)
        lines.append(
            f"| {r['case']} | {r['code']} | {r['cache']} | {r['wall']:.2f} "
            f"| {r['wall'] / ref[(r['code'], r['cache'])]:.1f}x | {t.get('total', float('nan')):.2f} "
            f"| {t.get('candidates', float('nan')):.2f} | {t.get('level_0', float('nan')):.2f} "
            f"| {t.get(final, float('nan')) if final else float('nan'):.2f} | {r['best']:.9g} |"
        )
    base = f" --baseline-src {args.baseline_src} --pairs {args.pairs}" if args.baseline_src else ""
    paired = ""
    if rounds:
        keys = list(rounds[0])
        wall = {key: np.array([r[key][0] for r in rounds]) for key in keys}
        plan = {key: np.array([r[key][1] for r in rounds]) for key in keys}
        one = ("case 1a (planar)", "this commit")
        table = ["| case | code | wall median [s] | planner median [s] | planner min [s] "
                 "| planner max [s] |", "| --- | --- | ---: | ---: | ---: | ---: |"]  # fmt: skip
        for key in keys:
            p = plan[key]
            table.append(f"| {key[0]} | {key[1]} | {np.median(wall[key]):.2f} "
                         f"| {np.median(p):.3f} | {p.min():.3f} | {p.max():.3f} |")  # fmt: skip

        def spread(x):
            return f"median {np.median(x):.2f} (min {x.min():.2f}, max {x.max():.2f})"

        ratios = [f"case 1a planner time, this commit / baseline: "
                  f"{spread(plan[one] / plan['case 1a (planar)', 'baseline'])}"]  # fmt: skip
        ratios += [f"{label} wall / case 1a wall (this commit, cache filled): "
                   f"{spread(wall[label, 'this commit'] / wall[one])}"
                   for label in CONFIGS if label != one[0]]  # fmt: skip
        paired = (
            f"\n{len(rounds)} more rounds, each a fresh process of: case 1a with this commit "
            "(the cache filled above) and with the baseline, the Panda position and pose lines "
            "with this commit (their caches filled above); medians over the rounds, ratios "
            "round by round:\n\n"
            + "\n".join(table)
            + "\n\n"
            + "\n".join(f"* {r}" for r in ratios)
            + "\n"
        )
    return base, lines, paired


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline-src", type=Path, default=None,
                    help="another ikopt source tree run in the same session (empty cache only)")  # fmt: skip
    ap.add_argument("--pairs", type=int, default=5,
                    help="rounds of case 1a (this commit, baseline) and the Panda lines (filled)")  # fmt: skip
    ap.add_argument("--write", action="store_true", help="write the table into BENCHMARKS.md")
    args = ap.parse_args()
    rounds, rows = measure(args)
    base, lines, paired = table_lines(rounds, args, rows)
    body = (
        "### IBGKP end to end on the Panda\n\n"
        f"Command: `python -m scripts.bench.bench_ibgkp_speed{base} --write` — commit {commit()}, "
        f"{machine()}. Fresh `ikopt run CONFIG --no-figures --no-view` processes timed by "
        "`/usr/bin/time`, in this order per case: empty cache, then the cache that run filled"
        + (", then the baseline source tree (its own code, no cache)" if base else "")
        + ". Ratios are measured in this one run, against case 1a in the same code and cache "
        "state.\n\n" + "\n".join(lines) + "\n" + paired
    )
    print(body)
    if args.write:
        write_section(ROOT / "BENCHMARKS.md", "bench_ibgkp_speed", body)


if __name__ == "__main__":
    main()
