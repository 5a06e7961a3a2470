"""The start configurations of configs/workspace_panda.yaml: 10 Panda configurations drawn
uniformly in the middle 60 % of every joint's range (seed 17), keeping those whose end effector
is at least 0.2 m above the base. ``python -m scripts.generate.generate_panda_workspace`` prints the
YAML block; the config holds its output."""

from __future__ import annotations

import argparse

import numpy as np

import ikopt

SEED, COUNT, MARGIN, MIN_HEIGHT = 17, 10, 0.2, 0.2  # [-], [-], [share of range], [m]


def configurations() -> list[np.ndarray]:
    robot = ikopt.load_robot("panda")
    lo, hi = robot.limits.lower, robot.limits.upper
    rng = np.random.default_rng(SEED)
    out = []
    while len(out) < COUNT:
        q = lo + (hi - lo) * (MARGIN + (1 - 2 * MARGIN) * rng.random(robot.nq))
        if robot.frame_placement(q).translation[2] >= MIN_HEIGHT:
            out.append(q)
    return out


def main() -> None:
    print("configurations:")
    for k, q in enumerate(configurations(), start=1):
        print(f'  "{k}": {np.round(q, 4).tolist()}')


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    main()
