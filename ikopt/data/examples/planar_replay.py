"""Replay: evaluate a joint trajectory file against a problem (here one LMKE just wrote).

Run: python planar_replay.py [WORK_DIR]  (a copy: ikopt examples copy planar_replay)
"""

import sys
import tempfile
from pathlib import Path

import ikopt

PROBLEM = "validation_line"  # a shipped problem, by name (ikopt configs lists them)


def main(work: str | None = None) -> ikopt.Result:
    problem = ikopt.load_problem(PROBLEM)
    folder = Path(work or tempfile.mkdtemp()) / "lmke"
    ikopt.plan(problem, "local", method="lmke", feedback_gain=50.0).save(folder)
    replayed = ikopt.plan(problem, "replay", trajectory=folder / "trajectory.csv")
    print(f"replay: {replayed.status.value}, {replayed.message}")
    return replayed


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
