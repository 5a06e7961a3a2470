"""Obstacle avoidance of the local methods (issue 15): the null-space push away from the
nearest obstacle (ikopt.local.avoidance), the collision stop rule, and PMKE with the clearance
rows in its prediction NLP, on the planar obstacle case; clearances checked by coal on the
declared primitives at 10x resampling (independent of the CasADi distances)."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import ikopt
from ikopt.config import load_problem, load_run
from ikopt.errors import IkoptError
from ikopt.scene.exact import trajectory_clearance

ROOT = Path(__file__).resolve().parents[1]
PLANAR = ROOT / "problems" / "planar_obstacle.yaml"
AVOID = {"avoidance_gain": 5.0, "avoidance_distance": 0.03, "feedback_gain": 10.0}


@functools.cache
def planar():
    return load_problem(PLANAR)


@functools.cache
def run(method: str, avoid: bool):
    extra = AVOID if avoid else {"feedback_gain": 10.0}
    return ikopt.plan(planar(), "local", method=method, indices=False, **extra)


def coal_clearance(res) -> float:
    """coal's worst distance [m] on the scene's primitives, the trajectory resampled 10x."""
    p = planar()
    scene = p.constraint("clearance").scene
    t, q = res.trajectory.t, res.trajectory.q
    return trajectory_clearance(p, scene, t, q, factor=10, geometry="primitives").minimum


def tracking_error(res) -> float:
    """The largest position error [m] at the nodes, Pinocchio's forward kinematics of the
    end-effector frame (x, y) against the line."""
    p = planar()
    model, data = p.robot.model, p.robot.model.createData()
    x = []
    for q in res.trajectory.q:
        pin.framesForwardKinematics(model, data, q)
        x.append(data.oMf[p.robot.ee_id].translation[:2].copy())
    ref = p.task.reference(res.trajectory.t).value
    return float(np.max(np.linalg.norm(np.array(x) - ref, axis=1)))


def test_plain_lsv_stops_on_the_collision_rule():
    res = run("lsv", False)
    assert res.details["rule"]["kind"] == "collision"


def test_the_collision_rule_fires_at_the_first_penetrating_node():
    """The rule's time is the first node at which coal (the declared capsules, exact against a
    sphere) finds a negative distance on the same run without the rule (1e-12 s)."""
    from ikopt.scene.exact import ExactChecker

    p = planar()
    free = ikopt.plan(p, "local", method="lsv", indices=False, feedback_gain=10.0,
                      collision_rule=False)  # fmt: skip
    checker = ExactChecker(p.robot, p.constraint("clearance").scene, "primitives")
    d = np.array([checker.distances(q).min() for q in free.trajectory.q])
    first = free.trajectory.t[np.argmax(d < 0)]
    assert run("lsv", False).details["rule"]["time_s"] == pytest.approx(first, abs=1e-12)


def test_plain_lsv_without_the_rule_penetrates_the_post():
    res = ikopt.plan(planar(), "local", method="lsv", indices=False, feedback_gain=10.0,
                     collision_rule=False)  # fmt: skip
    assert coal_clearance(res) < 0.0


@pytest.mark.parametrize("method", ["lsv", "lmke"])
def test_avoidance_runs_the_whole_path(method):
    res = run(method, True)
    assert res.details["rule"] is None
    assert res.trajectory.t[-1] == pytest.approx(planar().task.duration, abs=1e-12)


@pytest.mark.parametrize("method", ["lsv", "lmke"])
def test_avoidance_keeps_clear_of_the_post(method):
    assert coal_clearance(run(method, True)) >= 0.0


@pytest.mark.parametrize("method", ["lsv", "lmke"])
def test_avoidance_keeps_the_path(method):
    assert tracking_error(run(method, True)) <= 1e-3


def run_config(tmp_path: Path, problem: str, planner: str) -> Path:
    path = tmp_path / "run.yaml"
    path.write_text(f"problem: {ROOT / 'problems' / problem}\nplanner:\n  kind: local\n"
                    f"{planner}output:\n  dir: {tmp_path / 'out'}\n")  # fmt: skip
    return path


def test_avoidance_without_a_scene_is_refused_on_the_run_config(tmp_path):
    path = run_config(tmp_path, "validation_line.yaml", "  method: lsv\n  avoidance_gain: 5.0\n")
    with pytest.raises(IkoptError) as exc:
        load_run(path)
    assert str(exc.value) == (
        f"{path}: planner.avoidance_gain = 5.0: obstacle avoidance needs a scene in the problem"
    )


def test_avoidance_with_lse_is_refused_on_the_run_config(tmp_path):
    path = run_config(tmp_path, "planar_obstacle.yaml", "  method: lse\n  avoidance_gain: 5.0\n")
    with pytest.raises(IkoptError) as exc:
        load_run(path)
    assert str(exc.value) == (
        f"{path}: planner.avoidance_gain = 5.0: obstacle avoidance needs a velocity-level "
        "method (not lse)"
    )


def test_a_negative_avoidance_gain_is_refused():
    with pytest.raises(IkoptError, match=r"avoidance_gain = -1\.0: cannot be negative"):
        ikopt.plan(planar(), "local", method="lsv", avoidance_gain=-1.0)


def test_the_push_changes_no_end_effector_velocity():
    """J qd of the corrected velocity equals J qd of the primary one (1e-12 m/s)."""
    from ikopt.local.avoidance import AvoidanceSettings, ClearanceTerms, avoidance_velocity
    from ikopt.local.terms import BatchTerms

    p = planar()
    q = p.seed_configuration[None]
    J = BatchTerms(p.robot, p.task, 1)(q, np.zeros_like(q)).J
    scene = p.constraint("clearance").scene
    d, G = ClearanceTerms(p.robot, scene, 1)(q)
    qd_p = np.array([[-0.3, 0.2, -0.1]])
    s = AvoidanceSettings(gain=5.0, distance=0.03, target=scene.margin)
    qd = avoidance_velocity(J, qd_p, d, G, s)
    assert np.abs(qd - qd_p).max() > 1e-3  # active: d = 0.008 m is below the 0.01 m margin
    np.testing.assert_allclose(J[0] @ qd[0], J[0] @ qd_p[0], rtol=0, atol=1e-12)


@functools.cache
def pmke():
    return ikopt.plan(planar(), "local", method="pmke", indices=False, feedback_gain=10.0)


def test_pmke_with_the_clearance_rows_runs_the_whole_path():
    assert pmke().details["rule"] is None


def test_pmke_with_the_clearance_rows_keeps_clear_of_the_post():
    assert coal_clearance(pmke()) >= 0.0


def test_the_prediction_keeps_the_margin():
    """One prediction from the start: every predicted configuration's rows >= margin - 1e-8 m."""
    from ikopt.local.predictive import PredictionNlp, PredictionSettings

    p = planar()
    scene = p.constraint("clearance").scene
    s = PredictionSettings(horizon=2, step=0.1)
    nlp = PredictionNlp(p.robot, p.task, s, scene)
    q0 = p.seed_configuration
    x_ref = p.task.reference(np.array([0.3, 0.4])).value  # past the post
    Q, _, ok = nlp.solve(q0, x_ref, 0.1, np.repeat(q0[None], 2, axis=0))
    assert ok
    assert scene.distances(p.robot, Q).min() >= scene.margin - 1e-8


def test_the_obstacle_figure_draws_the_post_and_its_margin():
    """One panel per run, each with two circles: the post (radius 0.035 m) and its margin."""
    from ikopt.report.figures import obstacle_figure

    p = planar()
    fig = obstacle_figure(p, {"start": np.repeat(p.seed_configuration[None], 3, axis=0)})
    radii = sorted(c.radius for c in fig.axes[0].patches)
    np.testing.assert_allclose(radii, [0.035, 0.045], rtol=0, atol=1e-12)


def test_a_batch_of_problems_with_different_scenes_is_refused():
    from ikopt.planners.local import LocalPlanner, LocalSettings

    other = load_problem(ROOT / "problems" / "validation_line.yaml")
    with pytest.raises(IkoptError, match=r"a batch runs one scene \(the first problem's\)"):
        LocalPlanner(LocalSettings(method="lsv")).solve_batch([planar(), other])
