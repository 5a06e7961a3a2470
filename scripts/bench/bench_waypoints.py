"""How long a large waypoint file takes to be read and checked: the xArm7 pose path of
problems/spatial/xarm7_waypoints.yaml resampled to N rows (its own C2 splines sampled at N
uniform times), written to a temporary CSV, then (1) ``read_waypoints`` and (2)
``load_problem`` of the shipped problem pointed at that file (reading, the splines and the
reach check of every waypoint), each timed once per N. Files over the row limit are refused
before they are read (the refusal is timed too).

    python -m scripts.bench.bench_waypoints [--write] [N ...]   # default: 1000 20000 1000000

``--write`` puts the table into BENCHMARKS.md (its ``bench-waypoints`` section).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems" / "spatial" / "xarm7_waypoints.yaml"
CSV = ROOT / "problems" / "spatial" / "data" / "xarm7_waypoints.csv"


def resampled_csv(n: int, folder: Path) -> Path:
    """The shipped path's splines sampled at ``n`` uniform times, as a quaternion CSV."""
    from ikopt.task import rotation
    from ikopt.task.waypoints import SplineOrientation, SplinePath, read_waypoints

    w = read_waypoints(CSV)
    t = np.linspace(0.0, float(w.t[-1]), n)
    p = SplinePath(w).sample(t).x
    R = SplineOrientation(w).sample(t).R
    q = np.array([rotation.matrix_quaternion(r) for r in R]) if n <= 20_000 else np.tile(
        rotation.matrix_quaternion(R[0]), (n, 1)
    )  # fmt: skip
    path = folder / f"waypoints_{n}.csv"
    np.savetxt(path, np.column_stack([t, p, q]), delimiter=",", fmt="%.12f",
               header="t,x,y,z,qx,qy,qz,qw", comments="")  # fmt: skip
    return path


def main(sizes: list[int], write: bool = False) -> None:
    import yaml

    from ikopt.config.loader import load_problem
    from ikopt.errors import IkoptError
    from ikopt.task.waypoints import read_waypoints

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for n in sizes:
            csv = resampled_csv(n, folder)
            spec = yaml.safe_load(PROBLEM.read_text())
            spec["task"]["waypoints"] = str(csv)
            problem = folder / f"problem_{n}.yaml"
            problem.write_text(yaml.safe_dump(spec))
            for label, step, arg in (("read_waypoints", read_waypoints, csv),
                                     ("load_problem", load_problem, problem)):  # fmt: skip
                start = time.perf_counter()
                try:
                    step(arg)
                    outcome = "ok"
                except IkoptError as exc:
                    outcome = f"refused: {exc}"
                wall = time.perf_counter() - start
                print(f"{n:>9} rows  {label:<15} {wall:8.2f} s  {outcome[:150]}", flush=True)
                short = "read and checked" if outcome == "ok" else "refused: " + (
                    outcome.split(": ", 3)[-1].split(" (")[0])  # fmt: skip
                rows.append(f"| {n:,} | `{label}` | {wall:.2f} | {short} |")
    if write:
        from scripts.report import commit, machine, write_section

        body = "\n".join([
            "### Large waypoint files",
            "",
            "`python -m scripts.bench.bench_waypoints --write`: the xArm7 pose path of "
            "`problems/spatial/xarm7_waypoints.yaml` resampled to N rows, read "
            "(`read_waypoints`: one vectorised parse) and loaded as a problem (`load_problem`: "
            "the splines and the reach check of every waypoint, 200 followed in order and the "
            "rest projected in batches). Files over 20,000 rows or 8 MiB are refused before "
            f"they are parsed. Wall times of one run each, {commit()}, {machine()}:",
            "",
            "| rows | step | wall [s] | outcome |",
            "|---:|---|---:|---|",
            *rows,
        ])
        write_section(ROOT / "BENCHMARKS.md", "bench-waypoints", body)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rows", nargs="*", type=int, default=[1000, 20000, 1000000],
                        help="waypoint counts to time (default: 1000 20000 1000000)")
    parser.add_argument("--write", action="store_true", help="write the section of BENCHMARKS.md")
    args = parser.parse_args()
    main(args.rows, args.write)
