"""The free and bounded duration modes and minimum time (ikopt.problem.timing, the free duration of
ikopt.transcription.timed, ikopt.transcription.frozen, ikopt.minimum_time): the bounded mode
against the fixed duration at its bound, minimum time against feasible fixed durations, node
tracking with Pinocchio's forward kinematics, the limits by the evaluation on the optimised
timing, the objective against the evaluation's integral, an analytic frozen minimum time, TOPP-RA
when it is installed, the jerk bound against the positions' third differences, YAML and the
planners."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

import ikopt
from ikopt.config.problem import load_problem
from ikopt.errors import ConfigError, ProblemError
from ikopt.evaluation import JointTrajectory, evaluate
from ikopt.planners.minimum_time import minimum_time
from ikopt.problem.timing import FreeTiming
from ikopt.task.projection import project
from ikopt.transcription.frozen import FrozenTimeTranscription, JointPath
from ikopt.transcription.nlp import Transcription
from ikopt.transcription.timed import TimedTranscription
from tests.helpers import PROBLEMS

VALID = PROBLEMS / "validation_line.yaml"
N = 30  # intervals of the small NLPs
TRACK_TOL = 1e-8  # [m] node tracking
LIMIT_TOL = 1e-6  # [rad/s], [N m] limits on the optimised timing
VELOCITY = 2.0  # [rad/s] the validation line's velocity bound here
TORQUE = (1.0, 0.5, 0.2)  # [N m]


@functools.cache
def base():
    return load_problem(VALID)


@functools.cache
def limited(torque: bool = False):
    """The validation line with |qd| <= 2 rad/s (and the torque bound)."""
    limits = [ikopt.JointVelocityLimit(np.full(3, VELOCITY))]
    if torque:
        limits.append(ikopt.JointTorqueLimit(np.array(TORQUE)))
    return dataclasses.replace(base(), constraints=(*base().constraints, *limits))


def with_duration(tmp_path, duration: float):
    """The validation line with the task's duration ``duration`` [s] (its own file)."""
    text = VALID.read_text().replace("duration: 1.0", f"duration: {duration}")
    assert f"duration: {duration}" in text
    path = tmp_path / f"line_{duration}.yaml"
    path.write_text(text)
    return load_problem(path)


@functools.cache
def fixed_start(intervals: int = N):
    """The fixed-law kinetic-energy optimum of the validation line from its seed (T = 1 s)."""
    p = base()
    trans = Transcription(p, intervals)
    Q, q = [], p.seed_configuration
    for x in trans.x_ref.T:
        q, _ = project(p.robot, p.task, q, x)
        Q.append(q)
    out = trans.solve(np.array(Q))
    assert out.converged, out.status
    return out.Q


@functools.cache
def min_time(intervals: int = N):
    trans = TimedTranscription(limited(), intervals,
                               timing=FreeTiming(duration="free", objective="time"))  # fmt: skip
    out = trans.solve(fixed_start(intervals))
    assert out.converged, out.status
    return trans, out


def trajectory(out, problem):
    t = np.linspace(0.0, out.duration, len(out.Q))
    traj = JointTrajectory.from_positions(t, out.Q, problem.initial.zero_velocity)
    return dataclasses.replace(traj, path_parameter=out.timing)


def test_bounded_duration_keeps_its_bound_and_costs_at_most_the_fixed_duration(tmp_path):
    """Cost subject to T <= 1.3 s (the task's 1 s the guess): T <= 1.3 s, and its optimum at
    most the fixed-duration free timing's with the task at 1.3 s from the same positions (the
    kinetic energy falls with T: the bound is reached)."""
    bounded = TimedTranscription(base(), N, timing=FreeTiming(duration="free", max_duration=1.3))
    out = bounded.solve(fixed_start())
    fixed = TimedTranscription(with_duration(tmp_path, 1.3), N, timing=FreeTiming())
    ref = fixed.solve(fixed_start())
    assert out.converged and ref.converged
    assert out.duration <= 1.3 + 1e-12
    assert out.duration == pytest.approx(1.3, abs=1e-6)
    assert out.objective <= ref.objective * (1 + 1e-9)


