"""The batched local engine (run_batch): tracking on planar3r and panda, batch = one by one,
stop rules (singularity, workspace, solver), and the logged series and integrals against
independent recomputation from the logged nodes with Pinocchio."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq

from ikopt.errors import ModelError
from ikopt.local import (
    LMKE,
    LSE,
    LSV,
    SINGULARITY_RULES,
    WORKSPACE_RULES,
    EngineSettings,
    RuleKind,
    StopRule,
    run_batch,
)
from ikopt.model import load_builtin, load_urdf
from ikopt.model.builtin import EXAMPLE_ARMS, example_robot_data_path
from ikopt.model.robot import TaskSpace
from ikopt.task import Circle, ConstantSpeedProfile, Line, PositionTask, SmoothProfile

METHODS = {"lsv": LSV, "lmke": LMKE, "lse": LSE}

# planar3r: configuration 4 of Table 6-1 on the start point x0; reach = sum of link lengths.
Q4 = np.array([-0.2014, 0.6027588142, -0.6478515673])
X0 = np.array([0.4678, 0.0])
REACH = 0.176 + 0.176 + 0.1375  # [m]
VALIDATION_END = np.array([0.0983, 0.1526])
# panda: the problems/panda_line.yaml start configuration.
QP = np.array([-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])


@functools.cache
def robot(name: str):
    """planar3r, panda, or panda_no_gravity (the same URDF with zero gravity), built once."""
    if name == "panda_no_gravity":
        arm = EXAMPLE_ARMS["panda"]
        return load_urdf(
            example_robot_data_path(arm.urdf), arm.ee_frame, TaskSpace.XYZ,
            locked=arm.locked, gravity=(0.0, 0.0, 0.0), name="panda_no_gravity",
        )  # fmt: skip
    return load_builtin(name)


def planar(trajectory) -> PositionTask:
    """A planar (x, y) end-effector position task."""
    return PositionTask(trajectory, axes=(0, 1))


def planar_line() -> PositionTask:
    """The validation line x0 -> (0.0983, 0.1526), 0.40 m in 1 s, smooth profile."""
    d = VALIDATION_END - X0
    L = float(np.linalg.norm(d))
    return planar(Line(start=X0, direction=d / L, profile=SmoothProfile(length=L, duration=1.0)))


def planar_circle() -> PositionTask:
    """Circle of diameter 0.1 m through x0, centre x0 + (-0.05, 0), 1 s, smooth profile."""
    return planar(
        Circle(
            start=X0, centre=X0 + np.array([-0.05, 0.0]), profile=SmoothProfile(np.pi * 0.1, 1.0)
        )
    )


def panda_tasks(r) -> dict:
    """0.3 m line along +y and a horizontal circle of diameter 0.1 m from the end-effector
    position at QP (Pinocchio), 1 s each."""
    start = r.frame_placement(QP).translation.copy()
    return {
        "line": PositionTask(Line(start, np.array([0.0, 1.0, 0.0]), SmoothProfile(0.3, 1.0))),
        "circle": PositionTask(Circle(
            start, start + np.array([-0.05, 0.0, 0.0]), SmoothProfile(np.pi * 0.1, 1.0),
            normal=np.array([0.0, 0.0, 1.0]),
        )),
    }  # fmt: skip


def outward_line(length: float = 0.1, duration: float = 1.0) -> PositionTask:
    """Smooth line from x0 along +x (direction 0 rad): leaves the workspace at radius REACH."""
    return planar(Line(X0, np.array([1.0, 0.0]), SmoothProfile(length, duration)))


def independent_tracking_error(r, run, task, b: int = 0) -> np.ndarray:
    """|x(q) - x_ref(t)| [m] at the completed nodes, from Pinocchio's frame placement and the
    task's reference."""
    k = int(run.nodes[b])
    rows = list(task.axes)
    x = np.array([r.frame_placement(q).translation[rows] for q in run.q[b, :k]])
    return np.linalg.norm(x - task.reference(run.t[:k]).value, axis=1)


def crossing_time(task: PositionTask) -> float:
    """When the reference crosses the reach circle |x| = REACH [s] (brentq on the profile)."""
    return brentq(lambda t: np.linalg.norm(task.reference(t).value[0]) - REACH, 0.0, task.duration)


