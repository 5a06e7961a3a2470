"""Free timing along the path (ikopt.problem.timing, ikopt.task.path, ikopt.transcription.timed):
the geometric path against the task's own reference and finite differences, the free-timing
optimum against the fixed-law one from the same start, node tracking of p(s_k) against the line's
own formula with Pinocchio's forward kinematics, monotone s, the bounds, YAML and IBGKP."""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ikopt.config.problem import load_problem
from ikopt.errors import ConfigError, ProblemError
from ikopt.evaluation import JointTrajectory, evaluate
from ikopt.planners.ibgkp import IbgkpPlanner, IbgkpSettings
from ikopt.problem.timing import FixedTiming, FreeTiming
from ikopt.task import Circle, Line, PlanarTask, PositionTask, SmoothProfile
from ikopt.task.path import GeometricPath
from ikopt.task.projection import project
from ikopt.transcription.nlp import Transcription
from ikopt.transcription.timed import TimedTranscription
from tests.helpers import PROBLEMS

VALID = PROBLEMS / "validation_line.yaml"
PANDA_POSE = PROBLEMS / "spatial" / "panda_pose_line.yaml"
PANDA_CIRCLE = PROBLEMS / "spatial" / "panda_pose_circle.yaml"
CYCLIC = PROBLEMS / "global" / "case_1e.yaml"
TRACK_TOL = 1e-8  # [m] node tracking, Pinocchio's forward kinematics
MONOTONE_TOL = 1e-12  # [m] s_k - s_{k-1} >= -this
BOUND_TOL = 1e-8  # [m/s], [m/s^2] the speed and acceleration bounds
COST_TOL = 1e-12  # [J s] free timing's optimum at most the fixed law's plus this
SMALL = IbgkpSettings(first_dt=0.1, final_dt=0.025, initial_configurations=8, n_runs=6,
                      candidates=100, processes=1)  # fmt: skip


@functools.cache
def problem(path):
    return load_problem(path)


@functools.cache
def fixed_optimum(path, intervals: int):
    """The fixed-law optimum from one redundancy start: the seed configuration carried along
    the path by Gauss-Newton projection, then Ipopt on the fixed law."""
    p = problem(path)
    trans = Transcription(p, intervals)
    Q, q = [], p.seed_configuration
    for x in trans.x_ref.T:
        q, _ = project(p.robot, p.task, q, x)
        Q.append(q)
    out = trans.solve(np.array(Q))
    assert out.converged, out.status
    return out


@functools.cache
def free_optimum(path, intervals: int, timing: FreeTiming):
    """The free-timing optimum warm-started from :func:`fixed_optimum` (s_k on the fixed law)."""
    trans = TimedTranscription(problem(path), intervals, timing=timing)
    out = trans.solve(fixed_optimum(path, intervals).Q)
    assert out.converged, out.status
    return trans, out


# -- the geometric path ---------------------------------------------------------------------------
def _tasks():
    line = Line(np.array([0.4, 0.1]), np.array([0.6, 0.8]), SmoothProfile(0.3, 1.2))
    circle = Circle(np.array([0.5, 0.0]), np.array([0.35, 0.05]),
                    SmoothProfile(np.pi * 2 * np.hypot(0.15, 0.05), 2.0))  # fmt: skip
    return {
        "line": PositionTask(line, axes=(0, 1)),
        "circle": PositionTask(circle, axes=(0, 1)),
        "planar_turn": PlanarTask(line, yaw_start=0.2, yaw_end=1.1),
        "pose_circle": problem(PANDA_CIRCLE).task,
    }


@pytest.mark.parametrize("name", ["line", "circle", "planar_turn", "pose_circle"])
def test_geometric_path_on_the_fixed_law_is_the_reference(name):
    """p(s(t)) at the task's own law s(t) is the task's reference at t (values to 1e-12)."""
    task = _tasks()[name]
    path = GeometricPath(task)
    t = np.linspace(0.0, task.duration, 37)
    s = path.fixed_law(t)[0]
    np.testing.assert_allclose(path.values(s), task.reference(t).value, atol=1e-12)
    np.testing.assert_allclose(np.asarray(path.function.map(len(s))(s[None])).T,
                               task.reference(t).value, atol=1e-12)  # fmt: skip