def test_minimum_time_is_below_every_feasible_fixed_duration(tmp_path):
    """Minimum T under |qd| <= 2 rad/s, and the fixed-duration free timing at the same limit for
    T in 0.5 .. 1.0 s: each duration whose NLP converged is at least T* (and 0.8 s does)."""
    _, out = min_time()
    feasible = []
    for T in (0.5, 0.6, 0.7, 0.8, 1.0):
        p = dataclasses.replace(with_duration(tmp_path, T), constraints=limited().constraints)
        fixed = TimedTranscription(p, N, timing=FreeTiming()).solve(fixed_start())
        if fixed.converged and fixed.violation <= 1e-8:
            feasible.append(T)
    assert 0.8 in feasible
    assert all(out.duration <= T for T in feasible)


def test_minimum_time_tracks_the_curve_is_monotone_and_keeps_the_limits():
    """Every node of the minimum-time solution on p(s_k) to 1e-8 m (Pinocchio's forward
    kinematics against the line's start + s u), s monotone from 0 to L, and the evaluation of
    its motion on its own node times within |qd| <= 2 rad/s to 1e-6 (the bound active)."""
    trans, out = min_time()
    p = limited()
    line = p.task.trajectory
    x = p.task.values(p.robot, out.Q)
    expected = line.start[:2] + out.timing[:, None] * line.direction[:2]
    assert np.max(np.linalg.norm(x[:, :2] - expected, axis=1)) <= TRACK_TOL
    assert np.min(np.diff(out.timing)) >= -1e-12
    assert out.timing[0] == 0.0 and out.timing[-1] == pytest.approx(trans.path.length, abs=1e-15)
    traj = trajectory(out, p)
    ev = evaluate(p, traj)
    assert max(ev.violations.values()) <= LIMIT_TOL
    assert np.max(np.abs(traj.qd)) == pytest.approx(VELOCITY, rel=1e-6)


@pytest.mark.parametrize("objective", ["cost", "cost_plus_time"])
def test_objective_is_the_evaluations_integral_at_the_optimised_duration(objective):
    """The rescaled transcription's objective equals the evaluation's kinetic-energy integral of
    the motion on its own node times (plus w T), to 1e-9 relative."""
    timing = (FreeTiming(duration="free", max_duration=1.4) if objective == "cost" else
              FreeTiming(duration="free", objective="cost_plus_time", time_weight=0.05))  # fmt: skip
    out = TimedTranscription(limited(), N, timing=timing).solve(fixed_start())
    assert out.converged
    ev = evaluate(limited(), trajectory(out, limited()))
    extra = 0.0 if objective == "cost" else 0.05 * out.duration
    assert out.objective == pytest.approx(ev.objective + extra, rel=1e-9)
    if objective == "cost_plus_time":  # w T against the kinetic energy: inside (T*, 1.4 s)
        assert min_time()[1].duration < out.duration < 1.4


def test_frozen_minimum_time_of_one_joint_at_its_velocity_bound():
    """A joint path moving joint 1 by d = 0.8 rad (the others fixed) under |qd| <= 2 rad/s:
    on N steps with qd_0 = 0 and the rest end's last step still, N - 1 steps move at most v dt
    each, so T = d N / (v (N - 1)) (d / v = 0.4 s as N grows)."""
    d, v, n = 0.8, VELOCITY, 40
    sigma = np.linspace(0.0, d, 6)
    Q = np.array([0.3, -1.0, 0.5]) + sigma[:, None] * np.array([1.0, 0.0, 0.0])
    out = FrozenTimeTranscription(limited(), JointPath(sigma, Q), n).solve(1.0)
    assert out.converged
    assert out.duration == pytest.approx(d * n / (v * (n - 1)), rel=1e-7)


def test_free_redundancy_minimum_time_is_at_most_the_frozen_one():
    """From the fixed-law optimum's joint path (velocity and torque bounds): the free-redundancy
    minimum time at most the frozen one (on the validation line far less), both within the
    limits to 1e-6 on their own timing, the free one on the path to 1e-8."""
    p = limited(torque=True)
    start = JointTrajectory.from_positions(np.linspace(0, 1, N + 1), fixed_start())
    frozen = minimum_time(p, start, "frozen")
    free = minimum_time(p, start, "free")
    assert frozen.converged and free.converged
    assert free.frozen_duration == pytest.approx(frozen.duration, rel=1e-12)
    assert free.duration <= frozen.duration * (1 + 1e-9)
    assert free.duration < 0.9 * frozen.duration
    for res in (frozen, free):
        assert max(res.evaluation.violations.values()) <= LIMIT_TOL
    assert free.evaluation.tracking_error.max() <= TRACK_TOL


