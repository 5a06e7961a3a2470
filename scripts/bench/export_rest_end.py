"""How much the export's rest end changes a result's motion: the best optimum of RESULT_DIR
interpolated with the rest end the export uses (qd(T) = qdd(T) = 0) and with a not-a-knot end
(the velocity and acceleration at t = T taken from the data), sampled at 1 kHz.

Run: python -m scripts.bench.export_rest_end RESULT_DIR [RESULT_DIR ...]
(for example after `ikopt run quickstart --out results/quickstart`)
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.interpolate import CubicSpline

from ikopt.results import export
from ikopt.results.folder import load_result_folder


def compare(folder: str) -> str:
    loaded = load_result_folder(folder)
    traj = loaded.trajectories[0]
    rest, start, end = export.spline(loaded.problem, traj.t, traj.q)
    left = (1, np.zeros(traj.q.shape[1])) if start == "clamped" else "not-a-knot"
    free = CubicSpline(traj.t, traj.q, bc_type=(left, "not-a-knot"))
    t, T = export.time_grid(float(traj.t[-1]), 1000.0), traj.t[-1]
    return (f"{folder}: {len(traj.t)} nodes, export end {end}; not-a-knot end: |qd(T)| "
            f"{np.abs(free(T, 1)).max():.3g} rad/s, |qdd(T)| {np.abs(free(T, 2)).max():.3g} rad/s^2; "
            f"rest end: |qd(T)| {np.abs(rest(T, 1)).max():.3g}, |qdd(T)| {np.abs(rest(T, 2)).max():.3g}; "
            f"the two differ by at most {np.abs(rest(t) - free(t)).max():.3g} rad, "
            f"{np.abs(rest(t, 1) - free(t, 1)).max():.3g} rad/s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", metavar="RESULT_DIR", help="ikopt run result folders")
    for folder in parser.parse_args().results:
        print(compare(folder))


if __name__ == "__main__":
    main()
