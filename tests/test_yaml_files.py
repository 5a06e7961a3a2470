"""Every shipped YAML file (problems/ recursively, configs/) loads and validates; problems start
on their task's start point."""

from __future__ import annotations

import numpy as np
import pytest

from ikopt.cli import main
from ikopt.config import load_any
from ikopt.problem import InitialKind
from tests.helpers import CONFIGS, PROBLEMS, ROOT

FILES = sorted([*PROBLEMS.rglob("*.yaml"), *CONFIGS.rglob("*.yaml")])
IDS = [str(p.relative_to(ROOT)) for p in FILES]
START_TOL = 1e-6  # [m]


def ee_position(robot, q) -> np.ndarray:
    """World position [m] of the robot's end-effector frame on its task-space axes (Pinocchio)."""
    return robot.frame_placement(q).translation[list(robot.task_space.rows)]


def test_files_are_found():
    """The parametrisation sees the shipped problems and configs (at least 80 files)."""
    assert len(FILES) >= 80
    assert any(p.parent == CONFIGS for p in FILES)


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_file_validates(path, capsys):
    """`ikopt validate FILE` accepts the file with exit status 0 and reports it valid."""
    rc = main(["validate", str(path)])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "valid" in out


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_file_loads_and_starts_on_its_path(path):
    """load_any builds it; the end effector at the seed and, when fixed, at q0 is on the task
    start (1e-6 m)."""
    loaded = load_any(path)
    if hasattr(loaded, "configurations"):  # a workspace study: every q0 on its start point
        for label, q0 in loaded.configurations.items():
            np.testing.assert_allclose(
                ee_position(loaded.robot, q0), loaded.starts[label], rtol=0, atol=START_TOL
            )
            if loaded.start is not None:
                np.testing.assert_allclose(loaded.starts[label], loaded.start, rtol=0, atol=0)
        return
    # run and Pareto configs name one problem; a campaign names many (check its first)
    problems = getattr(loaded, "problems", None)
    context = getattr(loaded, "context", None)  # an energy/cycle-time front: its problem
    problem = problems[0] if problems else getattr(context or loaded, "problem", loaded)
    robot, task = problem.robot, problem.task
    assert problem.seed_configuration is not None
    assert problem.seed_configuration.shape == (robot.nq,)
    start = task.reference(0.0).value[0]
    np.testing.assert_allclose(start, task.start_value, rtol=0, atol=1e-12)
    # the seed is on the task's start: its position by Pinocchio, and every part of the error
    position = robot.frame_placement(problem.seed_configuration, task.frame).translation
    np.testing.assert_allclose(
        position, task.reference_points(np.array([0.0]), anchor=position)[0], rtol=0, atol=START_TOL
    )
    error = task.error(robot, problem.seed_configuration, start)
    assert all(float(v) <= START_TOL for v in task.tracking_errors(error).values())
    if problem.initial.kind is InitialKind.FIXED:
        q0 = problem.initial.configuration
        assert q0 is not None
        np.testing.assert_allclose(
            ee_position(robot, q0), task.trajectory.start, rtol=0, atol=START_TOL
        )
