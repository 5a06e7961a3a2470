"""Planning a spacecraft that carries a nonzero initial momentum h_0: the local methods and
``ibgkp_floating`` move the base with the drift the momentum carries (v_b = G qd_m + b). Checked
with Pinocchio's own centroidal momentum (not ikopt's generalised Jacobian): the planned motion's
momentum stays h_0 to 1e-9 relative, and Pinocchio's forward kinematics tracks the task."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pinocchio as pin
import pytest

import ikopt
from ikopt.model import load_builtin
from ikopt.model.builtin import spacecraft_base, spacecraft_wheels
from ikopt.model.spacecraft import build_spacecraft
from ikopt.planners import LocalPlanner, LocalSettings, Status
from tests.helpers import PROBLEMS

H0 = (2.0, -1.0, 0.5, 0.05, 0.08, -0.1)  # [N s, N m s]: about 1 cm/s of drift


def world_momentum(robot, q, v) -> np.ndarray:
    """Pinocchio's system momentum (6) about the inertial origin [N s, N m s]."""
    data = robot.model.createData()
    pin.computeCentroidalMomentum(robot.model, data, q, v)
    h, c = data.hg, data.com[0]
    return np.concatenate([h.linear, h.angular + np.cross(c, h.linear)])


@functools.cache
def drifting_problem(wheels: bool, distance: float = 0.02, duration: float = 0.25):
    """The shipped line's spacecraft with momentum H0, the hand on a short line from its start."""
    name = "spacecraft_line_wheels.yaml" if wheels else "spacecraft_line.yaml"
    p = ikopt.load_problem(PROBLEMS / "space" / name)
    base = dataclasses.replace(spacecraft_base(), momentum=H0)
    robot = build_spacecraft(load_builtin("panda"), base, spacecraft_wheels() if wheels else ())
    task = ikopt.PositionTask(ikopt.Line(p.task.start_value, np.array([0.0, 1.0, 0.0]),
                                         ikopt.SmoothProfile(distance, duration)))  # fmt: skip
    return dataclasses.replace(p, robot=robot, task=task)


def check_momentum_and_tracking(result, track: float):
    """Pinocchio's momentum of every node is H0 to 1e-9 relative; the hand within ``track`` [m]
    of the task; the base moved (the drift is real: more than the hand's own path)."""
    problem, traj = result.problem, result.trajectory
    robot, h0 = problem.robot, np.asarray(H0)
    h = np.array([world_momentum(robot, q, v) for q, v in zip(traj.q, traj.qd)])
    assert np.max(np.linalg.norm(h - h0, axis=1)) <= 1e-9 * np.linalg.norm(h0)
    ref = problem.task.reference(traj.t).value
    ee = np.array([robot.frame_placement(q).translation for q in traj.q])
    assert np.max(np.linalg.norm(ee - ref, axis=1)) < track
    assert np.linalg.norm(traj.q[-1, :3] - traj.q[0, :3]) > 1e-3  # the base drifted


@pytest.mark.parametrize("method", ["lsv", "lmke", "lse"])
@pytest.mark.parametrize(("wheels", "hold"), [(False, False), (True, True)])
def test_local_method_plans_with_a_nonzero_momentum(method, wheels, hold):
    """Each local method on the drifting spacecraft at dt 0.001 s: success, Pinocchio's momentum
    H0 at every node to 1e-9 relative, the hand within 1e-3 m (LSE with the wheels holding the
    attitude runs its full duration but a wrist joint passes its speed limit: INFEASIBLE)."""
    r = LocalPlanner(LocalSettings(method=method, hold_attitude=hold, dt=0.001)).plan(
        drifting_problem(wheels))
    if method == "lse" and hold:  # LSE's torque-minimal null motion outruns a joint limit
        assert r.status in (Status.SUCCESS, Status.INFEASIBLE), r.message
        assert r.status is Status.SUCCESS or "joint_velocity" in r.message
    else:
        assert r.status is Status.SUCCESS, r.message
    check_momentum_and_tracking(r, 1e-3)
    if hold:  # the wheels hold the attitude against the arm and the momentum's spin
        from ikopt.model.floating import attitude_deviation

        assert np.max(attitude_deviation(r.problem.robot, r.trajectory.q)) < 1e-4


def test_without_the_drift_the_hand_would_miss():
    """The drift matters: the same joint motion replayed at zero momentum (G qd_m alone) puts
    the hand more than 1 mm off the task, so the test above can't pass by ignoring h_0."""
    r = LocalPlanner(LocalSettings(method="lmke", hold_attitude=True, dt=0.001)).plan(
        drifting_problem(True))
    robot, traj = r.problem.robot, r.trajectory
    from ikopt.model.floating import base_velocity_map, floating_split

    s = floating_split(robot)
    q = traj.q[0].copy()
    for k in range(len(traj.t) - 1):
        v = traj.qd[k].copy()
        v[s.base] = base_velocity_map(robot, q) @ v[s.actuated]
        q = pin.integrate(robot.model, q, v * (traj.t[k + 1] - traj.t[k]))
    ref = r.problem.task.reference(traj.t[-1:]).value[0]
    assert np.linalg.norm(robot.frame_placement(q).translation - ref) > 1e-3


def test_ibgkp_floating_plans_with_a_nonzero_momentum():
    """ibgkp_floating on the drifting spacecraft with wheels (5 intervals, one seed): success,
    the hand on the task to 1e-8 m at every node, Pinocchio's momentum H0 at every node (the
    start's drift velocity included) to 1e-9 relative."""
    from ikopt.planners.floating_ibgkp import FloatingIbgkpPlanner, FloatingIbgkpSettings

    p = drifting_problem(True)
    r = FloatingIbgkpPlanner(FloatingIbgkpSettings(intervals=5, seeds=("lmke",))).solve(p)
    assert r.status is Status.SUCCESS, r.message
    check_momentum_and_tracking(r, 1e-8)


def test_mujoco_replay_of_a_drifting_plan():
    """LMKE's plan on the drifting spacecraft with wheels (attitude held) replayed in MuJoCo from
    the plan's start velocity: base attitude within 1e-4 rad and hand within 1e-4 m of the plan,
    MuJoCo's momentum constant to 1e-9 relative (and nonzero: the drift is simulated)."""
    pytest.importorskip("mujoco")
    from ikopt.simulation.floating import replay_floating

    r = LocalPlanner(LocalSettings(method="lmke", hold_attitude=True, dt=0.001)).plan(
        drifting_problem(True))
    traj = r.trajectory
    rep = replay_floating(r.problem.robot, traj.t, traj.q, timestep=1e-3, v0=traj.qd[0])
    assert rep.attitude_error.max() < 1e-4 and rep.ee_error.max() < 1e-4
    h0 = np.linalg.norm(rep.momentum[0])
    assert h0 > 1.0  # [N s, N m s] about H0's size
    assert np.max(np.abs(rep.momentum - rep.momentum[0])) < 1e-9 * h0
