"""Beyond the thesis: the trade-off between energy and base-attitude disturbance of the
spacecraft with reaction wheels (space/spacecraft_line_wheels): ibgkp_floating's optimum for a
sweep of attitude limits (the epsilon-constraint method on the largest rotation of the base),
the whole system's kinetic-energy integral [J s] against the limit [rad]. Writes the
``space_pareto`` section of REPRODUCTION.md.

Usage: python -m scripts.reproduce.reproduce_space_pareto [--write] [--intervals N]
"""

from __future__ import annotations

import argparse
import math
import time

import ikopt
from ikopt.planners import FloatingIbgkpPlanner, FloatingIbgkpSettings
from scripts.report import ROOT, commit, machine, write_section

LIMITS = (math.inf, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4)  # [rad]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--write", action="store_true", help="write REPRODUCTION.md's section")
    ap.add_argument("--intervals", type=int, default=20, help="the grid N")
    args = ap.parse_args()
    start = time.perf_counter()
    p = ikopt.load_problem(ROOT / "problems" / "space" / "spacecraft_line_wheels.yaml")
    rows = []
    for limit in LIMITS:
        s = FloatingIbgkpSettings(intervals=args.intervals, max_attitude_deviation=limit)
        r = FloatingIbgkpPlanner(s).solve(p)
        wheels = p.robot.wheel_velocity_indices
        rows.append((limit, r.status.value, float(r.evaluation.objective),
                     float(r.details["max_attitude_deviation_rad"]),
                     float(abs(r.trajectory.qd[:, wheels]).max())))  # fmt: skip
        print(rows[-1], flush=True)
    wall = time.perf_counter() - start
    lines = [
        f"Command: `python -m scripts.reproduce.reproduce_space_pareto --write` — commit "
        f"{commit()}, {machine()}; {wall:.0f} s wall.",
        "",
        "space/spacecraft_line_wheels (the Panda on the 200 kg base with three reaction wheels, "
        f"the hand's 0.2 m line in 2 s), ibgkp_floating on N = {args.intervals} intervals, the "
        "whole system's kinetic energy, the base's rotation from its start limited at every "
        "node (epsilon constraint).",
        "",
        "| attitude limit [rad] | status | energy [J s] | max attitude deviation [rad] | max "
        "wheel speed [rad/s] |",
        "| ---: | --- | ---: | ---: | ---: |",
    ]
    for limit, status, energy, dev, speed in rows:
        shown = "none" if limit == math.inf else f"{limit:g}"
        lines.append(f"| {shown} | {status} | {energy:.5f} | {dev:.3g} | {speed:.3g} |")
    body = "\n".join(lines)
    print(body)
    if args.write:
        write_section(ROOT / "REPRODUCTION.md", "space_pareto", body)


if __name__ == "__main__":
    main()