@pytest.mark.parametrize("name", ["line", "circle", "pose_circle"])
def test_geometric_path_derivative_is_exact(name):
    """CasADi's dp/ds against central finite differences of the numeric path (h = 1e-6)."""
    path = GeometricPath(_tasks()[name])
    s = ca.SX.sym("s")
    dp = ca.Function("dp", [s], [ca.jacobian(path.function(s), s)])
    h = 1e-6
    for si in np.linspace(0.1, 0.9, 5) * path.length:
        fd = (path.values(si + h) - path.values(si - h))[0] / (2 * h)
        np.testing.assert_allclose(np.asarray(dp(si)).ravel(), fd, atol=1e-8)


def test_line_arc_length_is_unit_speed():
    """On a line, |dp/ds| = 1 and p(L) is the line's end (arc length)."""
    task = _tasks()["line"]
    path = GeometricPath(task)
    assert path.unit == "m" and path.length == pytest.approx(0.3, abs=1e-15)
    np.testing.assert_allclose(path.values(path.length)[0], task.trajectory.end, atol=1e-15)
    step = path.values(0.2)[0] - path.values(0.1)[0]
    assert np.linalg.norm(step) == pytest.approx(0.1, abs=1e-14)


# -- the free-timing NLP ------------------------------------------------------------------------
@pytest.mark.parametrize("rest", [False, True])
def test_free_timing_at_most_fixed_law_validation_line(rest):
    """With T fixed, the free-timing optimum is at most the fixed law's from the same start (on
    the validation line the drop is large: more than 10 %; the fixed law is feasible for it,
    exactly without the rest at the end, to O(dt^4) with it)."""
    fixed = fixed_optimum(VALID, 100)
    _, free = free_optimum(VALID, 100, FreeTiming(rest=rest))
    assert free.objective <= fixed.objective + COST_TOL
    assert free.objective < 0.9 * fixed.objective


@pytest.mark.parametrize(
    "path, intervals",
    [(VALID, 100), pytest.param(PANDA_POSE, 10, marks=pytest.mark.slow),
     pytest.param(PANDA_POSE, 40, marks=pytest.mark.slow)],  # Panda: see below
)
def test_free_timing_tracks_the_curve_and_is_monotone(path, intervals):
    """Every node on p(s_k) to 1e-8 (Pinocchio's forward kinematics against the line's own
    start + s u), s monotone from 0 to L, the rest at the end kept (s_{N-1} = L)."""
    trans, free = free_optimum(path, intervals, FreeTiming())
    p = problem(path)
    line = p.task.trajectory
    s = free.timing
    x = p.task.values(p.robot, free.Q)
    expected = line.start + s[:, None] * line.direction
    assert np.max(np.linalg.norm(x[:, :3] - expected, axis=1)) <= TRACK_TOL
    if p.task.orientation_rows:  # the pose line holds the start orientation
        R = x[:, 3:].reshape(-1, 3, 3)
        R0 = p.task.start_value[3:].reshape(3, 3)
        assert np.max(np.abs(R - R0)) <= TRACK_TOL
    assert s[0] == 0.0 and s[-1] == pytest.approx(line.length, abs=1e-15)
    assert np.min(np.diff(s)) >= -MONOTONE_TOL
    assert s[-2] == pytest.approx(line.length, abs=1e-12)
    # the evaluation (Pinocchio) agrees through the trajectory's path parameters
    traj = JointTrajectory.from_positions(trans.t, free.Q, p.initial.zero_velocity)
    ev = evaluate(p, dataclasses.replace(traj, path_parameter=s))
    assert ev.tracking_error.max() <= TRACK_TOL
    assert ev.objective == pytest.approx(free.objective, rel=1e-9)


@pytest.mark.slow  # cold, the Panda's fixed-law and free-timing node functions: 20-90 s here
def test_free_timing_at_most_fixed_law_panda_pose_line_coarse():
    """The Panda pose line on a coarse grid (10 intervals): free timing's optimum
    at most the fixed law's from the same start and more than 10 % lower (28 % measured), within
    the limits (the solver's violation and the evaluation's worst limit excess)."""
    fixed = fixed_optimum(PANDA_POSE, 10)
    trans, free = free_optimum(PANDA_POSE, 10, FreeTiming())
    assert free.objective <= fixed.objective + COST_TOL
    assert free.objective < 0.9 * fixed.objective
    assert free.violation <= 1e-8
    p = problem(PANDA_POSE)
    traj = JointTrajectory.from_positions(trans.t, free.Q, p.initial.zero_velocity)
    ev = evaluate(p, dataclasses.replace(traj, path_parameter=free.timing))
    assert max(ev.violations.values()) <= 1e-6