def test_frozen_minimum_time_matches_toppra():
    """TOPP-RA's minimum time along the same spline under the same velocity and torque bounds
    (400 grid points, torque by interpolation) and ikopt's frozen one (100 time steps) within
    1 %."""
    pytest.importorskip("toppra")
    from scripts.bench.toppra_reference import toppra_minimum_time

    p = limited(torque=True)
    start = JointTrajectory.from_positions(np.linspace(0, 1, N + 1), fixed_start())
    ours = minimum_time(p, start, "frozen", intervals=100)
    from ikopt.planners.minimum_time import start_path

    theirs, _ = toppra_minimum_time(p, start_path(p, start), 400, "interpolation")
    assert ours.converged
    assert ours.duration == pytest.approx(theirs, rel=0.01)


def test_jerk_bound_holds_on_the_third_differences():
    """With max_jerk = 100 rad/s^3 (the unbounded optimum's jerk exceeds it) every interior
    third difference (q_{k+1} - 3 q_k + 3 q_{k-1} - q_{k-2}) / dt^3 stays within it (1e-6
    relative), in the minimum-time mode too."""
    J = 100.0

    def jerk(out):
        dt = (out.duration or 1.0) / N
        return np.abs(np.diff(out.Q, 3, axis=0) / dt**3).max()

    free = TimedTranscription(base(), N, timing=FreeTiming()).solve(fixed_start())
    assert jerk(free) > 2 * J
    for timing in (FreeTiming(max_jerk=J),
                   FreeTiming(duration="free", objective="time", max_jerk=J)):  # fmt: skip
        out = TimedTranscription(limited(), N, timing=timing).solve(fixed_start())
        assert out.converged, out.status
        assert jerk(out) <= J * (1 + 1e-6)


@pytest.mark.parametrize(
    "kwargs, key",
    [({"duration": "free"}, "max_duration"), ({"objective": "time"}, "objective"),
     ({"duration": "free", "objective": "cost_plus_time"}, "time_weight"),
     ({"duration": "fixed", "max_duration": 2.0}, "max_duration"),
     ({"duration": "sometimes"}, "duration"), ({"max_jerk": -1.0}, "max_jerk"),
     ({"duration": "free", "max_duration": 1e9}, "max_duration"),
     ({"redundancy": "frozen"}, "redundancy")],
)  # fmt: skip
def test_free_timing_refuses_bad_duration_modes(kwargs, key):
    """Each bad combination names its key."""
    with pytest.raises(ProblemError, match=rf"FreeTiming: {key} = "):
        FreeTiming(**kwargs)


@pytest.mark.parametrize(
    "timing, message",
    [("{kind: free, duration: free}", r"timing\.max_duration = None: duration: free with "
      "objective: cost needs max_duration"),
     ("{kind: fixed, objective: time}", r"timing\.objective = 'time': only with timing\.kind: "
      "free"),
     ("{kind: free, duration: free, objective: time, max_duration: 0}",
      r"timing\.max_duration = 0: must be at least 1e-06 s"),
     ("{kind: free, duration: free, objective: time, redundancy: fixed}",
      r"timing\.redundancy = 'fixed': expected one of"),
     ("{kind: free, objective: cost_plus_time, time_weight: 1}",
      r"timing\.objective = 'cost_plus_time': needs duration: free")],
)  # fmt: skip
def test_yaml_duration_errors_are_one_line(tmp_path, timing, message):
    """`FILE: timing.KEY = VALUE: reason`, one line, naming the file."""
    path = tmp_path / "p.yaml"
    path.write_text(VALID.read_text() + f"timing: {timing}\n")
    with pytest.raises(ConfigError, match=r"p\.yaml: " + message) as err:
        load_problem(path)
    assert "\n" not in str(err.value)


def test_nlp_planner_minimum_time_from_yaml(tmp_path):
    """`timing: {kind: free, duration: free, objective: time}` with the nlp planner: the result's
    trajectory on the optimised node times, its duration the transcription's minimum time, the
    limit kept; frozen: its joint path's (longer) minimum time."""
    from ikopt.planners.nlp import NlpPlanner, NlpSettings

    path = tmp_path / "p.yaml"
    path.write_text(VALID.read_text() + "constraints: {joint_velocity: 2.0}\n"
                    "timing: {kind: free, duration: free, objective: time}\n")  # fmt: skip
    p = load_problem(path)
    start = JointTrajectory.from_positions(np.linspace(0, 1, N + 1), fixed_start())
    results = {}
    for redundancy in ("free", "frozen"):
        q = dataclasses.replace(p, timing=dataclasses.replace(p.timing, redundancy=redundancy))
        planner = NlpPlanner(NlpSettings(dt=1.0 / N, trust_radius=None), start=start)
        res = planner.solve(q)
        timing = res.details["timing"]
        assert res.trajectory.t[-1] == pytest.approx(timing["duration_s"], abs=1e-12)
        assert max(res.evaluation.violations.values()) <= LIMIT_TOL
        results[redundancy] = timing["duration_s"]
    assert results["free"] == pytest.approx(min_time()[1].duration, rel=1e-6)
    assert results["free"] < results["frozen"]


