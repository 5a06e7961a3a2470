"""The shipped drifting space problems (a nonzero initial momentum h_0, without and with reaction
wheels): each validates at the CLI and plans, the plan's momentum checked with Pinocchio's own
centroidal momentum (not ikopt's generalised Jacobian) against h_0 read from the YAML file
itself (not through ikopt's loader)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yaml

import ikopt
from ikopt.cli import main
from ikopt.planners import LocalPlanner, LocalSettings, Status
from tests.helpers import PROBLEMS

#: (problem, has wheels): the attitude is held where the wheels can take up the tumble.
DRIFTING = [("spacecraft_line_drift", False), ("spacecraft_line_wheels_drift", True)]


def stated_momentum(name: str) -> np.ndarray:
    """h_0 (6) [N s, N m s] as the YAML file writes it (linear, then angular)."""
    doc = yaml.safe_load((PROBLEMS / "space" / f"{name}.yaml").read_text(encoding="utf-8"))
    fb = doc["robot"]["floating_base"]
    return np.array([*fb["linear_momentum"], *fb["angular_momentum"]], dtype=float)


def pinocchio_momentum(robot, q, v) -> np.ndarray:
    """Pinocchio's system momentum (6) about the inertial origin [N s, N m s]."""
    data = robot.model.createData()
    pin.computeCentroidalMomentum(robot.model, data, q, v)
    h, c = data.hg, data.com[0]
    return np.concatenate([h.linear, h.angular + np.cross(c, h.linear)])


def check_plan(result, name: str, track: float) -> None:
    """Pinocchio's momentum at every node is the file's h_0 to 1e-9 relative; Pinocchio's hand
    within ``track`` [m] of the task at every node; the base drifted more than 1 cm (h_0
    carries it 2.1 cm in 2 s: a plan ignoring h_0 cannot pass)."""
    problem, traj = result.problem, result.trajectory
    h0 = stated_momentum(name)
    assert np.linalg.norm(h0) > 1.0
    h = np.array([pinocchio_momentum(problem.robot, q, v) for q, v in zip(traj.q, traj.qd)])
    assert np.max(np.linalg.norm(h - h0, axis=1)) <= 1e-9 * np.linalg.norm(h0)
    ref = problem.task.reference(traj.t).value
    ee = np.array([problem.robot.frame_placement(q).translation for q in traj.q])
    assert np.max(np.linalg.norm(ee - ref, axis=1)) < track
    assert np.linalg.norm(traj.q[-1, :3] - traj.q[0, :3]) > 0.01


@pytest.mark.parametrize(("name", "wheels"), DRIFTING)
def test_drifting_problem_validates(name, wheels, capsys):
    """`ikopt validate` accepts the shipped drifting problem (exit 0, its name in the line)."""
    rc = main(["validate", str(PROBLEMS / "space" / f"{name}.yaml")])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert f"valid problem: {name}" in out.out


@pytest.mark.parametrize(("name", "wheels"), DRIFTING)
def test_drifting_problem_plans_with_its_momentum(name, wheels):
    """LSV over the whole 2 s line at dt 0.01 s (a short run; the attitude held with the wheels,
    free without): success, Pinocchio's momentum h_0 at every node, the hand within 5 mm (the
    open-loop Euler error of the coarse step); with the wheels the base attitude held to 1e-9
    rad although h_0 alone would turn it 6 mrad in the 2 s."""
    p = ikopt.load_problem(PROBLEMS / "space" / f"{name}.yaml")
    r = LocalPlanner(LocalSettings(method="lsv", hold_attitude=wheels, dt=0.01)).plan(p)
    assert r.status is Status.SUCCESS, r.message
    check_plan(r, name, 5e-3)
    if wheels:
        assert r.details["max_attitude_deviation_rad"] < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("method", ["lsv", "lmke"])
@pytest.mark.parametrize(("name", "wheels"), DRIFTING)
def test_drifting_problem_local_methods_at_1ms(name, wheels, method):
    """LSV and LMKE at dt 0.001 s (about 40 s each under load): the hand within 1e-3 m, the
    momentum h_0 at every node; with the wheels the attitude held to 1e-6 rad."""
    p = ikopt.load_problem(PROBLEMS / "space" / f"{name}.yaml")
    r = LocalPlanner(LocalSettings(method=method, hold_attitude=wheels, dt=0.001)).plan(p)
    assert r.status in (Status.SUCCESS, Status.INFEASIBLE), r.message
    check_plan(r, name, 1e-3)
    if wheels:
        assert r.details["max_attitude_deviation_rad"] < 1e-6


@pytest.mark.slow
@pytest.mark.parametrize(("name", "wheels"), DRIFTING)
def test_drifting_problem_global_plan(name, wheels):
    """ibgkp_floating on N = 10 intervals (longer than 10 s): success, the hand on the task to
    1e-8 m at every node, Pinocchio's momentum h_0 at every node."""
    from ikopt.planners import FloatingIbgkpPlanner, FloatingIbgkpSettings

    p = ikopt.load_problem(PROBLEMS / "space" / f"{name}.yaml")
    r = FloatingIbgkpPlanner(FloatingIbgkpSettings(intervals=10)).solve(p)
    assert r.status is Status.SUCCESS, r.message
    check_plan(r, name, 1e-8)
