"""A spacecraft's plan replayed in MuJoCo (ikopt.simulation.floating): free joint, zero gravity,
the arm and wheels servoed, the base free. MuJoCo's base attitude and end effector follow the
plan, and its momentum stays zero: an engine independent of Pinocchio and of ikopt's Jacobians
confirms the free-floating plan."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("mujoco")

import ikopt
from ikopt.planners import LocalPlanner, LocalSettings
from ikopt.simulation.floating import replay_floating
from tests.helpers import PROBLEMS


def short(name: str):
    p = ikopt.load_problem(PROBLEMS / "space" / f"{name}.yaml")
    task = ikopt.PositionTask(ikopt.Line(p.task.start_value, np.array([0.0, 1.0, 0.0]),
                                         ikopt.SmoothProfile(0.03, 0.3)))  # fmt: skip
    return dataclasses.replace(p, task=task)


@pytest.mark.parametrize(("name", "hold"), [("spacecraft_line", False),
                                            ("spacecraft_line_wheels", True)])  # fmt: skip
def test_mujoco_replay_follows_the_plan(name, hold):
    """LMKE's plan (a 3 cm line in 0.3 s, attitude free or held by the wheels) replayed at
    1 kHz: base attitude within 1e-5 rad of the plan (the free base turns by about 6e-4 rad),
    end effector within 1e-4 m, MuJoCo's momentum below 1e-9 N s / N m s."""
    p = short(name)
    r = LocalPlanner(LocalSettings(method="lmke", hold_attitude=hold)).plan(p)
    t, q = r.trajectory.t[::10], r.trajectory.q[::10]
    rep = replay_floating(p.robot, t, q, timestep=1e-3)
    assert np.max(rep.attitude_error) < 1e-5
    assert np.max(rep.ee_error) < 1e-4
    assert np.max(np.abs(rep.momentum)) < 1e-9
    if not hold:
        assert r.details["max_attitude_deviation_rad"] > 1e-4  # the check is not vacuous


def test_generic_replay_refuses_a_free_flyer():
    from ikopt.simulation.replay import replay

    with pytest.raises(ikopt.ModelError, match="replay_floating"):
        replay(short("spacecraft_line"), None)
