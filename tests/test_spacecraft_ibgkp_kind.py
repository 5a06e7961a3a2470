"""The planner kind ``ibgkp`` on a spacecraft: a floating-base problem is planned by the floating
global planner (momentum at every node, base pose on SE(3)); ``ibgkp_floating`` stays a name
for it. From Python (:func:`ikopt.plan`) and YAML (``ikopt run``) the same plan as the floating
planner's (kind ``ibgkp_floating`` in the result)."""

from __future__ import annotations

import dataclasses
import functools
import json

import numpy as np
import pytest

import ikopt
from ikopt.cli import main
from ikopt.planners import (
    FloatingIbgkpPlanner,
    FloatingIbgkpSettings,
    IbgkpPlanner,
    IbgkpSettings,
    make_planner,
    planner_class,
)
from tests.helpers import CONFIGS, PROBLEMS

SPACE = PROBLEMS / "space"


@functools.cache
def short_line():
    """The shipped line without wheels cut to 0.02 m in 0.3 s."""
    p = ikopt.load_problem(SPACE / "spacecraft_line.yaml")
    task = ikopt.PositionTask(ikopt.Line(p.task.start_value, np.array([0.0, 1.0, 0.0]),
                                         ikopt.SmoothProfile(0.02, 0.3)))  # fmt: skip
    return dataclasses.replace(p, task=task)


def test_ibgkp_kind_resolves_to_the_floating_planner():
    """``ibgkp`` is the floating planner for a floating problem, IBGKP for a fixed one."""
    fixed = ikopt.load_problem(PROBLEMS / "validation_line.yaml")
    assert planner_class("ibgkp", short_line()) is FloatingIbgkpPlanner
    assert planner_class("ibgkp", fixed) is IbgkpPlanner
    assert planner_class("ibgkp_floating") is FloatingIbgkpPlanner
    assert isinstance(make_planner("ibgkp", FloatingIbgkpSettings()), FloatingIbgkpPlanner)
    assert isinstance(make_planner("ibgkp", IbgkpSettings()), IbgkpPlanner)


def test_plan_with_ibgkp_on_a_floating_base_is_the_floating_plan():
    """ikopt.plan(problem, "ibgkp", ...) with the floating planner's settings plans with it
    (its kind and grid in the result), with the momentum (Pinocchio's centroidal momentum) zero
    at every node to 1e-9 of the arm's scale."""
    from tests.test_spacecraft_local import world_momentum

    p = short_line()
    r = ikopt.plan(p, "ibgkp", intervals=4, seeds=("lmke",))
    assert r.status is ikopt.Status.SUCCESS, r.message
    assert r.planner == "ibgkp_floating" and r.details["intervals"] == 4
    robot, traj = p.robot, r.trajectory
    h = np.array([world_momentum(robot, q, v) for q, v in zip(traj.q, traj.qd)])
    scale = max(np.max(np.abs(world_momentum(robot, q, v * robot.actuated)))
                for q, v in zip(traj.q, traj.qd))  # fmt: skip
    assert scale > 0 and np.max(np.abs(h)) < 1e-9 * scale


def test_ibgkp_planner_class_on_a_floating_base_is_one_clear_error():
    """IbgkpPlanner itself (fixed-base settings) refuses a floating base naming the way to plan it."""
    with pytest.raises(ikopt.ProblemError, match="planner kind ibgkp, FloatingIbgkpPlanner"):
        IbgkpPlanner(IbgkpSettings()).solve(short_line())


def test_ikopt_run_with_kind_ibgkp_on_a_space_config(tmp_path, capsys):
    """`ikopt run` on the shipped global space config with ``kind: ibgkp`` (the problem cut to
    0.3 s, 4 intervals, one seed) plans with the floating planner."""
    text = (SPACE / "spacecraft_circle.yaml").read_text()
    (tmp_path / "p.yaml").write_text(text.replace("duration: 3.0", "duration: 0.3")
                                     .replace("diameter: 0.1 ", "diameter: 0.01 "))  # fmt: skip
    cfg = (CONFIGS / "space" / "ibgkp_circle.yaml").read_text()
    cfg = (
        cfg.replace("../../problems/space/spacecraft_circle.yaml", "p.yaml")
        .replace("kind: ibgkp_floating", "kind: ibgkp")
        .replace("intervals: 20 ", "seeds: [lmke]\n  intervals: 4 ")
    )
    assert "kind: ibgkp\n" in cfg
    (tmp_path / "run.yaml").write_text(cfg)
    rc = main(["run", str(tmp_path / "run.yaml"), "--out", str(tmp_path / "out"), "--no-view",
               "--no-figures"])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    d = json.loads((tmp_path / "out" / "result.json").read_text())
    assert d["status"] == "success" and d["planner"] == "ibgkp_floating"
    assert d["details"]["intervals"] == 4
