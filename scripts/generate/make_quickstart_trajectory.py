"""Write configs/data/quickstart_lsv.csv: a joint trajectory for the validation line computed by
resolved-rate control with the Moore-Penrose pseudoinverse (LSV, eq. 3-9) plus position feedback,
from configuration 4 of Table 6-1, on a 0.01 s grid. The quick-start replays it.

Usage: python -m scripts.generate.make_quickstart_trajectory
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from ikopt.config import load_problem

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    problem = load_problem(ROOT / "problems" / "validation_line.yaml")
    robot, task = problem.robot, problem.task
    q = np.array([-0.2014, 0.6027588142, -0.6478515673])  # configuration 4 of Table 6-1, on x0
    dt, substeps, gain = 0.01, 10, 50.0
    h = dt / substeps
    ts = np.linspace(0.0, problem.task.duration, 101)
    rows = [[0.0, *q]]
    for k in range(1, len(ts)):
        for j in range(substeps):
            t = ts[k - 1] + j * h
            ref = task.reference(t)
            J = task.jacobian(robot, q)
            e = ref.value[0] - task.value(robot, q)
            q = q + h * np.linalg.pinv(J) @ (ref.velocity[0] + gain * e)
        rows.append([ts[k], *q])
    out = ROOT / "configs" / "data" / "quickstart_lsv.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["t", *[f"q_{n}" for n in robot.joint_names]])
        writer.writerows([[f"{v:.12g}" for v in r] for r in rows])
    print(f"wrote {out}")


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    main()
