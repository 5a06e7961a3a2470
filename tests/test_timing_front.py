"""The energy against cycle-time front (ikopt.studies.timing_front, its config and `ikopt
front`): the duration change against the task's own reference, a small front on the validation
line (free timing at most the fixed law's at every T, the kinetic energy falling with T, the
records kept and reused), the config's one-line errors."""

from __future__ import annotations

import dataclasses
import functools
import json

import numpy as np
import pytest

from ikopt.config.problem import load_problem
from ikopt.costs import KineticEnergy
from ikopt.errors import ConfigError, ProblemError
from ikopt.planners.ibgkp import IbgkpSettings
from ikopt.studies.timing_front import (
    FrontContext,
    expected_keys,
    open_store,
    point_key,
    timing_front,
    with_duration,
)
from tests.helpers import CONFIGS, PROBLEMS

VALID = PROBLEMS / "validation_line.yaml"
COST_TOL = 1e-9  # [J s] free timing at most the fixed law plus this
TINY = IbgkpSettings(levels=(5, 20), initial_configurations=4, n_runs=2, candidates=20,
                     processes=1)  # fmt: skip


@functools.cache
def problem():
    return load_problem(VALID)


def test_with_duration_scales_the_time_law():
    """At twice the duration, the reference at 2 t is the original's at t (values to 1e-12):
    the same path on the same profile stretched in time; the problem is otherwise unchanged."""
    p = problem()
    slow = with_duration(p, 2.0 * p.task.duration)
    assert slow.task.duration == pytest.approx(2.0 * p.task.duration, abs=1e-15)
    t = np.linspace(0.0, p.task.duration, 23)
    np.testing.assert_allclose(slow.task.reference(2.0 * t).value, p.task.reference(t).value,
                               atol=1e-12)  # fmt: skip
    assert slow.costs == p.costs and slow.constraints == p.constraints


def test_with_duration_refuses_a_waypoint_path():
    p = load_problem(PROBLEMS / "spatial" / "xarm7_waypoints.yaml")
    with pytest.raises(ProblemError, match=r"xarm7_waypoints\.yaml: task = 'SplinePath': a "
                       r"duration study needs a line or circle"):  # fmt: skip
        with_duration(p, 1.0)


@functools.cache
def small_front(folder):
    from ikopt.execution import InProcessExecutor

    context = FrontContext(problem=problem(), objectives=(KineticEnergy(),), settings=TINY)
    keys = expected_keys(context.objectives, 2, None)
    store = open_store(folder, context, keys, resume=False, points=2)
    front = timing_front(context, 2, 2.0, minimum_duration=0.8, executor=InProcessExecutor(),
                         store=store)  # fmt: skip
    return context, front


@pytest.mark.slow  # IBGKP plans at new durations: each compiles its node functions
def test_front_free_timing_at_most_the_fixed_law_and_falls_with_t(tmp_path_factory):
    """Two durations (0.8 s and 1.6 s) on the validation line: every plan feasible (limits to
    1e-6), free timing's kinetic energy at most the fixed law's at each T (IBGKP frees the
    timing from its own fixed-law optima), and lower at the longer T; the seed motion (no
    optimisation) at least the fixed law's optimum."""
    _, front = small_front(tmp_path_factory.mktemp("front") / "out")
    assert front.durations == [0.8, 1.6]
    for k in range(2):
        fixed = front.points[point_key("kinetic_energy", "fixed", k)]
        free = front.points[point_key("kinetic_energy", "free", k)]
        assert fixed["feasible"] and free["feasible"]
        assert free["values"]["kinetic_energy"] <= fixed["values"]["kinetic_energy"] + COST_TOL
        assert front.seed_motions[k]["values"]["kinetic_energy"] >= \
            fixed["values"]["kinetic_energy"] - COST_TOL  # fmt: skip
        assert free["timing_details"]["parameter_unit"] == "m"
    free = [p["values"]["kinetic_energy"] for p in front.curve("kinetic_energy", "free")]
    assert free[1] < free[0]


@pytest.mark.slow  # IBGKP plans at new durations: each compiles its node functions
def test_front_records_are_reused_on_resume(tmp_path_factory):
    """A second run on the same folder with resume reads every plan's record (0 computed) and
    gives the same front."""
    from ikopt.execution import InProcessExecutor

    folder = tmp_path_factory.mktemp("front") / "out"
    context, first = small_front(folder)
    keys = expected_keys(context.objectives, 2, None)
    store = open_store(folder, context, keys, resume=True, points=2)
    again = timing_front(context, 2, 2.0, minimum_duration=0.8, executor=InProcessExecutor(),
                         store=store)  # fmt: skip
    assert again.timings["computed"] == 0 and again.timings["reused"] == 4
    assert again.points == first.points


