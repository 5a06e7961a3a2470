"""Planners on the spatial problems (problems/spatial/): IBGKP's node tracking and limits checked
by Pinocchio independently of the NLP, local methods with feedback, LMKE against an independent
QP, PMKE against LSV, fixed and cyclic starts. Short grids by default; the shipped configs'
grids run in scripts/reproduce/reproduce_spatial.py (and the slow tests)."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import ikopt
from ikopt.evaluation import JointTrajectory
from ikopt.problem.problem import InitialCondition, InitialKind, Problem
from tests.helpers import PROBLEMS, node_errors

SPATIAL = ("panda_pose_line", "panda_pose_turn", "panda_pose_circle", "xarm7_waypoints",
           "ur5_torch")  # fmt: skip
#: IBGKP on short grids: a few starts, two levels.
SHORT = {"levels": (5, 10), "initial_configurations": 8, "n_runs": 4, "processes": 1}


@functools.cache
def problem(name: str) -> Problem:
    return ikopt.load_problem(PROBLEMS / "spatial" / f"{name}.yaml")


def limit_excess(p: Problem, traj: JointTrajectory) -> float:
    """Largest excess over the URDF's position, velocity and torque limits, torques by
    Pinocchio's rnea at every node."""
    model, lim = p.robot.model, p.robot.limits
    data = model.createData()
    tau = np.array([pin.rnea(model, data, q, v, a) for q, v, a in
                    zip(traj.q, traj.qd, traj.qdd)])  # fmt: skip
    return float(max(
        np.max(lim.lower - traj.q), np.max(traj.q - lim.upper),
        np.max(np.abs(traj.qd) - lim.velocity), np.max(np.abs(tau) - lim.torque),
    ))  # fmt: skip


def check_ibgkp(name: str, **settings) -> ikopt.Result:
    p = problem(name)
    res = ikopt.plan(p, "ibgkp", **settings)
    assert res.status is ikopt.Status.SUCCESS, res.message
    for traj in res.optima:
        pos, ang = node_errors(p, traj)
        assert pos <= 1e-8 and ang <= 1e-8, f"{name}: node errors {pos:.2g} m, {ang:.2g} rad"
        assert limit_excess(p, traj) <= 1e-6, f"{name}: a URDF limit is exceeded"
    return res


def test_ibgkp_tracks_the_panda_pose_line_exactly():
    check_ibgkp("panda_pose_line", **SHORT)


@pytest.mark.slow
@pytest.mark.parametrize("name", SPATIAL[1:])
def test_ibgkp_tracks_every_spatial_problem_exactly(name):
    check_ibgkp(name, **SHORT)


def test_ibgkp_fixed_start_on_a_pose_task():
    """A fixed start keeps q(0) and still tracks the pose exactly."""
    p = problem("panda_pose_line")
    fixed = Problem(p.name, p.robot, p.task, p.costs, p.constraints,
                    InitialCondition(InitialKind.FIXED, p.seed_configuration), source=p.source,
                    check_reach=False)  # fmt: skip
    res = ikopt.plan(fixed, "ibgkp", levels=(5, 10), n_runs=1, processes=1)
    assert res.status is ikopt.Status.SUCCESS, res.message
    assert np.max(np.abs(res.trajectory.q[0] - p.seed_configuration)) < 1e-9
    assert max(node_errors(p, res.trajectory)) <= 1e-8


@pytest.mark.slow
def test_ibgkp_cyclic_circle_closes():
    p = problem("panda_pose_circle")
    res = ikopt.plan(p, "ibgkp", levels=(8, 16), initial_configurations=6, n_runs=3, processes=1)
    assert res.status is ikopt.Status.SUCCESS, res.message
    assert np.max(np.abs(res.trajectory.q[-1] - res.trajectory.q[0])) < 1e-12
    assert max(node_errors(p, res.trajectory)) <= 1e-8


def check_local(name: str, method: str, **settings) -> ikopt.Result:
    p = problem(name)
    res = ikopt.plan(p, "local", method=method, feedback_gain=50.0, indices=False, **settings)
    s = res.evaluation.summary()
    assert s["max_tracking_error_m"] <= 1e-3, s["max_tracking_error_m"]
    assert s["max_tracking_error_orientation_rad"] <= 1e-3, s["max_tracking_error_orientation_rad"]
    return res


@pytest.mark.parametrize("method", ["lsv", "lmke"])
def test_local_methods_with_feedback_track_the_panda_pose_line(method):
    check_local("panda_pose_line", method)


@pytest.mark.parametrize("method", ["lsv", "lmke", "lse"])
def test_damped_local_methods_with_feedback_track_the_panda_pose_line(method):
    """Damped least squares (0.01) keeps the 6-D tracking within 1e-3 m and 1e-3 rad."""
    check_local("panda_pose_line", method, damping=0.01)


@pytest.mark.parametrize("method", ["lse", "pmci"])
def test_torque_methods_with_feedback_track_the_panda_pose_line(method):
    check_local("panda_pose_line", method)


@pytest.mark.slow
@pytest.mark.parametrize("name", SPATIAL[1:])
@pytest.mark.parametrize("method", ["lsv", "lmke", "pmke"])
def test_local_methods_with_feedback_track_every_spatial_path(name, method):
    check_local(name, method)


