"""The fixed end configuration (:class:`ikopt.problem.FinalCondition`): the problem's checks
(each refusal one line naming ``final.configuration``), the YAML section, the transcription's
bound on the last node in both derivative modes, IBGKP and a Pareto solve holding it (checked
against Pinocchio's forward kinematics, not the NLP), the candidates' blend onto it, the
evaluation's violation, and the planners that cannot hold it refusing.

The planar problems are the validation line (planar3r, free start) and the chapter 6 line
c1_line_7_8pi_040 (fixed start); the end configurations are projections of spread guesses onto
the path's end (Gauss-Newton, error 1e-13), so every one is a valid q(T).
"""

from __future__ import annotations

import dataclasses
import functools
import json

import numpy as np
import pinocchio as pin
import pytest
import yaml

from ikopt.cli import main
from ikopt.config import load_problem
from ikopt.costs import KineticEnergy, SquaredTorque
from ikopt.errors import ConfigError, ProblemError
from ikopt.evaluation import JointTrajectory, evaluate
from ikopt.planners import (
    IbgkpPlanner,
    IbgkpSettings,
    LocalPlanner,
    LocalSettings,
    MethodKind,
    VariationalPlanner,
)
from ikopt.planners.candidates import blend_to_end, project_onto_path
from ikopt.planners.ibgkp import EndGuess
from ikopt.problem import FinalCondition, InitialKind
from ikopt.studies.pareto import IbgkpBiObjective
from ikopt.task.projection import BatchProjector
from ikopt.transcription.nlp import IpoptOptions, Transcription
from tests.helpers import PROBLEMS

VALID = PROBLEMS / "validation_line.yaml"
FIXED_START = PROBLEMS / "chapter6" / "c1_line_7_8pi_040.yaml"
LIMITED = PROBLEMS / "global" / "case_1b.yaml"  # joint box +-90, +-120, +-120 deg
CYCLIC = PROBLEMS / "global" / "case_1e.yaml"
PANDA_POSE = PROBLEMS / "spatial" / "panda_pose_line.yaml"
PANDA_ENDS = PROBLEMS / "electrical" / "panda_pose_line_fixed_ends.yaml"
#: a small IBGKP search (one process): 11 then 41 nodes, 6 runs
SMALL = IbgkpSettings(first_dt=0.1, final_dt=0.025, initial_configurations=8, n_runs=6,
                      candidates=100, processes=1)  # fmt: skip
END_TOL = 1e-8  # [rad] q_N against q_T
TRACK_TOL = 1e-8  # [m] node tracking, Pinocchio's forward kinematics
COST_RTOL = 1e-6  # relative, two converged solves of one NLP optimum


@functools.cache
def problem(path) -> object:
    return load_problem(path)


def on_end(p, guess: np.ndarray) -> np.ndarray:
    """A configuration on the path's end near ``guess`` [rad] (Gauss-Newton to 1e-13)."""
    q, err = BatchProjector(p.robot, p.task, 1)(
        np.asarray(guess, dtype=float)[None], p.task.end_value, iterations=60, max_step=0.5,
        tol=1e-13,
    )  # fmt: skip
    assert err[0] < 1e-12, err
    return q[0]


def with_end(p, q_end):
    return dataclasses.replace(p, final=FinalCondition(np.asarray(q_end, dtype=float)))


@functools.cache
def free_optimum(path):
    """IBGKP's result on the problem with a free end (SMALL settings)."""
    return IbgkpPlanner(SMALL, seed=0).solve(problem(path))


@functools.cache
def other_end(path) -> tuple:
    """A valid end configuration away from the free optimum's end (0.3 rad off along the
    manifold at least)."""
    q_free = free_optimum(path).trajectory.q[-1]
    q = on_end(problem(path), q_free + np.array([0.3, -0.2, 0.1]))
    assert np.max(np.abs(q - q_free)) > 0.1
    return tuple(q)