# -- tracking ----------------------------------------------------------------------------------
@pytest.mark.parametrize("task_name", ["line", "circle"])
@pytest.mark.parametrize("method", list(METHODS))
def test_planar3r_tracks_with_feedback(method, task_name):
    """On planar3r from configuration 4, each method tracks the validation line and the circle
    with feedback K = 50 1/s at dt = 1 ms: max |fk(q) - x_ref| below 1e-3 m."""
    task = planar_line() if task_name == "line" else planar_circle()
    r = robot("planar3r")
    run = run_batch(r, METHODS[method](), [task], Q4[None], EngineSettings(feedback_gain=50.0))
    assert run.fired == [None]
    assert run.nodes[0] == 1001
    assert independent_tracking_error(r, run, task).max() < 1e-3


@pytest.mark.parametrize("task_name", ["line", "circle"])
@pytest.mark.parametrize("method", ["lsv", "lmke"])
def test_panda_tracks_with_feedback(method, task_name):
    """On panda, LSV and LMKE track the 0.3 m line and the horizontal circle with K = 50 1/s at
    dt = 2 ms: max |fk(q) - x_ref| below 1e-3 m, no rule fired."""
    r = robot("panda")
    task = panda_tasks(r)[task_name]
    settings = EngineSettings(dt=0.002, feedback_gain=50.0)
    run = run_batch(r, METHODS[method](), [task], QP[None], settings)
    assert run.fired == [None]
    assert independent_tracking_error(r, run, task).max() < 1e-3


@pytest.mark.parametrize("task_name", ["line", "circle"])
def test_panda_lse_tracks_without_gravity_and_rules(task_name):
    """LSE tracks the panda line and circle within 1e-3 m (K = 100 1/s, dt = 2 ms) on the
    gravity-free panda with no stop rules: joint 7 does not move the TCP, so torque
    minimisation spins it (above the 100 W rule on the line; under gravity it diverges)."""
    r = robot("panda_no_gravity")
    task = panda_tasks(r)[task_name]
    settings = EngineSettings(dt=0.002, feedback_gain=100.0, rules=())
    run = run_batch(r, LSE(), [task], QP[None], settings)
    assert run.fired == [None]
    assert independent_tracking_error(r, run, task).max() < 1e-3


def test_tracking_error_series_is_fk_distance():
    """series['tracking_error'] equals |fk(q) - x_ref(t)| recomputed with Pinocchio (1e-12)."""
    r, task = robot("planar3r"), planar_circle()
    run = run_batch(r, LSV(), [task], Q4[None], EngineSettings(dt=0.002))
    np.testing.assert_allclose(
        run.series["tracking_error"][0], independent_tracking_error(r, run, task), atol=1e-12
    )


def test_open_loop_lsv_drifts_at_first_order():
    """Open-loop LSV (K = 0) on the validation line drifts about 1e-3 m at dt = 1 ms and half of
    that at dt = 0.5 ms (Euler is first order: ratio within [0.4, 0.6])."""
    r, task = robot("planar3r"), planar_line()
    errs = []
    for dt in (0.001, 0.0005):
        run = run_batch(r, LSV(), [task], Q4[None], EngineSettings(dt=dt, indices=False))
        errs.append(independent_tracking_error(r, run, task).max())
    assert 1e-4 < errs[0] < 2e-3
    assert 0.4 < errs[1] / errs[0] < 0.6


# -- batch = one by one --------------------------------------------------------------------------
def four_lines():
    """Constant-speed (0.1 m/s) lines from x0 in 4 directions for 0.4 s; +x leaves the workspace."""
    return [
        planar(Line(X0, np.array([np.cos(a), np.sin(a)]), ConstantSpeedProfile(0.1, 0.4)))
        for a in (0.0, np.pi / 2, np.pi, 1.25 * np.pi)
    ]