@pytest.mark.slow  # a cold cache compiles the Panda's free-timing node function (about 9 s)
def test_free_timing_at_most_fixed_law_panda_pose_line():
    """The Panda pose line (one degree of redundancy, velocity and torque limits): free timing's
    optimum at most the fixed law's from the same start, within the limits."""
    fixed = fixed_optimum(PANDA_POSE, 40)
    _, free = free_optimum(PANDA_POSE, 40, FreeTiming())
    assert free.objective <= fixed.objective + COST_TOL
    assert free.objective < 0.9 * fixed.objective
    assert free.violation <= 1e-8


def test_speed_and_acceleration_bounds_hold():
    """With a path speed bound under the free optimum's peak and an acceleration bound, the
    rates stay within them and the speed bound is active."""
    _, unbounded = free_optimum(VALID, 100, FreeTiming())
    trans0 = TimedTranscription(problem(VALID), 100, timing=FreeTiming())
    peak = trans0.rates(unbounded.timing).max()
    timing = FreeTiming(max_speed=0.95 * peak, max_acceleration=5.0)
    trans, out = free_optimum(VALID, 100, timing)
    r = trans.rates(out.timing)
    a = np.diff(r) / trans.dt
    assert r.max() <= timing.max_speed + BOUND_TOL
    assert r.max() >= timing.max_speed - 1e-6
    assert np.abs(a).max() <= timing.max_acceleration + BOUND_TOL
    assert out.objective >= unbounded.objective - COST_TOL  # bounds cannot lower the optimum


def test_fixed_timing_is_the_default_and_leaves_the_description():
    p = problem(VALID)
    assert p.timing == FixedTiming()
    assert "timing" not in p.describe()
    free = dataclasses.replace(p, timing=FreeTiming(max_speed=1.0))
    assert free.describe()["timing"]["max_speed"] == 1.0


def test_cyclic_problem_refuses_rest():
    p = problem(CYCLIC)
    with pytest.raises(ProblemError, match=r"timing\.rest = True: a cyclic problem"):
        dataclasses.replace(p, timing=FreeTiming(rest=True))


@pytest.mark.parametrize("kwargs, key", [({"max_speed": -1.0}, "max_speed"),
                                         ({"max_acceleration": float("nan")}, "max_acceleration"),
                                         ({"rest": "yes"}, "rest")])  # fmt: skip
def test_free_timing_refuses_bad_arguments(kwargs, key):
    with pytest.raises(ProblemError, match=rf"^FreeTiming: {key} = "):
        FreeTiming(**kwargs)


# -- YAML -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "timing, message",
    [
        ("{kind: fixed, max_speed: 1}", r"timing\.max_speed = 1\.0: only with timing\.kind: free"),
        ("{kind: slow}", r"timing\.kind = 'slow': expected one of fixed, free"),
        ("{kind: free, max_acceleration: 0}", r"timing\.max_acceleration = 0: must be positive"),
        ("{kind: free, speed: 1}", r"timing\.speed = 1: unknown key"),
    ],
)
def test_yaml_timing_errors_are_one_line(tmp_path, timing, message):
    path = tmp_path / "p.yaml"
    path.write_text(VALID.read_text() + f"\ntiming: {timing}\n")
    with pytest.raises(ConfigError, match=message) as info:
        load_problem(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)