def test_lmke_equals_the_kinetic_energy_qp():
    """Every LMKE velocity on the 6-D task is the minimiser of 1/2 qd^T M qd subject to
    J qd = xd (xd: the task velocity it realises), solved here as the QP's KKT system with
    Pinocchio's M (crba) and world-aligned frame Jacobian."""
    p = problem("panda_pose_line")
    res = ikopt.plan(p, "local", method="lmke", feedback_gain=50.0, indices=False)
    model = p.robot.model
    data = model.createData()
    fid = p.robot.frame_id()
    traj = res.trajectory
    n = model.nv
    for k in range(1, len(traj.t), 97):
        q, qd = traj.q[k - 1], traj.qd[k]  # qd_k is resolved at q_{k-1} (Euler, eq. 3-19)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        K = np.block([[M, J.T], [J, np.zeros((6, 6))]])
        qp = np.linalg.solve(K, np.concatenate([np.zeros(n), J @ qd]))[:n]
        assert np.max(np.abs(qp - qd)) <= 1e-9 * max(1.0, np.max(np.abs(qd)))


def test_pmke_beats_lsv_on_the_panda_pose_line():
    p = problem("panda_pose_line")
    lsv = ikopt.plan(p, "local", method="lsv", feedback_gain=50.0, indices=False)
    pmke = ikopt.plan(p, "local", method="pmke", feedback_gain=50.0, indices=False)
    ke = {k: r.evaluation.kinetic_energy_integral for k, r in (("lsv", lsv), ("pmke", pmke))}
    assert ke["pmke"] < ke["lsv"], ke
    assert pmke.evaluation.summary()["max_tracking_norm"] <= 1e-3


def _straight_torch(tmp_path) -> Problem:
    """The UR5 torch task with the torch along the flange's z (the last joint's axis): the spin
    about the torch axis is the last joint alone, a flat family of equal-cost motions."""
    import yaml

    doc = yaml.safe_load((PROBLEMS / "spatial" / "ur5_torch.yaml").read_text())
    doc["robot"]["tools"][0].update({"translation": [0.0, 0.0, 0.15]})
    doc["robot"]["tools"][0].pop("orientation")
    doc["task"]["check_reach"] = False
    path = tmp_path / "ur5_straight_torch.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return ikopt.load_problem(path)


def test_clustering_merges_2pi_copies_and_flat_families(tmp_path):
    from ikopt.planners.ibgkp import same_motion

    p = _straight_torch(tmp_path)
    res = ikopt.plan(p, "ibgkp", levels=(5, 10), initial_configurations=4, n_runs=2, processes=1)
    t = res.trajectory.t
    Q = res.trajectory.q
    same = same_motion(p, 0.02)
    spun, wrapped, moved = Q.copy(), Q.copy(), Q.copy()
    spun[:, 5] += 0.7  # the flat family: the last joint offset keeps the task and the cost
    wrapped[:, 0] += 2 * np.pi  # the same joint positions
    moved[:, 0] += 0.3  # off the path
    assert same(Q, spun) and same(Q, wrapped) and not same(Q, moved)
    traj = JointTrajectory.from_positions(t, spun, True)
    assert max(node_errors(p, traj)) < 1e-8
    ke = [ikopt.evaluate(p, JointTrajectory.from_positions(t, X, True)).kinetic_energy_integral
          for X in (Q, spun)]  # fmt: skip
    # equal cost along the family (to 7e-9 relative: the URDF's last link is nearly symmetric)
    assert abs(ke[1] - ke[0]) <= 1e-6 * ke[0]


def _planar4r():
    from ikopt.model import build_chain
    from ikopt.model.builtin import planar_links
    from ikopt.model.chain import ChainSpec

    table = ((0.6, 0.15, 0.002, 0.07),) * 4  # mass [kg], length [m], inertia [kg m^2], com [m]
    return build_chain(ChainSpec(links=planar_links(table), name="planar4r"), source="test")


def test_planar_task_on_a_4r_arm():
    """x, y and yaw of a planar 4R arm (one degree of redundancy): IBGKP tracks the yaw turn
    exactly and LMKE with feedback within 1e-3 m and rad."""
    robot = _planar4r()
    q0 = np.array([0.3, 0.6, 0.5, 0.4])
    M = robot.frame_placement(q0)
    yaw0 = float(np.arctan2(M.rotation[1, 0], M.rotation[0, 0]))
    path = ikopt.Line(M.translation[:2], np.array([0.0, -1.0]), ikopt.SmoothProfile(0.15, 1.0))
    task = ikopt.PlanarTask(path, yaw0, yaw0 + 0.5)
    p = Problem("planar4r", robot, task, (ikopt.KineticEnergy(),), seed_configuration=q0,
                check_reach=False)  # fmt: skip
    res = ikopt.plan(p, "ibgkp", levels=(8, 16), initial_configurations=6, n_runs=4, processes=1)
    assert res.status is ikopt.Status.SUCCESS, res.message
    for traj in res.optima:
        x = task.values(robot, traj.q)
        ref = task.reference(traj.t).value
        assert np.max(np.abs(x[:, :2] - ref[:, :2])) <= 1e-8
        assert np.max(np.abs(np.angle(np.exp(1j * (x[:, 2] - ref[:, 2]))))) <= 1e-8
    local = ikopt.plan(p, "local", method="lmke", feedback_gain=50.0, indices=False)
    s = local.evaluation.summary()
    assert s["max_tracking_error_m"] <= 1e-3 and s["max_tracking_error_orientation_rad"] <= 1e-3


def test_start_configurations_take_one_turn_of_wide_joints():
    """The UR5's joints span +-2 pi: IBGKP's starts keep them within one turn [-pi, pi), each a
    configuration on the start value."""
    from ikopt.planners.candidates import start_configurations

    p = problem("ur5_torch")
    Q = start_configurations(p, 16, np.random.default_rng(0))
    assert np.all((-np.pi <= Q) & (np.pi > Q))
    x0 = p.task.start_value
    assert max(float(p.task.tracking_norm(p.task.error(p.robot, q, x0))) for q in Q) < 1e-10