def _config(tmp_path, durations: str):
    path = tmp_path / "front.yaml"
    path.write_text(f"problem: {VALID}\ncosts: [kinetic_energy]\ndurations: {durations}\n")
    return path


@pytest.mark.parametrize("durations, message", [
    ("{minimum: 0.5, search: [0.1, 1.0]}", r"durations = .*: give one of minimum"),
    ("{minimum: 0.5, minimum_time_from: 1.0}", r"durations = .*: give one of minimum"),
    ("{search: [1.0, 0.5]}", r"durations\.search = \[1\.0, 0\.5\]: expected 0 < low < high"),
    ("{points: 1, minimum: 0.5}", r"durations\.points = 1: at least 2 durations"),
    ("{max_factor: 1, minimum: 0.5}", r"durations\.max_factor = 1(\.0)?: must be above 1"),
])  # fmt: skip
def test_front_config_errors_are_one_line(tmp_path, durations, message):
    from ikopt.config.timing_front import load_timing_front

    path = _config(tmp_path, durations)
    with pytest.raises(ConfigError, match=message) as info:
        load_timing_front(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)


def test_shipped_front_config_loads():
    """configs/timing_front_panda.yaml: both costs on the Panda with its actuators, the search
    for T_min, ten durations up to 3 T_min."""
    from ikopt.config.timing_front import load_timing_front

    cfg = load_timing_front(CONFIGS / "timing_front_panda.yaml")
    assert [c.name for c in cfg.context.objectives] == ["kinetic_energy", "electrical_energy"]
    assert cfg.points >= 10 and cfg.search is not None and cfg.max_factor == 3.0
    assert cfg.context.problem.robot.actuators is not None


@pytest.mark.slow  # IBGKP plans at new durations: each compiles its node functions
def test_cli_front_writes_the_study(tmp_path):
    """`ikopt front` on a small config writes front.json (both timings per duration, T_min as
    given), front.csv and front.png."""
    from ikopt.cli import main

    path = tmp_path / "front.yaml"
    planner = "{levels: [5, 20], initial_configurations: 4, n_runs: 2, candidates: 20}"
    path.write_text(f"problem: {VALID}\ncosts: [kinetic_energy]\n"
                    f"durations: {{points: 2, minimum: 0.8, max_factor: 2}}\n"
                    f"planner: {planner}\noutput: {{dir: {tmp_path / 'out'}}}\n")  # fmt: skip
    assert main(["front", str(path)]) == 0
    doc = json.loads((tmp_path / "out" / "front.json").read_text())
    assert doc["minimum_duration_s"] == 0.8 and doc["minimum_duration_source"] == "given"
    assert len(doc["rows"]) == 2 and (tmp_path / "out" / "front.png").is_file()
    assert (tmp_path / "out" / "front.csv").read_text().startswith("objective,")


@pytest.mark.slow  # two IBGKP plans and a minimum-time solve
def test_front_lower_end_from_the_minimum_time():
    """The lower end from ikopt.minimum_time (redundancy free) on the validation line under
    |qd| <= 2 rad/s: the record is feasible, below the task's 1 s, and no free-timing plan
    within the limits exists at 0.9 of it (IBGKP's plan there is not feasible)."""
    from ikopt.constraints import JointVelocityLimit
    from ikopt.studies.timing_front import plan_minimum_time, plan_point

    limited = dataclasses.replace(problem(), constraints=(JointVelocityLimit(np.full(3, 2.0)),))
    context = FrontContext(problem=limited, objectives=(KineticEnergy(),), settings=TINY)
    rec = plan_minimum_time(context, (1.0,))
    assert rec["feasible"] and rec["duration_s"] < 1.0
    faster = plan_point(context, (0, "free", 0.9 * rec["duration_s"]))
    assert not faster["feasible"]


def test_validate_names_a_front_config(capsys):
    """`ikopt validate` on the shipped front config: exit 0, one line naming its kind."""
    from ikopt.cli import main

    assert main(["validate", str(CONFIGS / "timing_front_panda.yaml")]) == 0
    out = capsys.readouterr().out
    assert "valid front config: panda_pose_line_electrical" in out and "10 durations" in out
