"""IBGKP, the global planner, on the thesis's validation line (case 1a), built in Python.

Run: python planar_ibgkp.py [OUT_DIR]  (a copy: ikopt examples copy planar_ibgkp)
"""

import sys

import numpy as np

import ikopt


def build_problem() -> ikopt.Problem:
    robot = ikopt.load_robot("planar3r")  # Table 3-1 arm, horizontal plane
    start, end = np.array([0.4678, 0.0]), np.array([0.0983, 0.1526])  # [m]
    path = ikopt.Line(
        start=start,
        direction=(end - start) / np.linalg.norm(end - start),
        profile=ikopt.SmoothProfile(length=float(np.linalg.norm(end - start)), duration=1.0),
    )
    return ikopt.Problem(
        name="validation_line",
        robot=robot,
        task=ikopt.PositionTask(path, axes=(0, 1)),  # the end effector's x, y [m]
        costs=[ikopt.KineticEnergy()],  # integral of kinetic energy [J s]
    )


def main(out_dir: str | None = None) -> ikopt.Result:
    problem = build_problem()
    result = ikopt.plan(problem, "ibgkp", final_dt=0.02, n_runs=16)
    for k, sol in enumerate(result.solutions, start=1):
        print(f"optimum {k}: {sol.objective:.6f} J s ({sol.status})")
    if out_dir:
        result.save(out_dir)
    return result


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
