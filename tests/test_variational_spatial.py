"""The variational (Nedungadi) planner on a spatial arm: the Panda's 6-D pose line without limits
(problems/spatial/panda_pose_line_free.yaml), one degree of redundancy. A reduced scan (one
manifold component, 8 scan points) so it runs in seconds; the shipped config's full scan runs in
scripts/reproduce/reproduce_validation.py --spatial. Every solution is checked by Pinocchio alone: it
tracks the pose (position and log3 orientation), starts at the start pose at rest, ends at rest,
and its gravity-free torque has no null-space component (the Euler-Lagrange condition); 2 pi
copies of one root are reported once."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from ikopt.config import load_run
from ikopt.planners.variational import Shooter, VariationalPlanner
from tests.helpers import CONFIGS, node_errors, null_torque_ratio

CONFIG = CONFIGS / "spatial" / "variational_panda_pose.yaml"
#: The reduced scan: the component of the problem's start configuration only.
REDUCED = {"seeds": 1, "scan_points": 8, "manifold_step": 0.05, "check_intervals": 10, "dt": 0.005}
INTERIOR = np.arange(10, 200, 10)  # node indices (t = 0.05 ... 0.95 s at dt = 0.005 s)


@pytest.fixture(scope="module")
def cfg():
    return load_run(CONFIG)


@pytest.fixture(scope="module")
def settings(cfg):
    return dataclasses.replace(cfg.settings, **REDUCED)


@pytest.fixture(scope="module")
def result(cfg, settings):
    """The reduced scan's result (a few seconds)."""
    return VariationalPlanner(settings, seed=0).solve(cfg.problem)


@pytest.fixture(scope="module")
def solutions(cfg, settings, result):
    """(report, trajectory at dt = 0.005 s) of every solution, re-integrated from its start."""
    shooter = Shooter(cfg.problem, settings)
    return [
        (o, shooter.trajectory(np.array(o["start_configuration"])))
        for o in result.details["optima"]
    ]


def test_the_scan_finds_a_minimum(result):
    """The reduced scan finds at least one minimum and one saddle on the start's component."""
    kinds = [o["minimum"] for o in result.details["optima"]]
    assert any(kinds) and not all(kinds), kinds


def test_solutions_track_the_pose(cfg, solutions):
    """|p - p_ref| <= 1e-8 m and |log3(R_ref^T R)| <= 1e-8 rad at every node (Pinocchio)."""
    for o, traj in solutions:
        pos, ang = node_errors(cfg.problem, traj)
        assert pos <= 1e-8 and ang <= 1e-8, f"rank {o['rank']}: {pos:.2g} m, {ang:.2g} rad"


def test_solutions_start_and_end_at_rest(solutions):
    """qd(0) = 0 exactly and |qd(T)| <= 1e-6 rad/s (eq. 4-7 and eq. 4-25)."""
    for o, traj in solutions:
        assert np.all(traj.qd[0] == 0.0), f"rank {o['rank']}"
        assert np.abs(traj.qd[-1]).max() <= 1e-6, f"rank {o['rank']}: qd(T) = {traj.qd[-1]}"


def test_torque_lies_in_the_range_of_the_pose_jacobian_transpose(cfg, solutions):
    """Euler-Lagrange on the 6-D task: z^T (M qdd + n) = 0 (1e-6 relative), tau from Pinocchio's
    RNEA with gravity zero and z the unit null vector of the 6 x 7 task Jacobian from scipy."""
    problem = cfg.problem
    model = problem.robot.model.copy()
    model.gravity = pin.Motion.Zero()
    zero_gravity = (model, model.createData())
    for o, traj in solutions:
        ratio = null_torque_ratio(problem.robot, problem.task, zero_gravity, traj, INTERIOR)
        assert ratio.max() <= 1e-6, f"rank {o['rank']}: null-space torque {ratio.max():.3g}"


def test_two_pi_copies_are_reported_once(cfg, solutions):
    """No two reported solutions are the same motion modulo 2 pi on the revolute joints."""
    robot = cfg.problem.robot
    for i, (_, a) in enumerate(solutions):
        for _, b in solutions[i + 1 :]:
            assert np.abs(robot.angle_difference(a.q, b.q)).max() > 1e-3