def test_yaml_free_timing(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(VALID.read_text() + "\ntiming: {kind: free, rest: false, max_speed: 0.7}\n")
    assert load_problem(path).timing == FreeTiming(rest=False, max_speed=0.7)


# -- IBGKP --------------------------------------------------------------------------------------
@functools.cache
def ibgkp_free():
    return IbgkpPlanner(SMALL, seed=0).solve(dataclasses.replace(problem(VALID),
                                                                 timing=FreeTiming()))  # fmt: skip


def test_ibgkp_frees_the_timing_in_the_final_refinement():
    """IBGKP on the validation line with free timing: the best optimum at most its own fixed-law
    optimum, the reported timing monotone on the final grid, tracked to 1e-8 (the evaluation)."""
    result = ibgkp_free()
    timing = result.details["timing"]
    assert result.evaluation.objective <= timing["fixed_law_objective"] + COST_TOL
    assert result.evaluation.objective < 0.9 * timing["fixed_law_objective"]
    assert result.evaluation.tracking_error.max() <= TRACK_TOL
    s = np.array(timing["s"])
    assert len(s) == len(result.trajectory.t) == 41
    assert np.min(np.diff(s)) >= -MONOTONE_TOL
    np.testing.assert_allclose(result.trajectory.path_parameter, s, atol=0)
    assert timing["duration_s"] == 1.0 and timing["parameter_unit"] == "m"


def test_result_folder_keeps_the_timing(tmp_path):
    """A free-timing result folder: timing.png written, result.json's timing, and the optima
    read back with their path parameters, so that re-evaluating them tracks to 1e-8 again."""
    from ikopt.report.writer import write_result
    from ikopt.results.folder import load_result_folder

    result = ibgkp_free()
    out = write_result(tmp_path / "out", result, result.problem, {}, with_figures=True)
    assert (out / "timing.png").is_file() and (out / "energy.png").is_file()
    folder = load_result_folder(out, rebuild=False)
    assert folder.document["details"]["timing"]["s"] == result.details["timing"]["s"]
    for saved, kept in zip(folder.trajectories, result.optima, strict=True):
        np.testing.assert_array_equal(saved.path_parameter, kept.path_parameter)
        assert evaluate(result.problem, saved).tracking_error.max() <= TRACK_TOL


@pytest.mark.parametrize("kind", ["local", "variational"])
def test_planners_on_the_fixed_law_refuse_free_timing(kind):
    """A planner that follows the task's own law refuses a free timing in one line, naming the
    problem's file and the key, before any work."""
    from ikopt.planners import make_planner
    from ikopt.planners.local import LocalSettings

    settings = LocalSettings(method="lsv") if kind == "local" else None
    p = dataclasses.replace(problem(VALID), timing=FreeTiming())
    with pytest.raises(ProblemError, match=rf"validation_line\.yaml: timing\.kind = 'free': "
                       rf"planner {kind} follows the task's own time law"):  # fmt: skip
        make_planner(kind, settings).solve(p)


def test_export_checks_the_tracking_against_the_optimised_timing(tmp_path):
    """`ikopt export` of a free-timing folder compares the resampled motion with p(s(t)), s(t)
    the monotone cubic through the nodes' s_k: at the nodes (every 8th sample at 320 Hz on the
    0.025 s grid) the error is the plan's own (<= 1e-8); against the task's own law it would be
    centimetres."""
    from ikopt.report.writer import write_result
    from ikopt.results.export import export_result

    result = ibgkp_free()
    out = write_result(tmp_path / "out", result, result.problem, {}, with_figures=False)
    exported = export_result(out, rate=320.0, problem=result.problem)
    nodes = exported.t[::8][: len(result.trajectory.t)]
    np.testing.assert_allclose(nodes, result.trajectory.t, atol=1e-12)
    task, robot = result.problem.task, result.problem.robot
    line = task.trajectory
    s = result.trajectory.path_parameter
    x = task.values(robot, exported.q[::8][: len(s)])
    assert np.max(np.linalg.norm(x - (line.start + s[:, None] * line.direction), axis=1)) <= 1e-8
    check = next(c for c in exported.checks if c.quantity == "tracking_position")
    fixed_law = task.tracking_norm(task.difference(task.reference(exported.t).value,
                                                   task.values(robot, exported.q)))  # fmt: skip
    assert check.value < 0.1 * fixed_law.max()


@pytest.mark.parametrize("timing", [FreeTiming(), FreeTiming(rest=False),
                                    FreeTiming(max_speed=0.6, max_acceleration=5.0)])  # fmt: skip
def test_structured_derivatives_match_casadi(timing):
    """The per-node assembled derivatives (the default) and CasADi's of the whole graph reach the
    same free-timing optimum from the same start (objective to 1e-10 relative, s to 1e-7 m)."""
    from ikopt.transcription.nlp import IpoptOptions

    start = fixed_optimum(VALID, 100).Q
    outs = [TimedTranscription(problem(VALID), 100, timing=timing,
                               options=IpoptOptions(derivatives=d)).solve(start)
            for d in ("structured", "casadi")]  # fmt: skip
    assert all(o.converged for o in outs)
    assert outs[0].objective == pytest.approx(outs[1].objective, rel=1e-10)
    np.testing.assert_allclose(outs[0].timing, outs[1].timing, atol=1e-7)


# -- the timing in the evaluation, result.json and the export ----------------------------------
def test_evaluation_reports_the_free_timing_with_units():
    """A free-timing plan's evaluation says so: T [s], s at the node times, ds/dt (the backward
    differences of s, zero at the start at rest) with their units; a fixed-law plan's has no
    timing entry."""
    result = ibgkp_free()
    timing = result.evaluation.summary()["timing"]
    s, t = result.trajectory.path_parameter, result.trajectory.t
    assert timing["kind"] == "free" and timing["duration_s"] == pytest.approx(1.0, abs=1e-15)
    assert timing["units"] == {"t": "s", "s": "m", "rate": "m/s", "duration": "s"}
    np.testing.assert_array_equal(timing["s"], s)
    np.testing.assert_array_equal(timing["t_s"], t)
    expected = np.concatenate([[0.0], np.diff(s) / np.diff(t)])
    np.testing.assert_allclose(timing["rate"], expected, rtol=1e-12, atol=1e-12)
    fixed = evaluate(problem(VALID), JointTrajectory.from_positions(t, result.trajectory.q, True))
    assert "timing" not in fixed.summary()


def test_result_json_carries_the_timing(tmp_path):
    """result.json's metrics carry s(t), its rate and T with units (read back from the file)."""
    import json

    from ikopt.report.writer import write_result

    result = ibgkp_free()
    out = write_result(tmp_path / "out", result, result.problem, {}, with_figures=False,
                       with_view=False)  # fmt: skip
    doc = json.loads((out / "result.json").read_text())
    timing = doc["metrics"]["timing"]
    assert timing["units"]["rate"] == "m/s" and timing["duration_s"] == 1.0
    np.testing.assert_array_equal(timing["s"], result.trajectory.path_parameter)
    assert len(timing["rate"]) == len(timing["t_s"]) == 41


@functools.cache
def exported_free(rate: float):
    import tempfile

    from ikopt.report.writer import write_result
    from ikopt.results.export import export_result

    result = ibgkp_free()
    out = write_result(Path(tempfile.mkdtemp()) / "out", result, result.problem, {},
                       with_figures=False, with_view=False)  # fmt: skip
    return out, export_result(out, rate=rate, problem=result.problem)


def test_export_samples_the_optimised_timing():
    """`ikopt export` of a free-timing optimum samples s(t) and ds/dt: through every node's s_k
    (every 8th sample at 320 Hz on the 0.025 s grid, to 1e-12 m), monotone, zero path speed at
    both ends (the motion ends at rest), and ds/dt the derivative of s (Simpson's rule of the
    rate, exact on each node interval's cubic, against the steps of s, to 1e-12 m)."""
    result = ibgkp_free()
    _, exported = exported_free(320.0)
    s, rate = exported.path_parameter, exported.path_rate
    np.testing.assert_allclose(s[::8][: len(result.trajectory.t)], result.trajectory.path_parameter,
                               atol=1e-12)  # fmt: skip
    assert np.min(np.diff(s)) >= -MONOTONE_TOL
    assert exported.ends_at_rest
    assert rate[0] == pytest.approx(0.0, abs=1e-12) and rate[-1] == pytest.approx(0.0, abs=1e-12)
    # ds/dt integrates to s: Simpson's rule over samples k, k+1, k+2 (k even: inside one node
    # interval, where s is one cubic and its rate a quadratic, so the rule is exact)
    h = np.diff(exported.t)[0]
    simpson = 2 * h / 6 * (rate[:-2:2] + 4 * rate[1:-1:2] + rate[2::2])
    np.testing.assert_allclose(simpson, s[2::2] - s[:-2:2], atol=1e-12)
    assert exported.report()["timing"]["kind"] == "free"


def test_export_files_have_the_timing_columns_with_units(tmp_path):
    """trajectory.csv ends with ``s [m]`` and ``ds/dt [m/s]`` holding the sampled timing; a
    fixed-law export has no such column."""
    import csv

    from ikopt.results.export import csv_header, write_export

    _, exported = exported_free(320.0)
    folder = write_export(exported, tmp_path / "export")
    with (folder / "trajectory.csv").open() as stream:
        rows = list(csv.reader(stream))
    assert rows[0][-2:] == ["s [m]", "ds/dt [m/s]"]
    table = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(table[:, -2], exported.path_parameter)
    np.testing.assert_array_equal(table[:, -1], exported.path_rate)
    fixed = dataclasses.replace(exported, path_parameter=None, path_rate=None, path_unit="")
    assert not any(h.startswith(("s [", "ds/dt")) for h in csv_header(fixed))
