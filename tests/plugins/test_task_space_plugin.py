"""A task space added from outside the package, in this one file: the frame's x and y [m] as a
new :class:`~ikopt.task.Task` written with only its error/Jacobian-level members, registered for
YAML, checked by :func:`ikopt.testing.check_task`, planned by IBGKP from Python and by
``ikopt run`` on a YAML file naming it."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest

import ikopt
from ikopt.cli import main
from ikopt.task import Task, Trajectory
from ikopt.testing import check_task
from tests.helpers import PROBLEMS, get_robot


@dataclass(frozen=True, eq=False)
class PlaneTask(Task):
    """The frame's world x, y [m] follow a 2-D trajectory (the Jacobian rows: linear x, y)."""

    trajectory: Trajectory
    frame: str | None = None

    @property
    def dim(self) -> int:
        return 2

    def value(self, robot, q):
        return robot.frame_placement(q, self.frame).translation[:2].copy()

    def symbolic_value(self, frame, q):
        return frame.placement(q)[0][[0, 1]]

    def select(self, frame_rows):
        return frame_rows[[0, 1]] if isinstance(frame_rows, np.ndarray) else frame_rows[[0, 1], :]


ikopt.register_task_space(
    "plane_xy",
    lambda inp: PlaneTask(inp.trajectory, inp.frame),
    axes=lambda robot: (0, 1),
    orientation=False,
)

#: IBGKP on one coarse level: a few seconds.
COARSE = {"levels": [13], "initial_configurations": 4, "n_runs": 2, "processes": 1}


def _plane_problem(tmp_path):
    """The validation line's problem file with ``space: plane_xy``."""
    text = (PROBLEMS / "validation_line.yaml").read_text(encoding="utf-8")
    assert "  kind: line\n" in text
    path = tmp_path / "plane_line.yaml"
    path.write_text(text.replace("  kind: line\n", "  kind: line\n  space: plane_xy\n"), "utf-8")
    return path


def test_plane_task_keeps_the_task_contract():
    """Jacobian and drift of the plugin task against finite differences, symbolic against
    numeric (ikopt.testing.check_task)."""
    robot = get_robot("planar3r")
    path = ikopt.Line([0.4, 0.0], [0.0, 1.0], ikopt.SmoothProfile(length=0.1, duration=1.0))
    check_task(PlaneTask(path), robot)


def test_yaml_names_the_plugin_space_and_ibgkp_plans_it(tmp_path):
    """A problem file with ``space: plane_xy`` builds a PlaneTask, and IBGKP's optimum on it
    equals the built-in position task's (the same x, y rows) within 1e-9 relative."""
    problem = ikopt.load_problem(_plane_problem(tmp_path))
    assert isinstance(problem.task, PlaneTask)
    settings = {**COARSE, "levels": tuple(COARSE["levels"])}
    plugin = ikopt.plan(problem, "ibgkp", **settings)
    builtin = ikopt.plan(ikopt.load_problem(PROBLEMS / "validation_line.yaml"), "ibgkp", **settings)
    assert plugin.success and builtin.success
    assert plugin.evaluation.objective == pytest.approx(builtin.evaluation.objective, rel=1e-9)


def test_ikopt_run_plans_a_yaml_naming_the_plugin_space(tmp_path, capsys):
    """``ikopt run`` (in process, the space registered above) solves the run file and writes a
    result tracking the line within 1e-6 m."""
    run = tmp_path / "run.yaml"
    run.write_text(
        f"problem: {_plane_problem(tmp_path).name}\n"
        f"planner: {json.dumps({'kind': 'ibgkp', **COARSE})}\n"
        f"output: {{dir: {tmp_path / 'out'}, figures: false}}\n",
        encoding="utf-8",
    )
    assert main(["run", str(run), "--no-view"]) == 0, capsys.readouterr().err
    doc = json.loads((tmp_path / "out" / "result.json").read_text(encoding="utf-8"))
    assert doc["status"] == "success" and doc["problem"]["task"]["space"] == "PlaneTask"
    assert doc["metrics"]["max_tracking_error_m"] < 1e-6
