"""PMKE/PMCI/pmke_global trajectories of this tree against another source tree (the
compiled prediction solve must not change a result): the variants of bench_pmke.py on its
planar3r and Panda lines and on the Panda pose line (problems/spatial/panda_pose_line.yaml, its
free start solved by inverse kinematics from the Panda line's start), run in two fresh processes,
one per tree; prints the largest |dq| [rad] per run and whether failures, guess replacements and
update counts agree.

    git archive <commit> | tar -x -C /tmp/ikopt-base
    python -m scripts.bench.compare_predictive --baseline-src /tmp/ikopt-base
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def dump(out: str) -> None:
    """Run every case in this process (whichever ikopt PYTHONPATH resolves) into ``out``."""
    from ikopt.config.loader import load_problem
    from ikopt.local import LSV, EngineSettings, run_batch
    from ikopt.model import load_builtin
    from ikopt.planners.local import LocalSettings
    from ikopt.task import Line, PositionTask, SmoothProfile
    from ikopt.task.projection import solve_ik
    from scripts.bench.bench_pmke import CASES, GRAPH, VARIANTS, secondary

    jobs = []
    for name, (q0, d, length) in CASES.items():
        robot = load_builtin(name)
        axes = robot.task_space.rows
        start = robot.frame_placement(q0).translation[list(axes)]
        line = Line(start, d / np.linalg.norm(d), SmoothProfile(length, 1.0))
        jobs.append((name, robot, PositionTask(line, axes=axes), q0))
    pose = load_problem(ROOT / "problems/spatial/panda_pose_line.yaml")
    start = pose.task.reference(np.array([0.0])).value[0]
    q0 = solve_ik(pose.robot, pose.task, start, q_guess=CASES["panda"][0]).q
    jobs.append(("panda pose line", pose.robot, pose.task, q0))
    arrays = {}
    for name, robot, task, q0 in jobs:
        for label, kw in VARIANTS.items():
            if label == GRAPH:
                continue  # a setting of this tree only (the baseline's pmke_global, before)
            sec = secondary(robot, task, LocalSettings(**kw))
            run = run_batch(robot, LSV(), [task], np.asarray(q0)[None],
                            EngineSettings(indices=False), secondary=sec)  # fmt: skip
            arrays[f"{name} | {label} | q"] = np.asarray(run.q)
            arrays[f"{name} | {label} | counts"] = np.array(
                [sec.failures, sec.nlp.ascents, len(sec.update_times)]
            )
    np.savez(out, **arrays)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline-src", type=Path, required=True)
    ap.add_argument("--dump", help=argparse.SUPPRESS)  # internal: one tree's run
    args = ap.parse_args()
    if args.dump:
        dump(args.dump)
        return
    files = {}
    with tempfile.TemporaryDirectory(prefix="ikopt-compare-") as tmp:
        for tree in ("this", "baseline"):
            src = ROOT if tree == "this" else args.baseline_src.resolve()
            files[tree] = str(Path(tmp) / f"{tree}.npz")
            # -P: no working directory on sys.path, so src's ikopt comes first and this tree's
            # scripts package after it
            env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(src), str(ROOT)])}
            cmd = [sys.executable, "-P", "-m", "scripts.bench.compare_predictive",
                   "--baseline-src", str(src), "--dump", files[tree]]  # fmt: skip
            subprocess.run(cmd, env=env, cwd=src, check=True)
        a, b = np.load(files["this"]), np.load(files["baseline"])
        for key in a.files:
            x, y = a[key], b[key]
            if key.endswith("q"):
                same_nan = np.array_equal(np.isfinite(x), np.isfinite(y))
                m = np.isfinite(x) & np.isfinite(y)
                print(f"{key[:-4]}: max |dq| = {np.abs(x[m] - y[m]).max():.3g} rad, "
                      f"same non-finite entries: {same_nan}")  # fmt: skip
            else:
                print(
                    f"{key[:-9]}: failures, replaced guesses, updates {x.tolist()} vs "
                    f"{y.tolist()}: {'same' if np.array_equal(x, y) else 'DIFFERENT'}"
                )


if __name__ == "__main__":
    main()