@pytest.mark.parametrize("method", list(METHODS))
def test_batch_equals_one_by_one(method):
    """Four lines run in one batch give the same q, qd, tau, series and integrals (1e-12
    absolute, NaN positions equal), rules and node counts as each run alone, including an
    element stopped by the joint-speed rule; qdd, a difference quotient of qd, to 1e-12 / dt."""
    r, tasks = robot("planar3r"), four_lines()
    settings = EngineSettings(feedback_gain=20.0, rules=SINGULARITY_RULES + WORKSPACE_RULES)
    batch = run_batch(r, METHODS[method](), tasks, np.tile(Q4, (4, 1)), settings)
    assert batch.fired[0][0] is RuleKind.JOINT_SPEED and batch.fired[1] is None  # mixed outcomes
    for b, task in enumerate(tasks):
        alone = run_batch(r, METHODS[method](), [task], Q4[None], settings)
        for name, atol in (("q", 1e-12), ("qd", 1e-12), ("tau", 1e-12), ("qdd", 1e-12 / 0.001)):
            np.testing.assert_allclose(
                getattr(batch, name)[b], getattr(alone, name)[0], rtol=0, atol=atol,
                equal_nan=True, err_msg=f"{name}[{b}]",
            )  # fmt: skip
        for name, values in batch.series.items():
            np.testing.assert_allclose(
                values[b], alone.series[name][0], rtol=0, atol=1e-12, equal_nan=True,
                err_msg=f"series {name}[{b}]",
            )  # fmt: skip
        for name, values in batch.integrals.items():
            np.testing.assert_allclose(
                values[b], alone.integrals[name][0], rtol=0, atol=1e-12, err_msg=name
            )
        assert batch.fired[b] == alone.fired[0]
        assert batch.nodes[b] == alone.nodes[0]
        assert batch.singular[b] == alone.singular[0]


# -- stop rules ----------------------------------------------------------------------------------
@pytest.mark.parametrize("method", list(METHODS))
def test_power_rule_fires_at_full_extension(method):
    """Open loop on the outward smooth 0.1 m line, the 100 W power rule fires (singular) within
    5 ms of the reference crossing the reach circle |x| = 0.4895 m (about t = 0.353 s)."""
    r, task = robot("planar3r"), outward_line()
    run = run_batch(r, METHODS[method](), [task], Q4[None], EngineSettings(rules=SINGULARITY_RULES))
    assert bool(run.singular[0]) is True
    kind, t_fired = run.fired[0]
    assert kind is RuleKind.POWER
    assert abs(t_fired - crossing_time(task)) <= 0.005


def test_singular_trajectory_ends_at_the_firing_node():
    """A trajectory whose rule fired completes nodes = t_fired / dt nodes: finite logs before,
    NaN after, and integrals['time'] = nodes dt (1e-12)."""
    r = robot("planar3r")
    run = run_batch(r, LSV(), [outward_line()], Q4[None], EngineSettings())
    k = int(run.nodes[0])
    assert k == round(run.fired[0][1] / run.dt)
    assert np.isfinite(run.q[0, :k]).all() and np.isnan(run.q[0, k:]).all()
    assert np.isfinite(run.series["kinetic_energy"][0, :k]).all()
    assert np.isnan(run.series["kinetic_energy"][0, k:]).all()
    np.testing.assert_allclose(run.integrals["time"][0], k * run.dt, rtol=0, atol=1e-12)


def test_joint_speed_rule_ends_trajectory():
    """The workspace rule 'joint speed > 2 rad/s' ends the outward line, not singular, at the
    first node whose logged speed exceeds 2 rad/s in an unstopped run; the nodes before match."""
    r, task = robot("planar3r"), outward_line()
    free = run_batch(r, LSV(), [task], Q4[None], EngineSettings(rules=SINGULARITY_RULES))
    first = int(np.argmax(np.max(np.abs(free.qd[0]), axis=1) > 2.0))
    run = run_batch(r, LSV(), [task], Q4[None], EngineSettings(rules=WORKSPACE_RULES))
    assert run.fired[0] == (RuleKind.JOINT_SPEED, pytest.approx(free.t[first], abs=1e-12))
    assert bool(run.singular[0]) is False
    assert run.nodes[0] == first
    np.testing.assert_allclose(run.q[0, :first], free.q[0, :first], rtol=0, atol=1e-12)


def test_tracking_error_rule_ends_trajectory():
    """A 'tracking error > 5 mm' rule ends damped LSV on the outward line at the first node whose
    recomputed |fk(q) - x_ref| exceeds 5 mm in a run without rules; singular stays False."""
    r, task = robot("planar3r"), outward_line()
    method = LSV(damping=0.02)
    free = run_batch(r, method, [task], Q4[None], EngineSettings(rules=()))
    err = independent_tracking_error(r, free, task)
    first = int(np.argmax(err > 0.005))
    assert first > 0
    rules = (StopRule(RuleKind.TRACKING_ERROR, 0.005, singular=False),)
    run = run_batch(r, method, [task], Q4[None], EngineSettings(rules=rules))
    assert run.fired[0] == (RuleKind.TRACKING_ERROR, pytest.approx(free.t[first], abs=1e-12))
    assert bool(run.singular[0]) is False
    assert run.nodes[0] == first


