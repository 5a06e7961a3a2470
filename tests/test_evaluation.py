"""ikopt.evaluation: integrals against independent Pinocchio sums, the backward-difference scheme
against analytic cases, limit violations and the cyclic quadrature."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
import yaml

from ikopt.config import load_problem
from ikopt.errors import IkoptError
from ikopt.evaluation import JointTrajectory, check_uniform, evaluate
from ikopt.transcription import differences

N, T = 50, 1.0  # intervals, [s]
DT = T / N
FRICTION = [0.3, 0.2, 0.1]  # [N m s/rad]
LINE = {"kind": "line", "start": [0.4678, 0.0], "end": [0.0983, 0.1526], "duration": T}
CIRCLE = {
    "kind": "circle",
    "start": [0.4678, 0.0],
    "diameter": 0.1,
    "centre_direction": [-1.0, 0.0],
    "duration": T,
}
LIMITS = {
    "joint_position": {"lower": [-1.0, -2.0, -2.0], "upper": [1.0, 2.0, 2.0]},  # [rad]
    "joint_velocity": 2.0,  # [rad/s]
    "joint_torque": [5.0, 3.0, 1.0],  # [N m]
    "joint_power": 1.0,  # [W]
}


def make_problem(tmp_path: Path, name: str = "p", **overrides):
    """A planar3r problem in a vertical plane (gravity along -y) with viscous friction."""
    doc = {
        "name": name,
        "robot": {"builtin": "planar3r", "gravity": [0.0, -9.81, 0.0], "friction": FRICTION},
        "task": LINE,
        "cost": "kinetic_energy",
        **overrides,
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return load_problem(path)


def grid() -> np.ndarray:
    return np.linspace(0.0, T, N + 1)


def smooth_motion(t: np.ndarray) -> np.ndarray:
    """A non-trivial joint motion (N+1 x 3) [rad]."""
    q0 = np.array([-0.2014, 0.6027588142, -0.6478515673])
    return q0 + np.column_stack([0.3 * t**2, -0.5 * np.sin(2 * t), 0.4 * t**3 - 0.2 * t])


def periodic_motion(t: np.ndarray) -> np.ndarray:
    """A motion with q(T) = q(0) (N+1 x 3) [rad]."""
    q0 = np.array([-0.2014, 0.6027588142, -0.6478515673])
    w = 2 * np.pi / T
    return q0 + np.column_stack([0.2 * np.sin(w * t), -0.3 * np.sin(w * t), 0.1 * np.cos(w * t)])


def independent_sums(robot, traj: JointTrajectory, weights: np.ndarray) -> dict[str, float]:
    """Rectangle sums of the kinetic energy (CRBA) and squared torques (RNEA, +friction)."""
    model, data = robot.model, robot.model.createData()
    E, tau2, tauf2 = [], [], []
    for q, v, a in zip(traj.q, traj.qd, traj.qdd):
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        E.append(0.5 * v @ M @ v)
        tau = pin.rnea(model, data, q, v, a).copy()
        tau2.append(tau @ tau)
        tau_f = tau + np.array(FRICTION) * v
        tauf2.append(tau_f @ tau_f)
    return {
        "kinetic": float(np.dot(weights, E)),
        "torque": float(np.dot(weights, tau2)),
        "torque_friction": float(np.dot(weights, tauf2)),
    }


# -- integrals ---------------------------------------------------------------------------------


def test_kinetic_energy_integral_matches_crba_sum(tmp_path):
    """The kinetic-energy integral is sum_k 0.5 qd_k^T M(q_k) qd_k dt (CRBA) to 1e-12 J s."""
    problem = make_problem(tmp_path)
    traj = JointTrajectory.from_positions(grid(), smooth_motion(grid()))
    ev = evaluate(problem, traj)
    expected = independent_sums(problem.robot, traj, np.full(N + 1, DT))["kinetic"]
    assert ev.kinetic_energy_integral == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert ev.objective == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert expected > 1e-3


def test_integral_of_a_cost_outside_the_problem_is_its_weighted_sum(tmp_path):
    """Evaluation.integral(cost) of a cost the problem does not minimise (squared torque, on a
    kinetic-energy problem) is sum_k |rnea(q_k, qd_k, qdd_k)|^2 dt (1e-12 relative)."""
    from ikopt.costs import SquaredTorque

    problem = make_problem(tmp_path)
    traj = JointTrajectory.from_positions(grid(), smooth_motion(grid()))
    expected = independent_sums(problem.robot, traj, np.full(N + 1, DT))["torque"]
    got = evaluate(problem, traj).integral(SquaredTorque())
    assert got == pytest.approx(expected, rel=1e-12)
    assert expected > 1e-3


def test_torque_integral_matches_rnea_sum(tmp_path):
    """The torque integral is sum_k |rnea(q_k, qd_k, qdd_k)|^2 dt to 1e-12 relative."""
    problem = make_problem(tmp_path, cost="torque")
    traj = JointTrajectory.from_positions(grid(), smooth_motion(grid()))
    ev = evaluate(problem, traj)
    expected = independent_sums(problem.robot, traj, np.full(N + 1, DT))["torque"]
    assert ev.torque_integral == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert ev.objective == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_friction_torque_adds_viscous_term(tmp_path):
    """tau_friction = rnea + friction * qd per node (to 1e-12 N m), and its integral matches."""
    problem = make_problem(tmp_path, cost="torque_friction")
    traj = JointTrajectory.from_positions(grid(), smooth_motion(grid()))
    ev = evaluate(problem, traj)
    model, data = problem.robot.model, problem.robot.model.createData()
    for k in range(N + 1):
        tau = pin.rnea(model, data, traj.q[k], traj.qd[k], traj.qdd[k])
        np.testing.assert_allclose(ev.tau[k], tau, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            ev.tau_friction[k], tau + np.array(FRICTION) * traj.qd[k], rtol=0, atol=1e-12
        )
    expected = independent_sums(problem.robot, traj, np.full(N + 1, DT))["torque_friction"]
    assert ev.torque_friction_integral == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert ev.objective == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert ev.torque_friction_integral != pytest.approx(ev.torque_integral, rel=1e-3)


def test_weighted_objective_sums_terms(tmp_path):
    """Cost 1.0 E + 0.1 friction-torque gives the weighted sum of the integrals (1e-12 rel)."""
    cost = [{"kind": "kinetic_energy", "weight": 1.0}, {"kind": "torque_friction", "weight": 0.1}]
    problem = make_problem(tmp_path, cost=cost)
    traj = JointTrajectory.from_positions(grid(), smooth_motion(grid()))
    ev = evaluate(problem, traj)
    sums = independent_sums(problem.robot, traj, np.full(N + 1, DT))
    expected = sums["kinetic"] + 0.1 * sums["torque_friction"]
    assert ev.objective == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_tracking_error_is_distance_to_reference(tmp_path):
    """tracking_error_k = |fk(q_k) - x_ref(t_k)| with Pinocchio's frame placement (to 1e-12 m)."""
    problem = make_problem(tmp_path)
    t = grid()
    traj = JointTrajectory.from_positions(t, smooth_motion(t))
    ev = evaluate(problem, traj)
    robot = problem.robot
    data = robot.model.createData()
    for k in range(N + 1):
        pin.framesForwardKinematics(robot.model, data, traj.q[k])
        x = data.oMf[robot.model.getFrameId("ee")].translation[:2]
        ref = problem.task.reference(t[k]).value[0]
        assert ev.tracking_error[k] == pytest.approx(np.linalg.norm(x - ref), abs=1e-12)


