"""BatchProjector: batched Gauss-Newton projection onto a task value, interpreted and compiled,
against Pinocchio's forward kinematics."""

from __future__ import annotations

import numpy as np

from ikopt.model import load_builtin
from ikopt.task import Line, PositionTask, SmoothProfile
from ikopt.task.projection import BatchProjector

X0 = np.array([0.4678, 0.0])


def _task() -> PositionTask:
    line = Line(start=X0, direction=np.array([0.0, 1.0]), profile=SmoothProfile(0.1, 1.0))
    return PositionTask(line, axes=(0, 1))


def test_compiled_projection_reaches_the_point_as_interpreted():
    """64 random planar3r configurations projected onto x0: the compiled and the interpreted
    terms give the same configurations (1e-12), and Pinocchio's end-effector position of each
    converged one is x0 (1e-10 m)."""
    robot, task = load_builtin("planar3r"), _task()
    Q = np.random.default_rng(1).uniform(-np.pi, np.pi, size=(64, 3))
    out = [BatchProjector(robot, task, 64, compiled=c)(Q, X0, iterations=30, max_step=0.5)
           for c in (False, True)]  # fmt: skip
    np.testing.assert_allclose(out[1][0], out[0][0], rtol=0, atol=1e-12)
    ok = out[1][1] < 1e-10
    assert ok.sum() > 32
    for q in out[1][0][ok]:
        np.testing.assert_allclose(robot.frame_placement(q).translation[:2], X0, atol=1e-10)
