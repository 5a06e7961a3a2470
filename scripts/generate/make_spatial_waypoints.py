"""Write problems/spatial/data/xarm7_waypoints.csv: 7 time-stamped poses of the xArm7's
end-effector frame (link_eef) over 2 s, taken from the forward kinematics of a smooth joint
motion from rest to rest (so every waypoint is reachable), as t, x, y, z, qx, qy, qz, qw [s, m, -].

Usage: python -m scripts.generate.make_spatial_waypoints [--check]   (--check: compare, write nothing)
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ikopt.model import load_builtin
from ikopt.task.rotation import matrix_quaternion
from scripts.report import ROOT

OUT = ROOT / "problems/spatial/data/xarm7_waypoints.csv"
Q0 = np.array([0.0, -0.4, 0.0, 0.9, 0.0, 1.3, 0.0])  # [rad]
AMPLITUDE = np.array([0.5, 0.2, 0.3, -0.3, 0.4, 0.2, 0.6])  # [rad]
TIMES = np.linspace(0.0, 2.0, 7)  # [s]


def text() -> str:
    robot = load_builtin("xarm7")
    rows = ["t,x,y,z,qx,qy,qz,qw"]
    for t in TIMES:
        q = Q0 + AMPLITUDE * np.sin(np.pi * t / 4.0) ** 2 * np.array([1, 1, 1, 1, -1, 1, 1])
        M = robot.frame_placement(q)
        values = [t, *M.translation, *matrix_quaternion(M.rotation)]
        rows.append(",".join(f"{v:.12f}" for v in values))
    return "\n".join(rows) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args()
    new = text()
    if args.check:
        same = OUT.read_text(encoding="utf-8") == new
        print("reproduces" if same else "differs")
        sys.exit(0 if same else 1)
    OUT.write_text(new, encoding="utf-8")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