def test_non_stopping_rule_flags_but_continues():
    """A rule with stop=False classifies the run singular at its first firing yet all nodes run."""
    r, task = robot("planar3r"), planar_line()
    rules = (StopRule(RuleKind.JOINT_SPEED, 0.5, stop=False),)
    run = run_batch(r, LSV(), [task], Q4[None], EngineSettings(rules=rules))
    first = int(np.argmax(np.max(np.abs(run.qd[0]), axis=1) > 0.5))
    assert first > 0
    assert run.fired[0] == (RuleKind.JOINT_SPEED, pytest.approx(run.t[first], abs=1e-12))
    assert bool(run.singular[0]) is True
    assert run.nodes[0] == 1001


def test_regular_trajectory_fires_nothing():
    """The validation line with the singularity rules fires no rule and completes all nodes."""
    r = robot("planar3r")
    run = run_batch(r, LSV(), [planar_line()], Q4[None], EngineSettings(rules=SINGULARITY_RULES))
    assert run.fired == [None]
    assert bool(run.singular[0]) is False
    assert run.nodes[0] == 1001
    assert np.isfinite(run.q[0]).all()


def test_start_at_singularity_fires_solver_rule():
    """Starting at the stretched configuration (J J^T singular) the exact LSV fires the SOLVER
    rule at t = 0 with no completed node, while a regular batch element is unaffected (1e-12)."""
    r = robot("planar3r")
    stretched = planar(
        Line(np.array([REACH, 0.0]), np.array([-1.0, 0.0]), SmoothProfile(0.05, 0.2))
    )
    regular = planar(Line(X0, np.array([-1.0, 0.0]), SmoothProfile(0.05, 0.2)))
    q0 = np.array([np.zeros(3), Q4])
    run = run_batch(r, LSV(), [stretched, regular], q0, EngineSettings())
    assert run.fired[0] == (RuleKind.SOLVER, 0.0)
    assert bool(run.singular[0]) is True and run.nodes[0] == 0
    alone = run_batch(r, LSV(), [regular], Q4[None], EngineSettings())
    np.testing.assert_allclose(run.q[1], alone.q[0], rtol=0, atol=1e-12)
    assert run.fired[1] is None


def test_floating_base_refused():
    """run_batch refuses a floating-base robot with a ModelError."""
    r = load_builtin("planar3r_floating")
    q0 = np.array([[0.0, 0.0, 0.0, -0.2014, 0.6015, -0.6484, 0.0]])
    start = r.frame_placement(q0[0]).translation[:2].copy()
    task = planar(Line(start, np.array([-1.0, 0.0]), SmoothProfile(0.1, 1.0)))
    with pytest.raises(ModelError, match="actuated"):
        run_batch(r, LSV(), [task], q0)


def test_task_count_must_match_configurations():
    """run_batch refuses a different number of tasks and initial configurations (ValueError)."""
    with pytest.raises(ValueError, match="2 tasks for 1"):
        run_batch(robot("planar3r"), LSV(), [planar_line(), planar_line()], Q4[None])


# -- logged quantities against independent recomputation ---------------------------------------
def _run(method: str, name: str = "planar3r", **kw):
    r = robot(name)
    if name == "planar3r":
        task, q0, dt = planar_line(), Q4, 0.001
    else:
        task, q0, dt = panda_tasks(r)["line"], QP, 0.002
    settings = EngineSettings(dt=dt, feedback_gain=10.0, **kw)
    return r, run_batch(r, METHODS[method](), [task], q0[None], settings)


CASES = [("lsv", "planar3r"), ("lmke", "planar3r"), ("lse", "planar3r"), ("lmke", "panda")]