# -- finite differences ------------------------------------------------------------------------


def test_linear_motion_backward_differences():
    """Linear q = a + b t: qd_0 = 0, qd_k = b; qdd_0 = qdd_1 = b/dt, qdd_k = 0 (k >= 2; 1e-9)."""
    t = grid()
    a, b = np.array([0.1, -0.2, 0.3]), np.array([1.5, -0.7, 0.25])
    traj = JointTrajectory.from_positions(t, a + np.outer(t, b))
    np.testing.assert_allclose(traj.qd[0], 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.qd[1:], np.tile(b, (N, 1)), rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.qdd[:2], np.tile(b / DT, (2, 1)), rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.qdd[2:], 0.0, rtol=0, atol=1e-9)


def test_quadratic_motion_backward_differences():
    """Quadratic q = c t^2: qd_k = c (2k-1) dt, qdd_0 = qdd_1 = c, qdd_k = 2c (k >= 2; 1e-9)."""
    t = grid()
    c = np.array([0.8, -1.2, 0.4])
    traj = JointTrajectory.from_positions(t, np.outer(t**2, c))
    k = np.arange(1, N + 1)[:, None]
    np.testing.assert_allclose(traj.qd[1:], c * (2 * k - 1) * DT, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.qdd[0], c, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.qdd[1], c, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.qdd[2:], np.tile(2 * c, (N - 1, 1)), rtol=0, atol=1e-9)


