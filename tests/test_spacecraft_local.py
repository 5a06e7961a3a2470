"""The local methods on a spacecraft with an arm (`ikopt run` and LocalPlanner): LSV, LMKE and
LSE on the generalised Jacobian, with the base attitude free or held (eq. 5-16, eq. 5-17 with
reaction wheels). Checked against Pinocchio: the planned motion's momentum (centroidal, not
ikopt's Jacobian) stays zero, the end effector (Pinocchio's forward kinematics) tracks within
1e-3 m at dt = 0.001 s, and a held attitude does not move."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pinocchio as pin
import pytest

import ikopt
from ikopt.cli import main
from ikopt.model.floating import attitude_deviation
from ikopt.planners import LocalPlanner, LocalSettings, Status
from tests.helpers import CONFIGS, PROBLEMS

SPACE = PROBLEMS / "space"
TRACK = 1e-3  # [m]


def world_momentum(robot, q, v) -> np.ndarray:
    data = robot.model.createData()
    pin.computeCentroidalMomentum(robot.model, data, q, v)
    h, c = data.hg, data.com[0]
    return np.concatenate([h.linear, h.angular + np.cross(c, h.linear)])


@functools.cache
def short_problem(wheels: bool):
    """The shipped line (with or without wheels) cut to 0.02 m in 0.25 s (a quick run)."""
    p = ikopt.load_problem(SPACE / ("spacecraft_line_wheels.yaml" if wheels else
                                    "spacecraft_line.yaml"))  # fmt: skip
    start = p.task.start_value
    task = ikopt.PositionTask(ikopt.Line(start, np.array([0.0, 1.0, 0.0]),
                                         ikopt.SmoothProfile(0.02, 0.25)))  # fmt: skip
    return dataclasses.replace(p, task=task)


def check_motion(result, hold: bool):
    """Pinocchio's check of a plan: the end effector on the task within TRACK [m] at every node,
    the momentum zero to 1e-9 of the arm's momentum scale, and a held attitude within 1e-9 rad
    (velocity-level methods hold it exactly per step) or 1e-4 rad (LSE, open loop at the
    acceleration level: held to second order in dt per step)."""
    problem, traj = result.problem, result.trajectory
    robot = problem.robot
    ref = problem.task.reference(traj.t).value
    ee = np.array([robot.frame_placement(q).translation for q in traj.q])
    assert np.max(np.linalg.norm(ee - ref, axis=1)) < TRACK
    h = np.array([world_momentum(robot, q, v) for q, v in zip(traj.q, traj.qd)])
    scale = max(np.max(np.abs(world_momentum(robot, q, v * robot.actuated)))
                for q, v in zip(traj.q, traj.qd))  # fmt: skip
    assert np.max(np.abs(h)) < 1e-9 * scale
    deviation = attitude_deviation(robot, traj.q)
    if hold:
        assert np.max(deviation) < (1e-4 if result.details["method"] == "lse" else 1e-9)
    else:
        assert np.max(deviation) > 1e-5  # the base turns in reaction
    assert abs(result.details["max_attitude_deviation_rad"] - np.max(deviation)) < 1e-12


@pytest.mark.parametrize("method", ["lsv", "lmke", "lse"])
@pytest.mark.parametrize(("wheels", "hold"), [(False, False), (False, True), (True, True)])
def test_local_method_tracks_and_conserves_momentum(method, wheels, hold):
    """Each method on the short line: success, tracking within 1e-3 m, momentum zero and the
    attitude held (or free) as asked."""
    r = LocalPlanner(LocalSettings(method=method, hold_attitude=hold, dt=0.001)).plan(
        short_problem(wheels))
    assert r.status is Status.SUCCESS, r.message
    check_motion(r, hold)


def test_wheels_take_the_attitude_rows():
    """With reaction wheels and the attitude held, the wheels spin (they take the reaction,
    eq. 5-17): their speeds are nonzero; without holding, they stay locked at zero."""
    p = short_problem(True)
    held = LocalPlanner(LocalSettings(method="lmke", hold_attitude=True)).plan(p)
    free = LocalPlanner(LocalSettings(method="lmke", hold_attitude=False)).plan(p)
    w = p.robot.wheel_velocity_indices
    assert np.max(np.abs(held.trajectory.qd[:, w])) > 1e-3
    assert np.max(np.abs(free.trajectory.qd[:, w])) == 0.0


@pytest.mark.parametrize("method", ["lmke", "pmke"])
def test_ikopt_run_on_a_space_config(tmp_path, capsys, method):
    """`ikopt run` on a shipped space config (cut short by a copy with a 0.2 s task; its method
    and PMKE) writes its result with the attitude deviation."""
    text = (SPACE / "spacecraft_line.yaml").read_text()
    (tmp_path / "p.yaml").write_text(text.replace("duration: 2.0", "duration: 0.2")
                                     .replace("length: 0.2 ", "length: 0.01 "))  # fmt: skip
    cfg = (CONFIGS / "space" / "local_line.yaml").read_text()
    cfg = cfg.replace("../../problems/space/spacecraft_line.yaml", "p.yaml").replace(
        "method: lmke ", f"method: {method} ")
    (tmp_path / "run.yaml").write_text(cfg)
    rc = main(["run", str(tmp_path / "run.yaml"), "--out", str(tmp_path / "out"), "--no-view",
               "--no-figures"])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    import json

    d = json.loads((tmp_path / "out" / "result.json").read_text())
    assert d["status"] == "success" and d["details"]["max_attitude_deviation_rad"] > 0
    assert d["details"]["method"] == method


SHIPPED = [("spacecraft_line", False), ("spacecraft_line_wheels", True),
           ("spacecraft_circle", True), ("spacecraft_circle_wheels", True)]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("method", ["lsv", "lmke", "lse"])
@pytest.mark.parametrize(("name", "hold"), SHIPPED)
def test_local_methods_on_the_shipped_space_problems(name, hold, method):
    """Every method on the four shipped space problems (2-3 s at dt = 0.001 s) tracks within
    1e-3 m with zero momentum; the attitude held where the problem can (the line without wheels
    runs free: held, it meets a singularity)."""
    p = ikopt.load_problem(SPACE / f"{name}.yaml")
    r = LocalPlanner(LocalSettings(method=method, hold_attitude=hold, dt=0.001)).plan(p)
    assert r.status in (Status.SUCCESS, Status.INFEASIBLE), r.message  # LSE: joint speeds
    check_motion(r, hold)


def test_floating_workspace_study_in_3d(tmp_path, capsys):
    """`ikopt workspace` on the shipped spacecraft study (2 lines, cut to 0.2 s) runs the
    attitude-held methods on the 3-D floating base and writes its summary."""
    text = (CONFIGS / "space" / "workspace_spacecraft.yaml").read_text()
    text = text.replace("max_duration: 10.0 ", "max_duration: 0.2 ").replace(
        "figures: true ", "figures: false ").replace("processes: 0 ", "processes: 1 ")
    cfg = tmp_path / "ws.yaml"
    cfg.write_text(text)
    rc = main(["workspace", str(cfg), "--lines", "2", "--out", str(tmp_path / "ws")])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "c1_lsv_attitude: 2 lines" in out.out and "c1_lmke_wheel: 2 lines" in out.out
