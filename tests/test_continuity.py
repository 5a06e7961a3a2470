"""Continuity between the nodes is part of success: a plan whose nodes track the task but whose
motion between them jumps (a branch change of the self-motion manifold between two nodes) has
status ``discontinuous`` in the NLP solve, in replay and in every planner; the NLP solve's trust
region walks from the same start to the real optimum nearby."""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np
import pytest

import ikopt
from ikopt.evaluation import CONTINUITY_TOLERANCE, JointTrajectory, continuity
from ikopt.local.methods import random_spd
from ikopt.planners.candidates import start_configurations, weighted_trajectories

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems" / "validation_line.yaml"


@pytest.fixture(scope="module")
def problem():
    return ikopt.load_problem(PROBLEM)


@pytest.fixture(scope="module")
def smooth_start(problem):
    """A weighted-pseudoinverse motion of the validation line on its 100-interval grid (seed 0,
    the 14th of 16 rollouts): smooth (largest joint step 0.055 rad), on the path at every node,
    and a start from which Ipopt alone converges to a branch jump."""
    rng = np.random.default_rng(0)
    starts = start_configurations(problem, 16, rng)
    weights = random_spd(16, problem.robot.nv, rng)
    Q = weighted_trajectories(problem, starts, weights, 100, 4)[13]
    return JointTrajectory.from_positions(np.linspace(0.0, problem.task.duration, 101), Q)


@pytest.fixture(scope="module")
def plain(problem, smooth_start):
    """One plain Ipopt solve of the transcription from the smooth start (no trust region)."""
    return ikopt.plan(problem, ikopt.NlpPlanner(ikopt.NlpSettings(trust_radius=None),
                                                start=smooth_start))  # fmt: skip


def write_csv(path: Path, traj: JointTrajectory) -> Path:
    with path.open("w", newline="") as stream:
        w = csv.writer(stream)
        w.writerow(["t", *(f"q{j + 1}" for j in range(traj.q.shape[1]))])
        for t, q in zip(traj.t, traj.q):
            w.writerow([repr(float(t)), *(repr(float(v)) for v in q)])
    return path


def test_the_start_is_smooth_and_on_the_path(problem, smooth_start):
    c = continuity(problem, smooth_start.t, smooth_start.q)
    assert c.max_step.max() < 0.06
    assert c.ok()


def test_plain_nlp_solve_jumps_and_is_reported_discontinuous(plain):
    # Ipopt says it converged, every node tracks the task (the violation is the node rows')...
    assert plain.details["ipopt_status"] == "Solve_Succeeded"
    assert plain.details["max_constraint_violation"] < 1e-6
    assert plain.evaluation.summary()["max_tracking_norm"] < 1e-6
    # ...but a joint turns tens of radians between two nodes 10 ms apart
    c = plain.evaluation.continuity
    assert c.max_step.max() > 10.0
    assert c.between_error > 0.1  # [m] between the nodes
    assert plain.status is ikopt.Status.DISCONTINUOUS
    assert not plain.success
    assert "discontinuous" in plain.message


def test_trust_region_reaches_the_real_optimum_nearby(problem, smooth_start):
    res = ikopt.plan(problem, ikopt.NlpPlanner(start=smooth_start))
    assert res.status is ikopt.Status.SUCCESS
    assert res.evaluation.continuity.max_step.max() < 0.07
    # IBGKP's optima of this line at this grid are 0.0384, 0.0400, 0.0427, 0.0498 J s
    # (the multi-start of tests/test_ibgkp.py); SNOPT from this start reaches 0.0498 too
    assert res.evaluation.objective == pytest.approx(0.0498, abs=2e-4)


def test_replay_of_the_jump_is_discontinuous(problem, plain, tmp_path):
    path = write_csv(tmp_path / "jump.csv", plain.trajectory)
    res = ikopt.plan(problem, "replay", trajectory=path)
    # the nodes track the task: not a tracking failure, a continuity one
    assert res.evaluation.summary()["max_tracking_norm"] < 1e-3
    assert res.status is ikopt.Status.DISCONTINUOUS
    assert "between the nodes" in res.message


def test_replay_of_the_smooth_start_succeeds(problem, smooth_start, tmp_path):
    res = ikopt.plan(problem, "replay", trajectory=write_csv(tmp_path / "s.csv", smooth_start))
    assert res.status is ikopt.Status.SUCCESS