def ee_positions(robot, Q: np.ndarray) -> np.ndarray:
    """End-effector positions [m] on the task axes at every row of Q (Pinocchio)."""
    rows = list(robot.task_space.rows)
    return np.array([robot.frame_placement(q).translation[rows] for q in Q])


def node_tracking(p, traj) -> float:
    """Largest distance [m] of the end effector from the reference at the nodes."""
    ref = p.task.reference(traj.t).value
    return float(np.max(np.linalg.norm(ee_positions(p.robot, traj.q) - ref, axis=1)))


# -- the problem's checks ----------------------------------------------------------------------
def test_default_end_is_free():
    """A problem without a final condition has a free end and describes itself as before
    (no ``final`` key)."""
    p = problem(VALID)
    assert p.final.configuration is None and not p.fixed_end
    assert "final" not in p.describe()


def test_wrong_length_is_refused():
    with pytest.raises(ProblemError, match=r"final.configuration = \[0.1, 0.2\]: expected 3"):
        with_end(problem(VALID), [0.1, 0.2])


def test_non_finite_is_refused():
    with pytest.raises(ProblemError, match=r"final.configuration = .*expected finite numbers"):
        with_end(problem(VALID), [0.1, np.nan, 0.2])


def test_cyclic_start_refuses_a_fixed_end():
    p = problem(CYCLIC)
    assert p.initial.kind is InitialKind.CYCLIC
    q = on_end(p, p.seed_configuration)
    with pytest.raises(ProblemError, match=r"final.configuration = .*cyclic problem ends"):
        with_end(p, q)


def test_off_the_path_end_is_refused():
    """The start's configuration is on the path, but not on its end: refused with the
    distance of its end effector from the end point [m]."""
    p = problem(VALID)
    q0 = p.seed_configuration
    off = float(np.linalg.norm(ee_positions(p.robot, q0[None])[0] - p.task.end_value))
    with pytest.raises(ProblemError, match=r"off the path's end") as info:
        with_end(p, q0)
    assert f"{off:.4g} m" in str(info.value)


def test_pose_task_end_orientation_is_checked():
    """On the Panda's pose line, a configuration with the end position but the hand turned
    about the last joint by 0.1 rad is refused by the task's own (pose) error."""
    p = problem(PANDA_POSE)
    q = on_end(p, p.seed_configuration)
    with_end(p, q)  # the pose on the end: accepted
    turned = q.copy()
    turned[-1] += 0.1  # the last joint turns the hand about its axis through the TCP
    with pytest.raises(ProblemError, match=r"\(the larger of m and rad\) off the path's end"):
        with_end(p, turned)


def test_outside_the_joint_box_is_refused():
    """On case 1b (joints 2 and 3 within +-120 deg) an end configuration on the path's end
    with joint 2 beyond its limit is refused naming the joint."""
    p = problem(LIMITED)
    lo, hi = p.position_bounds()
    rng = np.random.default_rng(3)
    guesses = rng.uniform(-np.pi, np.pi, size=(200, 3))
    Q, err = BatchProjector(p.robot, p.task, 200)(guesses, p.task.end_value, iterations=60,
                                                   max_step=0.5, tol=1e-13)  # fmt: skip
    outside = (err < 1e-12) & np.any((lo > Q) | (hi < Q), axis=1)
    assert outside.any()
    q = Q[np.flatnonzero(outside)[0]]
    j = int(np.flatnonzero((q < lo) | (q > hi))[0])
    with pytest.raises(ProblemError, match=rf"joint {j + 1} = .* outside the joint position box"):
        with_end(p, q)


def test_describe_lists_the_end():
    p = with_end(problem(VALID), other_end(VALID))
    assert p.describe()["final"] == {"configuration": list(other_end(VALID))}


