"""ibgkp_floating on the spacecraft (the exact-tracking NLP with momentum conservation and the
base pose on SE(3)), and the spacecraft costs. Independent checks: Pinocchio's integrate (SE(3)
step), Pinocchio's body-by-body kinetic energies, its forward kinematics (tracking) and
centroidal momentum (not ikopt's Jacobian), and the problem's limits evaluated numerically."""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import ikopt
from ikopt.costs import ArmKineticEnergy, AttitudeDeviation, KineticEnergy, WheelKineticEnergy
from ikopt.model import load_builtin
from ikopt.model.floating import attitude_deviation
from ikopt.model.series import NodeSeries
from ikopt.planners import FloatingIbgkpPlanner, FloatingIbgkpSettings, Status
from ikopt.planners.floating_ibgkp import base_integrate
from tests.helpers import PROBLEMS

SPACE = PROBLEMS / "space"


def world_momentum(robot, q, v) -> np.ndarray:
    data = robot.model.createData()
    pin.computeCentroidalMomentum(robot.model, data, q, v)
    h, c = data.hg, data.com[0]
    return np.concatenate([h.linear, h.angular + np.cross(c, h.linear)])


@pytest.mark.parametrize("scale", [1.0, 1e-3, 1e-7, 0.0])
def test_base_integrate_is_pinocchios_free_flyer_integration(scale):
    """The SE(3) step of the NLP equals pin.integrate on the base to 1e-14, at large, small and
    zero rotations (its series branch)."""
    robot = load_builtin("panda_spacecraft")
    b, v = ca.SX.sym("b", 7), ca.SX.sym("v", 6)
    step = ca.Function("step", [b, v], [base_integrate(b, v, 0.05)])
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = pin.randomConfiguration(robot.model, -np.ones(robot.nq), np.ones(robot.nq))
        vel = np.zeros(robot.nv)
        vel[:6] = scale * rng.standard_normal(6)
        expected = pin.integrate(robot.model, q, 0.05 * vel)[:7]
        assert np.max(np.abs(np.array(step(q[:7], vel[:6])).ravel() - expected)) < 1e-14


def test_spacecraft_costs_match_pinocchio_body_energies():
    """arm_kinetic_energy is the sum of the arm bodies' 1/2 v^T I v (Pinocchio), wheel and
    system energies add up, symbolic and numeric agree (1e-10 J); attitude_deviation is
    4 sin^2(theta/2) of the base rotation angle."""
    robot = load_builtin("panda_spacecraft_wheels")
    rng = np.random.default_rng(0)
    q = pin.randomConfiguration(robot.model, -np.ones(robot.nq), np.ones(robot.nq))
    v = rng.standard_normal(robot.nv)
    series = NodeSeries(robot, q[None], v[None], np.zeros((1, robot.nv)))
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q, v)
    bodies = [0.5 * data.v[j].dot(robot.model.inertias[j] * data.v[j])
              for j in range(robot.model.njoints)]  # fmt: skip
    arm = sum(bodies[2:2 + robot.arm_dof])
    wheels = sum(bodies[2 + robot.arm_dof:])
    for cost, expected in ((ArmKineticEnergy(), arm), (WheelKineticEnergy(), wheels),
                           (KineticEnergy(), sum(bodies))):  # fmt: skip
        assert abs(float(cost.function(robot)(q, v, 0 * v)) - expected) < 1e-10
        assert abs(cost.values(series)[0] - expected) < 1e-10
    theta = np.linalg.norm(pin.log3(robot.base_pose(q).rotation))
    assert abs(AttitudeDeviation().values(series)[0] - 4 * np.sin(theta / 2) ** 2) < 1e-12


@functools.cache
def solved(name: str, **settings):
    p = ikopt.load_problem(SPACE / f"{name}.yaml")
    return FloatingIbgkpPlanner(FloatingIbgkpSettings(intervals=20, **settings)).solve(p)


def check_plan(r, max_attitude=np.inf, final_attitude=np.inf):
    """Tracking to 1e-8 m at every node (Pinocchio fk), momentum zero to 1e-9 relative
    (centroidal momentum), every limit of the problem kept (numeric evaluation, 1e-8) and the
    attitude limits kept (1e-9 rad)."""
    assert r.status is Status.SUCCESS, r.message
    p, traj = r.problem, r.trajectory
    robot = p.robot
    ref = p.task.reference(traj.t).value
    ee = np.array([robot.frame_placement(q).translation for q in traj.q])
    assert np.max(np.linalg.norm(ee - ref, axis=1)) < 1e-8
    h = np.array([world_momentum(robot, q, v) for q, v in zip(traj.q, traj.qd)])
    arm = np.array([world_momentum(robot, q, v * robot.actuated) for q, v in zip(traj.q, traj.qd)])
    assert np.max(np.linalg.norm(h, axis=1)) <= 1e-9 * np.max(np.linalg.norm(arm, axis=1))
    # the base velocity between nodes is the SE(3) step's: pin.difference reproduces it
    for k in range(1, len(traj.t)):
        dv = pin.difference(robot.model, traj.q[k - 1], traj.q[k]) / (traj.t[1] - traj.t[0])
        assert np.max(np.abs(dv - traj.qd[k])) < 1e-8
    assert max(r.evaluation.violations.values(), default=0.0) < 1e-8
    dev = attitude_deviation(robot, traj.q)
    assert np.max(dev) <= max_attitude + 1e-9 and dev[-1] <= final_attitude + 1e-9


@pytest.mark.slow
def test_line_without_wheels_attitude_free():
    """The line without wheels, whole-system kinetic energy, attitude free: tracked, momentum
    zero, limits kept; the base turns in reaction."""
    r = solved("spacecraft_line")
    check_plan(r)
    assert r.details["max_attitude_deviation_rad"] > 1e-4  # the base turns in reaction


@pytest.mark.slow
def test_line_with_wheels_and_attitude_limits():
    """The line with wheels, attitude within 1e-3 rad at every node and 1e-4 rad at the end,
    the wheels' speed and torque limits (the problem's joint_velocity and joint_torque)."""
    r = solved("spacecraft_line_wheels", max_attitude_deviation=1e-3,
               final_attitude_deviation=1e-4)  # fmt: skip
    check_plan(r, 1e-3, 1e-4)


@pytest.mark.slow
def test_circle_without_wheels():
    check_plan(solved("spacecraft_circle"))


@pytest.mark.slow
def test_circle_with_wheels_attitude_limited():
    r = solved("spacecraft_circle_wheels", max_attitude_deviation=1e-3)
    check_plan(r, 1e-3)


def test_a_fixed_base_robot_is_refused():
    p = ikopt.load_problem(PROBLEMS / "panda_line.yaml")
    with pytest.raises(ikopt.ProblemError, match="ibgkp_floating plans a spacecraft"):
        FloatingIbgkpPlanner().solve(p)


@pytest.mark.slow
def test_mujoco_replay_of_the_global_plan():
    """The line's global plan (20 intervals) replayed in MuJoCo at 1 kHz, base free, joints
    servoed along the plan's spline: base attitude within 1e-3 rad of the plan, end effector
    within 1 mm, MuJoCo's momentum below 1e-9 (the base turns by 1.1e-2 rad)."""
    pytest.importorskip("mujoco")
    from ikopt.simulation.floating import replay_floating

    r = solved("spacecraft_line")
    rep = replay_floating(r.problem.robot, r.trajectory.t, r.trajectory.q, timestep=1e-3)
    assert np.max(rep.attitude_error) < 1e-3
    assert np.max(rep.ee_error) < 1e-3
    assert np.max(np.abs(rep.momentum)) < 1e-9