@pytest.mark.parametrize(("method", "name"), CASES)
def test_kinetic_energy_integral_is_node_sum(method, name):
    """integrals['kinetic_energy_integral'] = sum over nodes of 0.5 qd^T M(q) qd dt, with M from
    robot.mass_matrix (1e-12 relative)."""
    r, run = _run(method, name)
    E = [0.5 * qd @ r.mass_matrix(q) @ qd for q, qd in zip(run.q[0], run.qd[0])]
    expected = np.sum(E) * run.dt
    np.testing.assert_allclose(run.integrals["kinetic_energy_integral"][0], expected, rtol=1e-12)
    np.testing.assert_allclose(run.series["kinetic_energy"][0], E, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(("method", "name"), CASES)
def test_torque_integral_is_rnea_sum(method, name):
    """integrals['torque_integral'] = sum of ||rnea(q, qd, qdd)||^2 dt with pinocchio.rnea and qdd
    the backward differences of the logged qd (qdd_0 = qdd_1) (1e-9 relative)."""
    r, run = _run(method, name)
    q, qd = run.q[0], run.qd[0]
    qdd = np.diff(qd, axis=0) / run.dt
    qdd = np.vstack([qdd[:1], qdd])
    data = r.model.createData()
    tau = np.array([pin.rnea(r.model, data, *x) for x in zip(q, qd, qdd)])
    expected = np.sum(tau**2) * run.dt
    np.testing.assert_allclose(run.integrals["torque_integral"][0], expected, rtol=1e-9)


def test_friction_adds_viscous_torque():
    """With friction on, logged torques are rnea(q, qd, qdd) + friction * qd (panda, 1e-9 N m)."""
    r, run = _run("lmke", "panda", friction=True)
    assert np.any(r.friction > 0)
    data = r.model.createData()
    expected = np.array(
        [
            pin.rnea(r.model, data, *x) + r.friction * x[1]
            for x in zip(run.q[0], run.qd[0], run.qdd[0])
        ]
    )
    np.testing.assert_allclose(run.tau[0], expected, rtol=0, atol=1e-9)


@pytest.mark.parametrize("method", list(METHODS))
def test_velocities_are_backward_differences(method):
    """Logged qd_k = (q_k - q_{k-1}) / dt and qdd_k = (qd_k - qd_{k-1}) / dt for k >= 1, with
    qdd_0 = qdd_1 (1e-12 on qd, 1e-9 on qdd)."""
    _, run = _run(method)
    q, qd, qdd = run.q[0], run.qd[0], run.qdd[0]
    np.testing.assert_allclose(qd[1:], np.diff(q, axis=0) / run.dt, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qdd[1:], np.diff(qd, axis=0) / run.dt, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(qdd[0], qdd[1])


def test_velocity_level_starts_at_task_velocity():
    """A velocity-level run starts with J(q0) qd_0 = xd_ref(0) (constant-speed line, 1e-12)."""
    r = robot("planar3r")
    task = planar(Line(X0, np.array([-1.0, 0.0]), ConstantSpeedProfile(0.1, 0.1)))
    run = run_batch(r, LMKE(), [task], Q4[None], EngineSettings())
    J = r.frame_jacobian(Q4)[:2]
    np.testing.assert_allclose(J @ run.qd[0, 0], [-0.1, 0.0], rtol=0, atol=1e-12)


def test_total_energy_is_sum_of_energy_changes():
    """integrals['total_energy'] = sum_k |E_k - E_{k-1}| of the logged kinetic energy (1e-12)."""
    _, run = _run("lse")
    E = run.series["kinetic_energy"][0]
    np.testing.assert_allclose(
        run.integrals["total_energy"][0], np.sum(np.abs(np.diff(E))), rtol=1e-12
    )


def test_manipulability_series_matches_pinocchio_jacobian():
    """series['manipulability'] at node k is sqrt(det(J J^T)) of the (x, y) rows of Pinocchio's
    frame Jacobian robot.frame_jacobian(q_k) (1e-10)."""
    r, run = _run("lsv")
    Js = [r.frame_jacobian(q)[:2] for q in run.q[0]]
    w = [np.sqrt(np.linalg.det(J @ J.T)) for J in Js]
    np.testing.assert_allclose(run.series["manipulability"][0], w, rtol=1e-10)


def test_log_every_subsamples_without_changing_integrals():
    """log_every = 10 logs every 10th node of the full log and leaves the integrals (1e-12)."""
    _, full = _run("lmke")
    _, sparse = _run("lmke", log_every=10)
    np.testing.assert_allclose(sparse.t, full.t[::10], rtol=0, atol=1e-15)
    np.testing.assert_allclose(sparse.q, full.q[:, ::10], rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        sparse.series["torque_norm2"], full.series["torque_norm2"][:, ::10], rtol=1e-12
    )
    for name, values in full.integrals.items():
        np.testing.assert_allclose(sparse.integrals[name], values, rtol=1e-12, err_msg=name)


def test_indices_off_omits_index_series():
    """indices=False logs only the base series and the running total energy."""
    _, run = _run("lsv", indices=False)
    assert set(run.series) == {"kinetic_energy", "power_total", "tracking_error", "torque_norm2",
                               "total_energy"}  # fmt: skip


def test_secondary_task_moves_joints_not_end_effector():
    """An LSV secondary joint velocity (0, 0, 1) rad/s changes the joint path by more than
    0.1 rad yet tracking stays within 1e-3 m (K = 50 1/s)."""
    r, task = robot("planar3r"), planar_line()
    settings = EngineSettings(feedback_gain=50.0)

    def secondary(k, t, q, qd, terms):
        return np.tile([0.0, 0.0, 1.0], (q.shape[0], 1))

    plain = run_batch(r, LSV(), [task], Q4[None], settings)
    moved = run_batch(r, LSV(), [task], Q4[None], settings, secondary=secondary)
    assert np.max(np.abs(moved.q[0] - plain.q[0])) > 0.1
    assert independent_tracking_error(r, moved, task).max() < 1e-3


def _weighted_batch(count: int = 6):
    """planar3r: ``count`` random SPD weights, all from Q4 on the validation line."""
    from ikopt.local.methods import random_spd

    rng = np.random.default_rng(3)
    return robot("planar3r"), planar_line(), random_spd(count, 3, rng), np.tile(Q4, (count, 1))


def test_weighted_rollouts_equal_the_engine():
    """weighted_rollouts (the engine's scheme without its per-node bookkeeping) gives the
    engine's weighted pseudoinverse run with the same settings (run_batch) bit for bit: q, qd,
    qdd and the completed nodes (dt = 1/200 s, gain 1/dt, logged every 4 steps)."""
    from ikopt.local.engine import weighted_rollouts
    from ikopt.local.methods import WeightedPseudoinverse

    r, task, W, q0 = _weighted_batch()
    dt = 1.0 / 200
    lean = weighted_rollouts(r, [task] * len(W), q0, W, dt, 4)
    settings = EngineSettings(dt=dt, feedback_gain=1 / dt, rules=(), indices=False, log_every=4,
                              dynamics=False)  # fmt: skip
    engine = run_batch(r, WeightedPseudoinverse(W), [task] * len(W), q0, settings)
    np.testing.assert_array_equal(lean.nodes, engine.nodes)
    np.testing.assert_array_equal(lean.t, engine.t)
    for name in ("q", "qd", "qdd"):
        np.testing.assert_array_equal(getattr(lean, name), getattr(engine, name), err_msg=name)


def test_weighted_rollouts_compiled_equal_interpreted():
    """Rollouts with the compiled terms equal those with the interpreted ones (1e-12)."""
    from ikopt.local.engine import weighted_rollouts

    r, task, W, q0 = _weighted_batch()
    runs = [weighted_rollouts(r, [task] * len(W), q0, W, 0.005, 4, compiled=c)
            for c in (False, True)]  # fmt: skip
    np.testing.assert_allclose(runs[1].q, runs[0].q, rtol=0, atol=1e-12)


def test_weighted_rollout_from_a_singular_start_stops():
    """From the stretched configuration (J W^-1 J^T singular) a rollout completes no node past
    the start (the solver rule), and the regular batch element is unaffected (1e-12)."""
    from ikopt.local.engine import weighted_rollouts

    r = robot("planar3r")
    task = planar(Line(np.array([REACH, 0.0]), np.array([-1.0, 0.0]), SmoothProfile(0.05, 0.2)))
    W = np.stack([np.eye(3), np.eye(3)])
    q0 = np.array([np.zeros(3), np.zeros(3)])
    q0[1] = [0.1, 0.1, 0.1]
    run = weighted_rollouts(r, [task, task], q0, W, 0.01, 1)
    alone = weighted_rollouts(r, [task], q0[1:], W[1:], 0.01, 1)
    assert run.nodes[0] <= 1 and run.nodes[1] == 21
    np.testing.assert_allclose(run.q[1], alone.q[0], rtol=0, atol=1e-12)
