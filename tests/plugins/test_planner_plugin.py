"""A planner added from outside the package, in this one file: pointwise inverse kinematics
along the path (Gauss-Newton from the previous node, velocities and accelerations by the
backward differences of eq. 3-20), registered with :func:`ikopt.register_planner`, run by
:func:`ikopt.plan` and by ``ikopt run`` on a YAML file naming it, and scored by the evaluation."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass

import numpy as np
import pytest

import ikopt
from ikopt.cli import main
from ikopt.evaluation import JointTrajectory, evaluate
from ikopt.settings import Settings, field, positive
from ikopt.task import solve_ik
from ikopt.transcription import differences
from tests.helpers import PROBLEMS, ROOT


@dataclass(frozen=True)
class PointwiseSettings(Settings):
    dt: float = field(0.02, unit="[s]", check=positive, reason="must be positive",
                      doc="grid step")  # fmt: skip


@ikopt.register_planner
class PointwisePlanner(ikopt.Planner):
    """Inverse kinematics at every node of a uniform grid, each from the previous solution."""

    kind = "pointwise_ik"
    settings_class = PointwiseSettings

    def plan(self, problem, progress=None):
        task, robot = problem.task, problem.robot
        n = max(3, round(task.duration / self.settings.dt))
        t = np.linspace(0.0, task.duration, n + 1)
        q = problem.seed_configuration
        Q = []
        for x in task.reference(t).value:
            q = solve_ik(robot, task, x, q_guess=q, restarts=0).q
            Q.append(q)
        Q = np.array(Q)
        dt = float(t[1] - t[0])
        qd = differences.velocities(Q, dt)
        traj = JointTrajectory(t, Q, qd, differences.accelerations(qd, dt))
        ev = evaluate(problem, traj)
        return ikopt.Result(planner=self.kind, status=ikopt.Status.SUCCESS, trajectory=traj,
                            evaluation=ev, message="pointwise IK")  # fmt: skip


def test_plan_runs_the_registered_planner():
    """ikopt.plan by kind runs it with its settings; the trajectory tracks the line within
    1e-8 m at every node (the task's own error, recomputed here)."""
    problem = ikopt.load_problem(PROBLEMS / "validation_line.yaml")
    result = ikopt.plan(problem, "pointwise_ik", dt=0.05)
    assert result.planner == "pointwise_ik" and len(result.trajectory.t) == 21
    ref = problem.task.reference(result.trajectory.t).value
    errors = [problem.task.error(problem.robot, q, x) for q, x in zip(result.trajectory.q, ref)]
    assert np.max(np.abs(errors)) < 1e-8


def test_evaluation_scores_the_plugin_trajectory():
    """The evaluation's kinetic-energy integral of the plugin's trajectory equals the rectangle
    rule of 1/2 qd^T M qd recomputed from Pinocchio's mass matrix (1e-12 relative)."""
    problem = ikopt.load_problem(PROBLEMS / "validation_line.yaml")
    traj = ikopt.plan(problem, "pointwise_ik", dt=0.05).trajectory
    robot = problem.robot
    ke = [0.5 * v @ robot.mass_matrix(q) @ v for q, v in zip(traj.q, traj.qd)]
    expected = traj.dt * float(np.sum(ke[1:]))
    got = evaluate(problem, traj).kinetic_energy_integral
    assert got == pytest.approx(expected, rel=1e-12)


def test_ikopt_run_names_the_plugin_planner(tmp_path, capsys):
    """``ikopt run`` (in process) on a run file with ``kind: pointwise_ik`` writes its result; a
    bad setting of it fails on one line naming the file and key."""
    run = tmp_path / "run.yaml"
    run.write_text(
        f"problem: {PROBLEMS / 'validation_line.yaml'}\n"
        "planner: {kind: pointwise_ik, dt: 0.05}\n"
        f"output: {{dir: {tmp_path / 'out'}, figures: false}}\n",
        encoding="utf-8",
    )
    assert main(["run", str(run), "--no-view"]) == 0, capsys.readouterr().err
    doc = json.loads((tmp_path / "out" / "result.json").read_text(encoding="utf-8"))
    assert doc["planner"] == "pointwise_ik" and doc["status"] == "success"
    bad = tmp_path / "bad.yaml"
    bad.write_text(run.read_text(encoding="utf-8").replace("dt: 0.05", "dt: -1"), "utf-8")
    capsys.readouterr()
    assert main(["run", str(bad), "--no-view"]) == 2
    assert f"{bad}: planner.dt = -1" in capsys.readouterr().err


def test_make_planner_refuses_an_executor_for_a_planner_without_tasks():
    """A planner not marked ``distributed`` gets no executor (the message names the ones
    that take one)."""
    with pytest.raises(ikopt.IkoptError, match=r"no multi-start to run on an executor \(ibgkp\)"):
        ikopt.make_planner("pointwise_ik", executor=object())


def test_the_command_line_imports_a_plugin_module(tmp_path):
    """``ikopt --plugin MODULE run`` in a fresh process registers the planner from MODULE
    before reading the run file (exit 0); a module that cannot be imported exits 2 on one
    line naming --plugin."""
    run = tmp_path / "run.yaml"
    run.write_text(
        f"problem: {PROBLEMS / 'validation_line.yaml'}\n"
        "planner: {kind: pointwise_ik, dt: 0.1}\n"
        f"output: {{dir: {tmp_path / 'out'}, figures: false}}\n",
        encoding="utf-8",
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "ikopt.cli", *args], capture_output=True,
                              text=True, env=env, cwd=tmp_path, timeout=300)  # fmt: skip

    done = cli("--plugin", "tests.plugins.test_planner_plugin", "run", str(run), "--no-view")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "result.json").is_file()
    missing = cli("--plugin", "no_such_plugin_module", "run", str(run), "--no-view")
    assert missing.returncode == 2
    assert "command line: --plugin = 'no_such_plugin_module': cannot import" in missing.stderr