# -- YAML --------------------------------------------------------------------------------------
def write_with_final(tmp_path, final) -> object:
    data = yaml.safe_load(VALID.read_text(encoding="utf-8"))
    data["final"] = final
    path = tmp_path / "with_final.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def test_yaml_round_trip(tmp_path):
    """``final: {configuration: [...]}`` loads to the same q(T) [rad], and the problem's
    description written back as YAML loads to the same problem."""
    q = [float(v) for v in other_end(VALID)]
    p = load_problem(write_with_final(tmp_path, {"configuration": q}))
    np.testing.assert_array_equal(p.final.configuration, q)
    again = load_problem(write_with_final(tmp_path, p.describe()["final"]))
    np.testing.assert_array_equal(again.final.configuration, p.final.configuration)
    assert again.describe() == p.describe()


def test_yaml_unknown_key_is_refused(tmp_path):
    path = write_with_final(tmp_path, {"configuration": [0.0, 0.0, 0.0], "velocity": 0.0})
    with pytest.raises(ConfigError, match=r"with_final.yaml: final.velocity = .*unknown key"):
        load_problem(path)


def test_yaml_error_names_file_and_key_and_exits_2(tmp_path, capsys):
    """An end off the path from YAML: exit status 2, one line FILE: final.configuration =
    VALUE: reason."""
    path = write_with_final(tmp_path, {"configuration": [0.0, 0.0, 0.0]})
    rc = main(["validate", str(path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert f"{path}: final.configuration = [0.0, 0.0, 0.0]: its task value is" in err


def test_run_writes_the_end_into_result_json(tmp_path):
    """``ikopt run`` on a fixed-end YAML: result.json describes the end and reports its
    violation (max |q_N - q_T| <= END_TOL)."""
    data = yaml.safe_load(FIXED_START.read_text(encoding="utf-8"))
    q = [float(v) for v in other_end(FIXED_START)]
    data["final"] = {"configuration": q}
    path = tmp_path / "ends.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    planner = {"kind": "ibgkp", "first_dt": 0.1, "final_dt": 0.05, "n_runs": 4, "candidates": 60}
    run = tmp_path / "run.yaml"
    doc = {"problem": str(path), "planner": planner, "output": {"figures": False}}
    run.write_text(yaml.safe_dump(doc), encoding="utf-8")
    assert main(["run", str(run), "--out", str(tmp_path / "out")]) == 0
    result = json.loads((tmp_path / "out" / "result.json").read_text(encoding="utf-8"))
    assert result["problem"]["final"] == {"configuration": q}
    assert result["metrics"]["limit_violations"]["final_configuration"] <= END_TOL


# -- transcription -----------------------------------------------------------------------------
@pytest.mark.parametrize("derivatives", ["structured", "casadi"])
def test_transcription_holds_the_end(derivatives):
    """One Ipopt solve from the free optimum (its last node elsewhere): q_N = q_T and the path
    tracked, by Pinocchio, in both derivative modes."""
    p = with_end(problem(VALID), other_end(VALID))
    free = free_optimum(VALID).trajectory
    trans = Transcription(p, 20, options=IpoptOptions(derivatives=derivatives))
    guess = np.array([np.interp(trans.t, free.t, free.q[:, j]) for j in range(3)]).T
    out = trans.solve(guess)
    assert out.converged, out.status
    assert np.max(np.abs(out.Q[-1] - p.final.configuration)) <= END_TOL
    traj = JointTrajectory.from_positions(trans.t, out.Q)
    assert node_tracking(p, traj) <= TRACK_TOL


def test_end_off_the_path_within_the_check_solves_cleanly():
    """An end configuration 5e-7 m off the path's end (inside the problem's 1e-6 check) is held
    exactly and the NLP converges to Solve_Succeeded: the fixed last node carries no tracking
    row (with one, Ipopt had to meet the given configuration's own error and ran to its
    iteration limit at 1.6e-7 m). The other nodes track to 1e-8 (Pinocchio)."""
    base = problem(VALID)
    q_end = np.array(other_end(VALID))
    q_off = q_end + 5e-7 * np.array([1.0, 0.0, 0.0]) / 0.4  # ~5e-7 m at the tip (~0.4 m arm)
    off = float(np.linalg.norm(ee_positions(base.robot, q_off[None])[0] - base.task.end_value))
    assert 1e-7 < off < 1e-6, off
    p = with_end(base, q_off)
    free = free_optimum(VALID).trajectory
    trans = Transcription(p, 20)
    guess = np.array([np.interp(trans.t, free.t, free.q[:, j]) for j in range(3)]).T
    out = trans.solve(guess)
    assert out.status == "Solve_Succeeded", out.status
    assert np.max(np.abs(out.Q[-1] - q_off)) <= END_TOL
    traj = JointTrajectory.from_positions(trans.t, out.Q)
    ref = p.task.reference(traj.t).value
    inner = np.linalg.norm(ee_positions(p.robot, traj.q) - ref, axis=1)[:-1]
    assert np.max(inner) <= TRACK_TOL


def test_derivative_modes_agree_on_the_fixed_end_optimum():
    p = with_end(problem(VALID), other_end(VALID))
    free = free_optimum(VALID).trajectory
    objectives = []
    for derivatives in ("structured", "casadi"):
        trans = Transcription(p, 20, options=IpoptOptions(derivatives=derivatives))
        guess = np.array([np.interp(trans.t, free.t, free.q[:, j]) for j in range(3)]).T
        objectives.append(trans.solve(guess).objective)
    assert abs(objectives[0] - objectives[1]) <= COST_RTOL * abs(objectives[1])


# -- IBGKP -------------------------------------------------------------------------------------
#: SMALL with 12 runs: on the fixed-ends line 6 clipped (or 3 + 3) runs end only in optima
#: whose motion jumps between two nodes (0.2235 J s with a 1.32 rad step, 0.437 J s; reported
#: discontinuous), 12 find the real optimum (0.0451 J s) with every guess
ENDS = dataclasses.replace(SMALL, n_runs=12)


@functools.cache
def both_fixed(guess: EndGuess = EndGuess.CLIP):
    """IBGKP on the fixed-start line with its end fixed away from the free optimum's end."""
    p = with_end(problem(FIXED_START), other_end(FIXED_START))
    return p, IbgkpPlanner(dataclasses.replace(ENDS, end_guess=guess), seed=0).solve(p)


@pytest.mark.parametrize("guess", list(EndGuess))
def test_ibgkp_holds_both_ends(guess):
    p, res = both_fixed(guess)
    q = res.trajectory.q
    assert res.success, res.message
    assert res.evaluation.continuity.ok()
    assert np.max(np.abs(q[0] - p.initial.configuration)) <= END_TOL
    assert np.max(np.abs(q[-1] - p.final.configuration)) <= END_TOL


def test_ibgkp_fixed_end_tracks_the_path():
    p, res = both_fixed()
    assert node_tracking(p, res.trajectory) <= TRACK_TOL


def test_fixed_end_costs_no_less_than_a_free_end():
    """The free end's optimum is feasible for no fixed end but its own: a fixed end elsewhere
    cannot do better (Pinocchio's evaluation of both)."""
    _, res = both_fixed()
    free = free_optimum(FIXED_START)
    assert res.evaluation.objective >= free.evaluation.objective * (1 - COST_RTOL)


def test_end_at_the_free_optimum_finds_that_optimum():
    """Fixing the end at the free optimum's own end finds that optimum again (same
    objective)."""
    free = free_optimum(FIXED_START)
    res = IbgkpPlanner(SMALL, seed=0).solve(with_end(problem(FIXED_START), free.trajectory.q[-1]))
    assert abs(res.evaluation.objective - free.evaluation.objective) <= COST_RTOL * abs(
        free.evaluation.objective
    )


def test_ibgkp_holds_a_pose_tasks_end():
    """The Panda's pose line with both ends fixed (problems/electrical/
    panda_pose_line_fixed_ends.yaml, minimising kinetic energy on one 13-interval level): both
    ends held and the pose tracked at every node, position [m] and orientation [rad] by
    Pinocchio's frame placements."""
    p = load_problem(PANDA_ENDS)
    p = dataclasses.replace(p, costs=((1.0, KineticEnergy()),))
    settings = IbgkpSettings(levels=(13,), initial_configurations=1, n_runs=4, processes=1)
    res = IbgkpPlanner(settings, seed=0).solve(p)
    q = res.trajectory.q
    assert res.success, res.message
    assert np.max(np.abs(q[-1] - p.final.configuration)) <= END_TOL
    assert np.max(np.abs(q[0] - p.initial.configuration)) <= END_TOL
    reference = p.task.reference(res.trajectory.t).value  # position (3), R row by row (9)
    for k, qk in enumerate(q):
        M = p.robot.frame_placement(qk, p.task.frame)
        assert np.linalg.norm(M.translation - reference[k, :3]) <= TRACK_TOL
        R_ref = reference[k, 3:].reshape(3, 3)
        assert np.linalg.norm(pin.log3(R_ref.T @ M.rotation)) <= TRACK_TOL


def test_evaluation_reports_the_end_violation():
    """``final_configuration`` is max |q_N - q_T| [rad] of any trajectory: the free optimum
    evaluated against another end."""
    p = with_end(problem(FIXED_START), other_end(FIXED_START))
    traj = free_optimum(FIXED_START).trajectory
    expected = float(np.max(np.abs(traj.q[-1] - np.array(other_end(FIXED_START)))))
    assert evaluate(p, traj).violations["final_configuration"] == pytest.approx(expected, 1e-15)


def test_pareto_point_holds_the_end():
    """An epsilon-constraint point (min KE with the torque integral bounded halfway between
    the anchors) keeps q_N = q_T and the bound."""
    p = with_end(problem(FIXED_START), other_end(FIXED_START))
    bi = IbgkpBiObjective(p, (KineticEnergy(), SquaredTorque()), ENDS, seed=0)
    a0, a1 = bi.minimise(0), bi.minimise(1)
    bound = 0.5 * (a0.f[1] + a1.f[1])
    point = bi.minimise(0, bound=bound)
    assert point.feasible and point.f[1] <= bound + 1e-6
    assert np.max(np.abs(point.payload.q[-1] - p.final.configuration)) <= END_TOL


# -- the candidates' blend ---------------------------------------------------------------------
def test_blend_keeps_the_start_and_lands_on_the_end():
    p = with_end(problem(VALID), other_end(VALID))
    Q = free_optimum(VALID).trajectory.q[None, ::10]
    B = blend_to_end(p, Q)
    np.testing.assert_array_equal(B[:, 0], Q[:, 0])
    np.testing.assert_allclose(B[:, -1], p.final.configuration[None], atol=1e-15)


def test_projection_puts_the_blend_on_the_path():
    p = with_end(problem(VALID), other_end(VALID))
    traj = free_optimum(VALID).trajectory
    t, Q = traj.t[::10], traj.q[None, ::10]
    P = project_onto_path(p, blend_to_end(p, Q), t)
    err = np.linalg.norm(ee_positions(p.robot, P[0]) - p.task.reference(t).value, axis=1)
    assert np.max(err) <= 1e-10


# -- planners that cannot hold it ----------------------------------------------------------------
def test_local_planner_refuses_a_fixed_end():
    p = with_end(problem(VALID), other_end(VALID))
    with pytest.raises(ProblemError, match=r"final.configuration = .*lmke cannot hold a fixed "
                       r"end configuration; use ibgkp"):  # fmt: skip
        LocalPlanner(LocalSettings(method=MethodKind.LMKE)).solve(p)


def test_variational_planner_refuses_a_fixed_end():
    p = with_end(problem(VALID), other_end(VALID))
    with pytest.raises(ProblemError, match=r"variational method cannot hold a fixed end"):
        VariationalPlanner().solve(p)
