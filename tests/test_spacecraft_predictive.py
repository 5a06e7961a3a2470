"""PMKE and PMCI on a spacecraft with an arm: the prediction over the generalised Jacobian
(attitude free or held, with reaction wheels eq. 5-17), LSV's null-space task from it. Checked
against Pinocchio as the other floating local methods (tests/test_spacecraft_local.py): the end
effector tracks within 1e-3 m at dt = 0.001 s, the momentum (Pinocchio's centroidal momentum)
stays zero to 1e-9 of the arm's scale, a held attitude does not move."""

from __future__ import annotations

import numpy as np
import pytest

import ikopt
from ikopt.local.floating_predictive import FloatingPredictionNlp
from ikopt.model.floating import build_floating_functions, floating_split
from ikopt.planners import LocalPlanner, LocalSettings, Status
from tests.test_spacecraft_local import check_motion, short_problem


def plan(method, wheels, hold):
    return LocalPlanner(LocalSettings(method=method, hold_attitude=hold, dt=0.001)).plan(
        short_problem(wheels)
    )


@pytest.mark.parametrize("hold", [False, True])
def test_pmke_tracks_and_conserves_momentum(hold):
    """PMKE on the short line without wheels: success, its predictions solved (updates made,
    none failed), tracking within 1e-3 m, momentum zero, the attitude held or free."""
    r = plan("pmke", False, hold)
    assert r.status is Status.SUCCESS, r.message
    updates = r.details["prediction_updates"]
    assert updates["count"] >= 5 and updates["failures"] == 0
    check_motion(r, hold)


@pytest.mark.slow
def test_pmke_with_reaction_wheels():
    """PMKE with the wheels holding the attitude (eq. 5-17): the same checks; the wheels spin."""
    r = plan("pmke", True, True)
    assert r.status is Status.SUCCESS, r.message
    check_motion(r, True)
    assert np.max(np.abs(r.trajectory.qd[:, r.problem.robot.wheel_velocity_indices])) > 1e-3


def test_the_prediction_changes_the_motion():
    """The predicted null-space task moves the arm off LSV's minimum-norm motion (PMKE is not
    LSV under another name), within the same task and momentum."""
    pmke, lsv = plan("pmke", False, True), plan("lsv", False, True)
    assert np.max(np.abs(pmke.trajectory.q - lsv.trajectory.q)) > 1e-4


def test_pmci_runs_on_the_generalised_jacobian():
    """PMCI (the index cost KI of J* weighted by H*) with the attitude held: its predictions are
    solved, and over the nodes it ran it tracks within 1e-3 m with zero momentum and the
    attitude held (with the thesis's KI coefficients the reconfiguration is fast: the run may
    stop on a joint speed or power rule)."""
    r = plan("pmci", False, True)
    updates = r.details["prediction_updates"]
    assert updates["count"] >= 1 and updates["failures"] < updates["count"]
    check_motion(r, True)


def test_held_prediction_keeps_the_attitude_rows():
    """The held-attitude prediction NLP's solution keeps W u + c_att = 0 at its samples: the base
    angular velocity of each predicted step, from Pinocchio's free-flyer momentum (base rows of
    M v = 0 solved for the base velocity), is zero to 1e-8 rad/s."""
    import pinocchio as pin

    p = short_problem(False)
    robot = p.robot
    s = LocalSettings(method="pmke", hold_attitude=True).prediction()
    fns = build_floating_functions(robot, p.task)
    split = floating_split(robot)
    nlp = FloatingPredictionNlp(robot, p.task, s, fns, split.arm, True)
    q0, dT = p.initial.configuration, 0.1
    x_ref = p.task.reference(dT * np.arange(1, s.horizon + 1)).value
    Q, _, ok = nlp.solve(q0, x_ref, dT, np.repeat(q0[nlp.qcols][None], s.horizon, 0))
    assert ok
    prev = q0
    for z in Q:
        u = np.zeros(robot.nv)
        u[split.actuated[split.arm]] = (z - prev[nlp.qcols]) / dT
        M = pin.crba(robot.model, robot.model.createData(), prev)
        base = split.base
        u[base] = -np.linalg.solve(
            M[np.ix_(base, base)], M[base][:, split.actuated] @ u[split.actuated]
        )
        assert np.max(np.abs(u[3:6])) < 1e-8
        prev = pin.integrate(robot.model, prev, dT * u)


def test_pmke_global_on_a_floating_base_is_one_clear_error():
    with pytest.raises(ikopt.ConfigError, match="a floating base runs lsv, lmke, lse, pmke, pmci"):
        LocalPlanner(LocalSettings(method="pmke_global")).plan(short_problem(False))


@pytest.mark.slow
def test_pmke_with_a_nonzero_momentum():
    """PMKE on the drifting spacecraft (h_0 nonzero, attitude free): Pinocchio's momentum is h_0
    at every node to 1e-9 relative, the hand within 1e-3 m, the base drifted."""
    from tests.test_spacecraft_momentum import check_momentum_and_tracking, drifting_problem

    r = LocalPlanner(LocalSettings(method="pmke", hold_attitude=False, dt=0.001)).plan(
        drifting_problem(False)
    )
    assert r.status is Status.SUCCESS, r.message
    assert r.details["prediction_updates"]["failures"] == 0
    check_momentum_and_tracking(r, 1e-3)


def test_pmci_with_a_nonzero_momentum():
    """PMCI on the drifting spacecraft (attitude free): over the nodes it ran (its fast
    reconfiguration may stop it on a rule), Pinocchio's momentum is h_0 to 1e-9 relative and
    the hand within 1e-3 m of the task."""
    from tests.test_spacecraft_momentum import H0, drifting_problem, world_momentum

    r = LocalPlanner(LocalSettings(method="pmci", hold_attitude=False, dt=0.001)).plan(
        drifting_problem(False)
    )
    assert r.details["prediction_updates"]["count"] >= 1
    problem, traj = r.problem, r.trajectory
    robot, h0 = problem.robot, np.asarray(H0)
    assert len(traj.t) > 10
    h = np.array([world_momentum(robot, q, v) for q, v in zip(traj.q, traj.qd)])
    assert np.max(np.linalg.norm(h - h0, axis=1)) <= 1e-9 * np.linalg.norm(h0)
    ee = np.array([robot.frame_placement(q).translation for q in traj.q])
    ref = problem.task.reference(traj.t).value
    assert np.max(np.linalg.norm(ee - ref, axis=1)) < 1e-3


@pytest.mark.slow
def test_pmke_spends_no_more_than_lmke_on_the_shipped_line():
    """On the shipped spacecraft_line (0.2 m in 2 s, attitude free, dt 0.001 s) PMKE's
    whole-system kinetic-energy integral (Pinocchio's, on the plan) is not above LMKE's (measured
    0.02804 against 0.02999 J s, REPRODUCTION.md), and it keeps the Pinocchio checks."""
    from tests.helpers import PROBLEMS

    p = ikopt.load_problem(PROBLEMS / "space" / "spacecraft_line.yaml")
    energy = {}
    for method in ("pmke", "lmke"):
        r = LocalPlanner(LocalSettings(method=method, hold_attitude=False, dt=0.001)).plan(p)
        assert r.status is Status.SUCCESS, r.message
        check_motion(r, False)
        energy[method] = r.evaluation.cost_integrals["kinetic_energy"]
    assert energy["pmke"] <= energy["lmke"]