def test_step_beyond_the_velocity_bound_is_discontinuous(problem, smooth_start):
    """With a joint-velocity bound, a step larger than bound x dt is a jump: the smooth start
    with its last joint turned by 2 pi from node 50 on (every node keeps its tool position)."""
    q = smooth_start.q.copy()
    q[50:, -1] += 2 * np.pi
    free = continuity(problem, smooth_start.t, q)
    assert free.step_ratio == 0.0  # the planar arm has no velocity limits
    bound = ikopt.JointVelocityLimit(np.full(problem.robot.nv, 10.0))  # [rad/s]
    bounded = dataclasses.replace(problem, constraints=(bound,))
    c = continuity(bounded, smooth_start.t, q)
    step = abs(q[50, -1] - q[49, -1])
    assert c.step_ratio == pytest.approx(step / (10.0 * 0.01), rel=1e-9)
    assert c.step_joint == 2 and c.step_time == pytest.approx(0.5)
    assert not c.ok() and "velocity bound" in c.message()


def test_shipped_ibgkp_optima_are_continuous():
    """Every optimum IBGKP reports on the validation line is continuous between the nodes."""
    problem = ikopt.load_problem(PROBLEM)
    res = ikopt.plan(problem, "ibgkp", final_dt=0.02, n_runs=12, initial_configurations=12)
    assert res.status is ikopt.Status.SUCCESS
    assert all(o["continuous"] for o in res.details["optima"])
    for traj in res.optima:
        assert continuity(problem, traj.t, traj.q).between_error < CONTINUITY_TOLERANCE / 10


def test_trust_region_keeps_ibgkps_optima():
    """Started at each of IBGKP's optima, the trust-region solve stays there: one solve, the
    same objective (the safeguard does not move a real optimum)."""
    problem = ikopt.load_problem(PROBLEM)
    res = ikopt.plan(problem, "ibgkp", final_dt=0.02, n_runs=12, initial_configurations=12)
    for record, traj in zip(res.details["optima"], res.optima):
        near = ikopt.plan(problem, ikopt.NlpPlanner(ikopt.NlpSettings(dt=0.02), start=traj))
        assert near.success and near.details["solves"] == 1
        assert near.evaluation.objective == pytest.approx(record["objective"], rel=1e-7)


#: The shipped run configs cheap enough for the default suite (a few seconds each).
CHEAP_CONFIGS = ("quickstart.yaml", "replay_lsv.yaml", "local_lsv.yaml", "local_lmke.yaml",
                 "local_lse.yaml")  # fmt: skip


@pytest.mark.parametrize("name", CHEAP_CONFIGS)
def test_shipped_config_success_is_continuous(name):
    """A shipped run config's result is a success only with a continuous motion (and these
    are successes or honest failures, never a discontinuous success)."""
    from ikopt.config.loader import load_run

    run = load_run(ROOT / "configs" / name)
    res = ikopt.plan(run.problem, ikopt.make_planner(run.planner, run.settings, run.seed))
    tol = getattr(run.settings, "tracking_tolerance", CONTINUITY_TOLERANCE)
    c = res.evaluation.continuity
    assert res.status is not ikopt.Status.SUCCESS or c.ok(tol)
    for traj in res.optima:
        assert res.status is not ikopt.Status.SUCCESS or continuity(
            run.problem, traj.t, traj.q).ok(tol)


def test_nlp_planner_from_a_run_config(smooth_start, tmp_path):
    """``planner: {kind: nlp, start: FILE}``: the start file relative to the config; without
    the trust region the same start is reported discontinuous from YAML too."""
    from ikopt.config.loader import load_run

    write_csv(tmp_path / "start.csv", smooth_start)
    results = {}
    for name, radius in (("safe", "0.5"), ("plain", "null")):
        config = tmp_path / f"{name}.yaml"
        config.write_text(f"problem: {PROBLEM}\nplanner:\n  kind: nlp\n  start: start.csv\n"
                          f"  trust_radius: {radius}\n")  # fmt: skip
        run = load_run(config)
        results[name] = ikopt.plan(run.problem, ikopt.make_planner(run.planner, run.settings))
    assert results["safe"].status is ikopt.Status.SUCCESS
    assert results["plain"].status is ikopt.Status.DISCONTINUOUS
