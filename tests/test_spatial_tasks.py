"""The spatial task spaces (pose, position_axis, planar): symbolic (CasADi) against numeric
(Pinocchio) values, errors, Jacobians and drifts at random states, and the Jacobian and drift
against finite differences of the error and of J qd."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ikopt.model import load_builtin
from ikopt.task import (
    ConstantOrientation,
    Line,
    PlanarTask,
    PoseTask,
    PositionAxisTask,
    PositionTask,
    SlerpOrientation,
    SmoothProfile,
)
from tests.helpers import assert_close, get_robot, random_states

_TOOL = pin.SE3(pin.rpy.rpyToMatrix(np.pi / 4, 0, 0), pin.rpy.rpyToMatrix(np.pi / 4, 0, 0)
                @ np.array([0.0, 0.0, 0.15]))  # fmt: skip


def _ur5_with_torch():
    robot = load_builtin("ur5")
    robot.add_tool_frame("torch_tip", None, _TOOL)
    return robot


def _line(start, dim=3):
    direction = np.zeros(dim)
    direction[1] = 1.0
    return Line(np.asarray(start, dtype=float), direction, SmoothProfile(0.2, 1.0))


def _cases():
    panda = get_robot("panda")
    q0 = np.array([-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    M = panda.frame_placement(q0)
    turn = M.rotation @ pin.exp3(np.array([0.3, -0.2, 1.2]))
    profile = SmoothProfile(0.2, 1.0)
    pose = PoseTask(_line(M.translation), SlerpOrientation(M.rotation, turn, profile))
    ur5 = _ur5_with_torch()
    Mu = ur5.frame_placement(np.full(6, 0.4), "torch_tip")
    axis = PositionAxisTask(
        _line(Mu.translation), SlerpOrientation(Mu.rotation, turn, profile), frame="torch_tip"
    )
    planar = get_robot("planar3r")
    planar_task = PlanarTask(_line([0.3, 0.1], 2), 0.2, 1.0)
    position = PositionTask(_line(M.translation))
    return {"pose": (panda, pose), "position_axis": (ur5, axis), "planar": (planar, planar_task),
            "position": (panda, position)}  # fmt: skip


CASES = _cases()


@pytest.mark.parametrize("name", list(CASES))
def test_symbolic_task_functions_equal_numeric(name):
    robot, task = CASES[name]
    fns = task.functions(robot)
    q, qd, _ = random_states(robot, 6, seed=11)
    ref = task.reference(0.4).value[0]
    for qi, qdi in zip(q, qd):
        assert_close(np.asarray(fns.value(qi)).ravel(), task.value(robot, qi), 1e-12, "value")
        assert_close(np.asarray(fns.error(qi, ref)).ravel(), task.error(robot, qi, ref), 1e-12,
                     "error")  # fmt: skip
        assert_close(np.asarray(fns.jacobian(qi)), task.jacobian(robot, qi), 1e-12, "jacobian")
        assert_close(np.asarray(fns.drift(qi, qdi)).ravel(), task.drift(robot, qi, qdi), 1e-11,
                     "drift")  # fmt: skip


@pytest.mark.parametrize("name", list(CASES))
def test_error_and_jacobian_equal_the_two_calls_bit_for_bit(name):
    """The one-pass error and Jacobian (the predictive guesses' Gauss-Newton steps) are the
    numbers of error() and jacobian() exactly, also right after the robot's data held another
    configuration."""
    robot, task = CASES[name]
    q, _, _ = random_states(robot, 8, seed=5)
    ref = task.reference(0.4).value[0]
    for qi, other in zip(q, q[::-1]):
        robot.frame_placement(other, task.frame)  # leave another configuration in the data
        e, J = task.error_and_jacobian(robot, qi, ref)
        assert np.array_equal(e, task.error(robot, qi, ref))
        assert np.array_equal(J, task.jacobian(robot, qi))


@pytest.mark.parametrize("name", list(CASES))
def test_jacobian_is_the_error_rate_on_the_path(name):
    """d/dt e(q + t qd, value(q)) at t = 0 (the error is zero there) equals J(q) qd."""
    robot, task = CASES[name]
    q, qd, _ = random_states(robot, 4, seed=12)
    h = 1e-6
    for qi, qdi in zip(q, qd):
        x = task.value(robot, qi)
        fd = (task.error(robot, qi + h * qdi, x) - task.error(robot, qi - h * qdi, x)) / (2 * h)
        assert_close(task.jacobian(robot, qi) @ qdi, fd, 1e-7, "J qd vs finite differences")


@pytest.mark.parametrize("name", list(CASES))
def test_drift_is_the_rate_of_the_task_velocity(name):
    """drift(q, qd) = d/dt [J(q + t qd) qd] at t = 0 (central differences)."""
    robot, task = CASES[name]
    q, qd, _ = random_states(robot, 4, seed=13)
    h = 1e-6
    for qi, qdi in zip(q, qd):
        fd = (task.jacobian(robot, qi + h * qdi) - task.jacobian(robot, qi - h * qdi)) @ qdi
        assert_close(task.drift(robot, qi, qdi), fd / (2 * h), 1e-6, "drift vs differences")


@pytest.mark.parametrize("name", list(CASES))
def test_reference_derivatives_match_finite_differences(name):
    """The reference's velocity is the rate of its values in tangent coordinates, and its
    acceleration the rate of its velocity."""
    _, task = CASES[name]
    t = np.linspace(0.1, 0.9, 9)
    h = 1e-5
    ref = task.reference(t)
    lo, hi = task.reference(t - h), task.reference(t + h)
    assert_close(ref.velocity, task.difference(lo.value, hi.value) / (2 * h), 1e-7, "velocity")
    assert_close(ref.acceleration, (hi.velocity - lo.velocity) / (2 * h), 1e-6, "acceleration")


def test_pose_orientation_error_is_pinocchio_angle():
    """|e[3:]| of the pose task equals |log3(R_ref^T R)| by Pinocchio at random states around
    the path (orientation errors up to ~1 rad; near pi the angle itself is ill-conditioned)."""
    robot, task = CASES["pose"]
    rng = np.random.default_rng(14)
    q = np.array([-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]) + rng.normal(scale=0.3, size=(8, 7))
    ref = task.reference(0.6).value[0]
    R_ref = ref[3:].reshape(3, 3)
    for qi in q:
        R = robot.frame_placement(qi).rotation
        angle = np.linalg.norm(pin.log3(R_ref.T @ R))
        parts = task.tracking_errors(task.error(robot, qi, ref))
        assert abs(parts["orientation_rad"] - angle) < 1e-12


def test_symbolic_reference_equals_numeric():
    import casadi as ca

    for name, (_, task) in CASES.items():
        t = ca.SX.sym("t")
        f = ca.Function("ref", [t], list(task.symbolic_reference(t)))
        for ti in (0.0, 0.37, 0.8):
            ref = task.reference(ti)
            out = [np.asarray(v).ravel() for v in f(ti)]
            for got, want in zip(out, (ref.value[0], ref.velocity[0], ref.acceleration[0])):
                assert_close(got, want, 1e-12, f"{name} symbolic reference at t = {ti}")


def test_constant_orientation_is_closed_and_still():
    R = pin.exp3(np.array([0.1, 0.2, 0.3]))
    o = ConstantOrientation(R)
    s = o.sample([0.0, 0.5])
    assert o.closed and np.all(s.omega == 0) and np.allclose(s.R[1], R)


def test_position_axis_ignores_the_spin_about_the_axis():
    """Turning the torch about its own axis changes neither the error nor the value."""
    robot, task = CASES["position_axis"]
    q = np.full(6, 0.4)
    x = task.value(robot, q)
    J = task.jacobian(robot, q)
    M = robot.frame_placement(q, "torch_tip")
    spin = np.concatenate([np.zeros(3), M.rotation @ np.array([0.0, 0.0, 1.0])])
    Jw = robot.frame_jacobian(q, "torch_tip")
    qd = np.linalg.pinv(Jw) @ spin  # a pure spin of the tool frame about its z axis
    assert np.linalg.norm(J @ qd) < 1e-12
    assert np.linalg.norm(task.error(robot, q, x)) < 1e-15


@pytest.mark.parametrize("name", list(CASES))
def test_exact_error_derivative_matches_numeric_differences(name):
    """CasADi's exact d e(q, ref) / dq of the symbolic error equals central differences of the
    numeric (Pinocchio) error, at random states off the path."""
    import casadi as ca

    robot, task = CASES[name]
    fns = task.functions(robot)
    q_sym = ca.SX.sym("q", robot.nq)
    ref = task.reference(0.3).value[0]
    dedq = ca.Function("dedq", [q_sym], [ca.jacobian(fns.error(q_sym, ref), q_sym)])
    rng = np.random.default_rng(15)
    h = 1e-6
    for _ in range(4):
        # near the reference (orientation errors well below pi)
        q = task_start(robot, task) + rng.normal(scale=0.2, size=robot.nq)
        fd = np.column_stack([
            (task.error(robot, q + h * e, ref) - task.error(robot, q - h * e, ref)) / (2 * h)
            for e in np.eye(robot.nq)
        ])  # fmt: skip
        assert_close(np.asarray(dedq(q)), fd, 1e-6, f"{name}: exact error derivative")


def task_start(robot, task):
    """A configuration on the task's start value (projection from the middle of the box)."""
    from ikopt.task import solve_ik

    return solve_ik(robot, task, task.start_value, restarts=8).q