@pytest.mark.parametrize(
    "path",
    [PROBLEMS / "global" / "case_1e.yaml",  # planar, cyclic
     pytest.param(PROBLEMS / "spatial" / "ur5_torch.yaml",  # position + axis, line
                  marks=pytest.mark.slow),
     pytest.param(PROBLEMS / "spatial" / "panda_pose_circle.yaml",  # pose, circle, cyclic
                  marks=pytest.mark.slow),
     pytest.param(PROBLEMS / "spatial" / "xarm7_waypoints.yaml",  # pose, waypoint spline
                  marks=pytest.mark.slow)],
)  # fmt: skip
def test_minimum_time_on_every_task_space_and_path_kind(path):
    """Free-redundancy minimum time from the fixed-law optimum (20 intervals): converged, below
    the task's duration (the fixed law is feasible at it), every node on the path to 1e-8 by the
    evaluation on the optimised timing and its limits kept to 1e-6."""
    p = load_problem(path)
    trans = Transcription(p, 20)
    Q, q = [], p.seed_configuration
    for x in trans.x_ref.T:
        q, _ = project(p.robot, p.task, q, x)
        Q.append(q)
    fixed = trans.solve(np.array(Q))
    assert fixed.converged
    start = JointTrajectory.from_positions(trans.t, fixed.Q, p.initial.zero_velocity,
                                           trans.cyclic)  # fmt: skip
    res = minimum_time(p, start, "free")
    assert res.converged, res.status
    assert res.duration < p.task.duration
    assert res.evaluation.tracking_error.max() <= TRACK_TOL
    assert max(res.evaluation.violations.values(), default=0.0) <= LIMIT_TOL


@pytest.mark.parametrize("redundancy", ["frozen", "free"])
def test_cli_run_plans_the_minimum_time(tmp_path, redundancy):
    """`ikopt run` of a config whose problem asks `timing: {kind: free, duration: free,
    objective: time, redundancy: ..., max_acceleration: 4.0}` (IBGKP on 10 and 40 intervals;
    the path acceleration bound keeps the stop gradual, so the motion stays on the path between
    the nodes: success, exit 0): result.json's
    timing on the optimised duration, which is the trajectory's last node time and below the
    task's 1.5 s, the velocity bound kept to 1e-6 (result.json's own violations, and the folder
    read back and evaluated again)."""
    import json

    import yaml

    from ikopt.cli import main

    problem = tmp_path / "p.yaml"
    problem.write_text(VALID.read_text().replace("duration: 1.0", "duration: 1.5")
                       + "constraints: {joint_velocity: 2.0}\n"
                       f"timing: {{kind: free, duration: free, objective: time, "
                       f"redundancy: {redundancy}, max_acceleration: 4.0}}\n")  # fmt: skip
    config = tmp_path / "run.yaml"
    config.write_text(yaml.safe_dump({
        "problem": str(problem), "seed": 0, "output": {"figures": False},
        "planner": {"kind": "ibgkp", "levels": [10, 40], "initial_configurations": 4,
                    "n_runs": 2, "processes": 1}}))  # fmt: skip
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out), "--no-figures"]) == 0
    doc = json.loads((out / "result.json").read_text())
    timing = doc["details"]["timing"]
    assert timing["mode"] == "free" and timing["objective"] == "time"
    assert timing["t_s"][-1] == pytest.approx(timing["duration_s"], abs=1e-12)
    assert timing["duration_s"] < 1.5
    assert doc["details"]["optima"][0]["duration_s"] == timing["duration_s"]
    violations = doc["metrics"]["limit_violations"]
    assert violations["joint_velocity"] <= LIMIT_TOL
    # read back (the problem rebuilt from its file): the saved motion on the optimised times,
    # re-evaluated within the limit and on the path
    from ikopt.results.folder import load_result_folder

    folder = load_result_folder(out)
    saved = folder.trajectories[0]
    assert saved.t[-1] == pytest.approx(timing["duration_s"], abs=1e-12)
    again = evaluate(folder.problem, saved)
    assert again.violations["joint_velocity"] <= LIMIT_TOL
    assert again.tracking_error.max() <= (TRACK_TOL if redundancy == "free" else 1e-3)