def test_free_initial_velocity_repeats_first_difference():
    """Without zero initial velocity, qd_0 = qd_1 = (q_1 - q_0)/dt (to 1e-12)."""
    t = grid()
    q = smooth_motion(t)
    traj = JointTrajectory.from_positions(t, q, zero_initial=False)
    np.testing.assert_allclose(traj.qd[0], (q[1] - q[0]) / DT, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.qd[0], traj.qd[1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.qdd[0], 0.0, rtol=0, atol=1e-9)


def test_cyclic_differences_wrap_around():
    """Cyclic: qd_0 = (q_0 - q_{N-1})/dt and qdd_0 = (qd_0 - qd_{N-1})/dt (to 1e-12)."""
    t = grid()
    q = periodic_motion(t)
    traj = JointTrajectory.from_positions(t, q, cyclic=True)
    np.testing.assert_allclose(traj.qd[0], (q[0] - q[N - 1]) / DT, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.qd[0], traj.qd[N], rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.qdd[0], (traj.qd[0] - traj.qd[N - 1]) / DT, rtol=0, atol=1e-12)


def test_differences_agree_on_casadi_input():
    """velocities/accelerations give the same numbers on a CasADi DM as on numpy (to 1e-14)."""
    q = smooth_motion(grid())
    for zero, cyclic in ((True, False), (False, False), (True, True)):
        qd = differences.velocities(q, DT, zero, cyclic)
        qd_ca = differences.velocities(ca.DM(q), DT, zero, cyclic)
        np.testing.assert_allclose(np.array(qd_ca), qd, rtol=0, atol=1e-14)
        qdd_ca = differences.accelerations(ca.DM(qd), DT, cyclic)
        np.testing.assert_allclose(
            np.array(qdd_ca), differences.accelerations(qd, DT, cyclic), rtol=0, atol=1e-14
        )


def test_integer_times_and_positions_give_a_float_trajectory():
    """Integer input (lists of ints) becomes float64 t [s] and q [rad], the type Pinocchio's
    algorithms take (they refuse integer arrays), with the same values; the backward
    differences of q = t (one joint) are 1 rad/s after a rest start (exact)."""
    traj = JointTrajectory.from_positions([0, 1, 2, 3], [[0], [1], [2], [3]])
    assert traj.t.dtype == np.float64 and traj.q.dtype == np.float64
    assert traj.t.tolist() == [0.0, 1.0, 2.0, 3.0] and traj.q[:, 0].tolist() == [0, 1, 2, 3]
    assert traj.qd[:, 0].tolist() == [0.0, 1.0, 1.0, 1.0]


def test_non_uniform_grid_is_refused():
    """A non-uniform time grid raises IkoptError."""
    t = grid()
    t[5] += 1e-4
    with pytest.raises(IkoptError, match="uniform"):
        check_uniform(t)


def test_three_nodes_are_the_fewest_a_grid_may_have():
    """check_uniform: three nodes 0.1 s apart give the step 0.1 s (1e-15); two nodes and a 2-D
    array are refused naming the 3 nodes a trajectory needs."""
    assert check_uniform(np.array([0.0, 0.1, 0.2])) == pytest.approx(0.1, abs=1e-15)
    for bad in (np.array([0.0, 0.1]), np.zeros((3, 1))):
        with pytest.raises(IkoptError, match="at least 3 time nodes"):
            check_uniform(bad)


# -- limit violations --------------------------------------------------------------------------


def test_violations_zero_within_bounds(tmp_path):
    """A slow motion within every bound reports every violation as 0."""
    problem = make_problem(tmp_path, constraints=LIMITS)
    t = grid()
    q = np.outer(t, [0.05, -0.05, 0.05])
    ev = evaluate(problem, JointTrajectory.from_positions(t, q))
    expected_keys = {
        "joint_position", "joint_velocity", "joint_torque", "joint_power", "initial_velocity"
    }  # fmt: skip
    assert set(ev.violations) == expected_keys
    assert all(v == 0.0 for v in ev.violations.values()), ev.violations


def test_violations_report_excess(tmp_path):
    """A motion beyond every bound reports each excess (1e-9).

    Position and velocity excesses are known from the linear motion, torque and power ones are
    recomputed with pinocchio.rnea.
    """
    problem = make_problem(tmp_path, constraints=LIMITS)
    t = grid()
    b = np.array([2.5, -1.0, 0.5])  # [rad/s] joint 1 beyond 2 rad/s, ends at 2.5 rad > 1 rad
    traj = JointTrajectory.from_positions(t, np.outer(t, b))
    ev = evaluate(problem, traj)
    v = ev.violations
    assert v["joint_velocity"] == pytest.approx(2.5 - 2.0, abs=1e-9)
    assert v["joint_position"] == pytest.approx(2.5 - 1.0, abs=1e-9)
    model, data = problem.robot.model, problem.robot.model.createData()
    tau = np.array([pin.rnea(model, data, *s) for s in zip(traj.q, traj.qd, traj.qdd)])
    torque_excess = np.max(np.abs(tau) - np.array(LIMITS["joint_torque"]))
    power_excess = np.max(np.abs(tau * traj.qd) - LIMITS["joint_power"])
    assert torque_excess > 0 and power_excess > 0
    assert v["joint_torque"] == pytest.approx(torque_excess, abs=1e-9)
    assert v["joint_power"] == pytest.approx(power_excess, abs=1e-9)
    assert ev.summary()["max_limit_violation"] == pytest.approx(max(v.values()), abs=0)


def test_initial_velocity_violation(tmp_path):
    """With zero initial velocity required, a trajectory starting in motion reports |qd_0|."""
    problem = make_problem(tmp_path)
    t = grid()
    traj = JointTrajectory.from_positions(t, np.outer(t, [0.3, -0.6, 0.1]), zero_initial=False)
    assert evaluate(problem, traj).violations["initial_velocity"] == pytest.approx(0.6, abs=1e-9)


def test_fixed_initial_configuration_violation(tmp_path):
    """A fixed-start problem reports max |q(0) - q0| (to 1e-12 rad)."""
    q0 = [-0.2014, 0.6027588142, -0.6478515673]
    problem = make_problem(tmp_path, initial={"kind": "fixed", "configuration": q0})
    t = grid()
    q = smooth_motion(t) + np.array([0.0, 0.01, -0.02])
    ev = evaluate(problem, JointTrajectory.from_positions(t, q))
    assert ev.violations["initial_configuration"] == pytest.approx(0.02, abs=1e-12)


# -- cyclic quadrature -------------------------------------------------------------------------


def test_cyclic_integral_drops_last_node(tmp_path):
    """Cyclic problems give the last node weight 0: integrals match such sums (1e-12 rel)."""
    problem = make_problem(tmp_path, task=CIRCLE, initial={"kind": "cyclic"}, cost="torque")
    t = grid()
    traj = JointTrajectory.from_positions(t, periodic_motion(t), cyclic=True)
    ev = evaluate(problem, traj)
    weights = np.full(N + 1, DT)
    weights[-1] = 0.0
    np.testing.assert_allclose(ev.weights, weights, rtol=0, atol=0)
    sums = independent_sums(problem.robot, traj, weights)
    assert ev.kinetic_energy_integral == pytest.approx(sums["kinetic"], rel=1e-12, abs=1e-12)
    assert ev.torque_integral == pytest.approx(sums["torque"], rel=1e-12, abs=1e-12)
    assert ev.objective == pytest.approx(sums["torque"], rel=1e-12, abs=1e-12)
    full = independent_sums(problem.robot, traj, np.full(N + 1, DT))["kinetic"]
    assert abs(full - sums["kinetic"]) > 1e-6  # the last node does carry energy


def test_cyclic_violations(tmp_path):
    """A cyclic problem reports the seam gap |q_N - q_0| and no initial-velocity entry."""
    problem = make_problem(tmp_path, task=CIRCLE, initial={"kind": "cyclic"})
    t = grid()
    q = periodic_motion(t)
    ev = evaluate(problem, JointTrajectory.from_positions(t, q, cyclic=True))
    assert ev.violations["cyclic_position"] == pytest.approx(0.0, abs=1e-12)
    assert "initial_velocity" not in ev.violations
    q[-1] += np.array([0.0, 0.03, 0.0])
    ev = evaluate(problem, JointTrajectory.from_positions(t, q, cyclic=True))
    assert ev.violations["cyclic_position"] == pytest.approx(0.03, abs=1e-12)


def synthetic_evaluation():
    """An Evaluation of three nodes with hand-picked series (weights 0.5, 1, 0.5 [s]), whose
    summary is worked out by hand in the test below."""
    from ikopt.evaluation import Evaluation

    t = np.array([0.0, 0.1, 0.2])
    qd = np.array([[0.0, 0.0], [1.0, -7.0], [2.0, 0.0]])
    traj = JointTrajectory(t, np.zeros((3, 2)), qd, np.zeros((3, 2)))
    tau = np.array([[1.0, -2.0], [0.0, 3.0], [-1.0, 0.0]])
    return Evaluation(
        trajectory=traj, x=np.zeros((3, 2)), x_ref=np.zeros((3, 2)), error=np.zeros((3, 2)),
        tracking_error=np.array([3.0, 5.0, 1.0]),
        tracking_errors={"position_m": np.array([3.0, 4.0, 0.0]),
                         "orientation_rad": np.array([0.1, 0.2, 0.05])},
        kinetic_energy=np.array([0.0, 2.0, 4.0]), tau=tau, tau_friction=2.0 * tau,
        power=np.array([[0.0, 0.0], [0.0, -21.0], [-2.0, 0.0]]),
        weights=np.array([0.5, 1.0, 0.5]), objective=2.5, cost_integrals={"kinetic_energy": 4.0},
        violations={"joint_velocity": 0.0, "joint_torque": 0.3}, clearance={"margin_m": 0.01},
    )  # fmt: skip


def test_summary_reports_every_metric_under_its_key():
    """Evaluation.summary of the synthetic evaluation, by hand: integrals w @ series (KE 4 J s,
    sum tau^2 12 N^2 m^2 s, with friction 4x: 48), max/RMS of the position error (4 m,
    sqrt(25/3) m), the worst tracking norm (5) and orientation error (0.2 rad), the peaks
    (KE 4 J, |tau| 3 N m, |qd| 7 rad/s, |P| 21 W), the violations and the worst (0.3), the
    clearance as given."""
    out = synthetic_evaluation().summary()
    rms = out.pop("rms_tracking_error_m")
    assert rms == pytest.approx(np.sqrt(25.0 / 3.0), rel=1e-12)
    assert out == {
        "objective": 2.5, "kinetic_energy_integral_Js": 4.0, "torque_integral_N2m2s": 12.0,
        "torque_friction_integral_N2m2s": 48.0, "cost_integrals": {"kinetic_energy": 4.0},
        "max_tracking_error_m": 4.0, "max_tracking_norm": 5.0,
        "max_tracking_error_orientation_rad": 0.2, "max_kinetic_energy_J": 4.0,
        "max_abs_torque_Nm": 3.0, "max_abs_joint_velocity_rad_s": 7.0, "max_abs_power_W": 21.0,
        "limit_violations": {"joint_velocity": 0.0, "joint_torque": 0.3},
        "max_limit_violation": 0.3, "clearance": {"margin_m": 0.01},
    }  # fmt: skip


def test_summary_of_a_problem_without_limits_reports_no_violation():
    """No limit and no boundary condition checked (an empty violations dict): the worst
    violation reported is 0.0, not an error or None."""
    import dataclasses

    out = dataclasses.replace(synthetic_evaluation(), violations={}).summary()
    assert out["limit_violations"] == {}
    assert out["max_limit_violation"] == 0.0


def test_summary_carries_the_continuity_and_the_timing_under_their_keys():
    """With a continuity check and a free timing, the summary holds continuity.summary() under
    "continuity" and the timing dict as given under "timing"."""
    import dataclasses

    c = continuity_of(0.5, 1e-4)
    timing = {"kind": "free", "duration_s": 0.2}
    out = dataclasses.replace(synthetic_evaluation(), continuity=c, timing=timing).summary()
    assert out["continuity"] == c.summary()
    assert out["timing"] == timing


def test_cumulative_is_the_running_weighted_sum():
    """cumulative([2, 2, 2]) with weights (0.5, 1, 0.5) [s] is (1, 3, 4)."""
    got = synthetic_evaluation().cumulative(np.array([2.0, 2.0, 2.0]))
    assert got.tolist() == [1.0, 3.0, 4.0]


def continuity_of(step_ratio: float, between_error: float):
    from ikopt.evaluation import Continuity

    return Continuity(max_step=np.array([0.1, 0.5]), step_limit=np.array([1.0, 0.2]),
                      step_ratio=step_ratio, step_time=0.3, step_joint=1,
                      between_error=between_error, between_time=0.25)  # fmt: skip


def test_continuity_summary_by_hand():
    """Steps (0.1, 0.5) rad against limits (1.0 rad, none): the largest step 0.5, both steps,
    the limits with None for the unlimited joint, the ratio and where the tracking between the
    nodes is worst, each under its key."""
    from ikopt.evaluation import Continuity

    c = Continuity(max_step=np.array([0.1, 0.5]), step_limit=np.array([1.0, np.inf]),
                   step_ratio=0.1, step_time=0.3, step_joint=0, between_error=2e-4,
                   between_time=0.25)  # fmt: skip
    assert c.summary() == {
        "max_joint_step_rad": 0.5, "max_joint_step_per_joint_rad": [0.1, 0.5],
        "step_limit_per_joint_rad": [1.0, None], "step_ratio": 0.1,
        "max_between_nodes_tracking": 2e-4, "max_between_nodes_tracking_at_s": 0.25,
    }  # fmt: skip


def test_continuity_message_names_the_joint_its_step_and_the_ratio():
    """A step 2.5 times the bound: the line names joint 2 (1-based), 0.5 rad, t = 0.3 s, 2.5."""
    c = continuity_of(2.5, 0.0)
    assert not c.ok()
    assert c.message() == ("discontinuous: joint 2 steps 0.5 rad between two nodes (at t = "
                           "0.3 s), 2.5 times what its velocity bound allows")  # fmt: skip


def test_continuity_message_names_the_departure_between_the_nodes():
    """Steps within their bounds, the spline 0.02 off the task between the nodes (tolerance
    1e-3): leaves the path, and the line gives the departure, its time, the tolerance and the
    largest step."""
    c = continuity_of(1.0, 0.02)
    assert c.leaves_path() and not c.leaves_path(0.05) and not c.ok()
    assert c.message() == ("discontinuous: between the nodes the motion leaves the task by "
                           "0.02 (m or rad) at t = 0.25 s (tolerance 0.001; largest joint step "
                           "0.5 rad)")  # fmt: skip


def test_continuity_message_is_empty_for_a_continuous_motion():
    """Step ratio at the bound's slack edge (1 + 1e-6) and the spline within tolerance."""
    c = continuity_of(1.0 + 1e-6, 1e-3)
    assert c.ok() and not c.leaves_path() and c.message() == ""


def test_continuity_message_reports_a_step_just_beyond_its_bound():
    """A step 1.5 times its bound (beyond the slack 1e-6, below twice the bound) is reported:
    the message's threshold is ok()'s."""
    c = continuity_of(1.5, 0.0)
    assert not c.ok()
    assert c.message().startswith("discontinuous: joint 2 steps 0.5 rad")


# -- the path parameter between the nodes (free timing) ------------------------------------------


def path_spline(tmp_path, s, **initial):
    from ikopt.evaluation import path_parameter_spline

    task = CIRCLE if initial.get("kind") == "cyclic" else LINE
    problem = make_problem(tmp_path, task=task, initial=initial)
    return path_parameter_spline(problem, np.linspace(0.0, 0.4, len(s)), s)


@pytest.mark.parametrize("initial", ({"kind": "free", "zero_velocity": False}, {"kind": "cyclic"}),
                         ids=("moving-start", "cyclic"))  # fmt: skip
def test_path_parameter_spline_of_a_uniform_motion_is_that_line(tmp_path, initial):
    """s_k = 2 t_k [m] on t = 0, 0.1, .., 0.4 s without a rest start (a moving start, or a
    cyclic problem: no rest even with zero_velocity): PCHIP's slopes are 2 at every node, so
    s(t) = 2 t and ds/dt = 2 between them too (1e-12)."""
    fit = path_spline(tmp_path, 2.0 * np.linspace(0.0, 0.4, 5), **initial)
    ts = np.linspace(0.0, 0.4, 41)
    np.testing.assert_allclose(fit(ts), 2.0 * ts, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fit(ts, 1), 2.0, rtol=0, atol=1e-12)


def test_path_parameter_spline_starts_at_rest_when_the_problem_does(tmp_path):
    """The same nodes s_k = 2 t_k, h = 0.1 s, on a problem starting at rest: slope 0 at t = 0,
    so the first interval is the cubic Hermite s = (4/h) t^2 - (2/h^2) t^3 (values 0, 2h,
    slopes 0, 2): s(h/2) = 0.75 h, ds/dt(h/2) = 2.5 (1e-12); the other intervals stay s = 2 t."""
    h = 0.1
    fit = path_spline(tmp_path, 2.0 * np.linspace(0.0, 0.4, 5), kind="free", zero_velocity=True)
    assert fit(0.0, 1) == pytest.approx(0.0, abs=1e-12)
    assert fit(h / 2) == pytest.approx(0.75 * h, abs=1e-12)
    assert fit(h / 2, 1) == pytest.approx(2.5, abs=1e-12)
    ts = np.linspace(0.1, 0.4, 31)
    np.testing.assert_allclose(fit(ts), 2.0 * ts, rtol=0, atol=1e-12)