@pytest.mark.parametrize("timing", [FreeTiming(duration="free", objective="time", max_jerk=150.0),
                                    FreeTiming(duration="free", max_duration=1.3),
                                    FreeTiming(duration="free", objective="cost_plus_time",
                                               time_weight=0.05, max_acceleration=5.0)])  # fmt: skip
def test_free_duration_structured_derivatives_match_casadi(timing):
    """The per-node assembled derivatives (T one more node variable) and CasADi's of the whole
    graph reach the same optimum from the same start (objective to 1e-8 relative, T to 1e-8 s,
    s to 1e-6 m)."""
    from ikopt.transcription.nlp import IpoptOptions

    outs = [TimedTranscription(limited(), N, timing=timing,
                               options=IpoptOptions(derivatives=d)).solve(fixed_start())
            for d in ("structured", "casadi")]  # fmt: skip
    assert all(o.converged for o in outs)
    assert outs[0].objective == pytest.approx(outs[1].objective, rel=1e-8)
    assert outs[0].duration == pytest.approx(outs[1].duration, abs=1e-8)
    np.testing.assert_allclose(outs[0].timing, outs[1].timing, atol=1e-6)


def test_free_duration_rescales_the_lifted_clips_exactly(tmp_path):
    """The electrical energy (its braking clip lifted with slacks, :mod:`ikopt.transcription.nlp`)
    with the duration bounded at 1.3 s from a 1 s task: its optimum's objective is the
    fixed-duration transcription's of the task at 1.3 s at the same positions and path
    parameters (slacks tight there), to 1e-6 relative (the solve meets each slack row to
    Ipopt's 1e-10 J: 1.8e-7 here): the slacks in the normalised step's units and the rescaled
    integrand give the exact integral over T."""
    path = PROBLEMS / "electrical" / "validation_line.yaml"
    p = load_problem(path)
    other = tmp_path / "line_13.yaml"
    other.write_text(path.read_text().replace("duration: 1.0", "duration: 1.3"))
    trans = Transcription(p, N)
    Q, q = [], p.seed_configuration
    for x in trans.x_ref.T:
        q, _ = project(p.robot, p.task, q, x)
        Q.append(q)
    start = trans.solve(np.array(Q)).Q
    out = TimedTranscription(p, N, timing=FreeTiming(duration="free", max_duration=1.3)).solve(
        start
    )
    assert out.converged and out.duration == pytest.approx(1.3, abs=1e-9)
    fixed = TimedTranscription(load_problem(other), N, timing=FreeTiming())
    assert out.objective == pytest.approx(fixed.objective(out.Q, out.timing), rel=1e-6)


def test_frozen_minimum_time_on_a_closed_path_is_refused_before_planning():
    """A cyclic problem asking `redundancy: frozen` fails in one line naming the file and the
    key when the planner checks it (before any solve)."""
    from ikopt.planners.ibgkp import IbgkpPlanner, IbgkpSettings

    p = load_problem(PROBLEMS / "global" / "case_1e.yaml")
    p = dataclasses.replace(p, timing=FreeTiming(duration="free", objective="time",
                                                 redundancy="frozen"))  # fmt: skip
    with pytest.raises(ProblemError, match=r"case_1e\.yaml: timing\.redundancy = 'frozen': a "
                       "closed path has no frozen minimum time"):  # fmt: skip
        IbgkpPlanner(IbgkpSettings()).check_problem(p)


@pytest.mark.parametrize(
    "kwargs, message",
    [({"redundancy": "partly"}, r"minimum_time: redundancy = 'partly': expected one of"),
     ({"intervals": 2}, r"minimum_time: intervals = 2: expected an integer >= 3"),
     ({"start": np.zeros((4, 3))}, r"minimum_time: start = 'ndarray': expected a JointTrajectory")],
)  # fmt: skip
def test_minimum_time_refuses_bad_arguments(kwargs, message):
    """One line naming the argument and its value."""
    start = kwargs.pop("start", JointTrajectory.from_positions(np.linspace(0, 1, N + 1),
                                                               fixed_start()))  # fmt: skip
    with pytest.raises(ProblemError, match=message):
        minimum_time(limited(), start, **kwargs)
