"""The compiled march (ikopt.local.compiled_march) against the stepped march of run_batch, the
independent reference (the numpy time loop tested in test_local_engine): the same rules, node
counts and singular flags exactly, and the same numbers up to the rounding of the compiled
linear solves."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ikopt.local import (
    LMKE,
    LSE,
    LSV,
    SINGULARITY_RULES,
    WORKSPACE_RULES,
    EngineSettings,
    RuleKind,
    StopRule,
    compiled_march,
    run_batch,
)
from ikopt.model import load_builtin
from ikopt.task import ConstantSpeedProfile, Line, PositionTask, SmoothProfile

METHODS = {"lsv": LSV, "lmke": LMKE, "lse": LSE}
Q4 = np.array([-0.2014, 0.6027588142, -0.6478515673])  # Table 6-1 configuration 4 [rad]
X0 = np.array([0.4678, 0.0])  # [m]
REACH = 0.176 + 0.176 + 0.1375  # [m]
DT = 0.001  # [s]


def lines(duration: float, count: int = 4, speed: float = 0.05) -> list[PositionTask]:
    """``count`` constant-speed lines [m/s] from x0, 2 pi / count apart, the first along +x (it
    leaves the reach circle: the joint-speed rule ends it near 0.38 s)."""
    angles = np.arange(count) * 2 * np.pi / count
    profile = ConstantSpeedProfile(speed, duration)
    return [PositionTask(Line(X0, np.array([np.cos(a), np.sin(a)]), profile), axes=(0, 1))
            for a in angles]  # fmt: skip


def both(method, tasks, q0, settings, **kwargs):
    """The stepped and the compiled run of one batch."""
    r = load_builtin("planar3r")
    stepped = run_batch(r, method, tasks, q0, settings, **kwargs)
    fast = dataclasses.replace(settings, compiled_march=True)
    return stepped, run_batch(r, method, tasks, q0, fast, **kwargs)


def assert_same(a, b):
    """Rules, when, nodes and singular flags equal; q, qd [rad, rad/s], the series and the
    integrals within 1e-12; qdd (a backward difference of qd over dt) within 1e-12 / dt and
    the torques and powers computed from it within 1e-12 / dt x 100 (M below 0.1 kg m^2, qd
    below 2 rad/s)."""
    assert a.fired == b.fired
    np.testing.assert_array_equal(a.nodes, b.nodes)
    np.testing.assert_array_equal(a.singular, b.singular)
    for name, atol in (("q", 1e-12), ("qd", 1e-12), ("qdd", 1e-12 / DT), ("tau", 1e-7)):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=0, atol=atol,
                                   equal_nan=True, err_msg=name)  # fmt: skip
    for name, values in a.series.items():
        atol = 1e-7 if name in ("power_total", "torque_norm2") else 1e-12
        np.testing.assert_allclose(b.series[name], values, rtol=1e-12, atol=atol,
                                   equal_nan=True, err_msg=name)  # fmt: skip
    for name, values in a.integrals.items():
        np.testing.assert_allclose(b.integrals[name], values, rtol=1e-12, atol=1e-12,
                                   equal_nan=True, err_msg=name)  # fmt: skip


@pytest.mark.parametrize("method", list(METHODS))
def test_workspace_lines_match_the_stepped_march(method):
    """Four workspace lines over 0.8 s with feedback and both rule sets: the +x line stopped by
    the joint-speed rule, the others run to their end, one chunk boundary crossed."""
    settings = EngineSettings(feedback_gain=20.0, rules=SINGULARITY_RULES + WORKSPACE_RULES,
                              log_every=10)  # fmt: skip
    stepped, fast = both(METHODS[method](), lines(0.8), np.tile(Q4, (4, 1)), settings)
    assert stepped.fired[0][0] is RuleKind.JOINT_SPEED and stepped.fired[1] is None
    assert_same(stepped, fast)


def test_chunk_boundaries_tasks_of_several_lengths_and_non_stopping_rules(monkeypatch):
    """Chunks of 7 nodes, tasks ending at different nodes (0.3, 0.55 and 0.8 s), a flagging
    rule that does not stop (power > 0.01 W) before the stopping joint-speed rule, and a
    singular-flagging one after it that fires at the same node (not walked once stopped)."""
    monkeypatch.setattr(compiled_march, "CHUNK", 7)
    tasks = [lines(0.8)[0], lines(0.3)[1], lines(0.55)[2], lines(0.8)[3]]
    rules = (StopRule(RuleKind.POWER, 0.01, stop=False, singular=False),
             StopRule(RuleKind.JOINT_SPEED, 2.0, singular=False),
             StopRule(RuleKind.JOINT_SPEED, 2.0, stop=False))  # fmt: skip
    stepped, fast = both(LMKE(), tasks, np.tile(Q4, (4, 1)), EngineSettings(rules=rules))
    assert stepped.fired[0][0] is RuleKind.POWER and not stepped.singular.any()
    assert sorted(set(stepped.nodes)) == [301, 368, 551, 801]  # 368: the +x line stopped
    assert_same(stepped, fast)


def test_singular_start_fires_the_solver_rule_at_node_0():
    """From the stretched configuration (J J^T singular) exact LSV fires the solver rule at
    t = 0 with no node completed, the integrals NaN as stepped; the regular line unaffected."""
    stretched = PositionTask(Line(np.array([REACH, 0.0]), np.array([-1.0, 0.0]),
                                  SmoothProfile(0.05, 0.2)), axes=(0, 1))  # fmt: skip
    regular = PositionTask(Line(X0, np.array([-1.0, 0.0]), SmoothProfile(0.05, 0.2)), axes=(0, 1))
    q0 = np.array([np.zeros(3), Q4])
    stepped, fast = both(LSV(), [stretched, regular], q0, EngineSettings())
    assert fast.fired[0] == (RuleKind.SOLVER, 0.0) and fast.nodes[0] == 0
    assert_same(stepped, fast)


@pytest.mark.parametrize("method", [LSV, LSE])
def test_damped_methods_match_the_stepped_march(method):
    """Damped least squares (damping 0.02 m/rad): the twins add the same term."""
    settings = EngineSettings(rules=WORKSPACE_RULES)
    assert_same(*both(method(damping=0.02), lines(0.5), np.tile(Q4, (4, 1)), settings))


def test_a_secondary_task_keeps_the_stepped_march():
    """A batch the twin cannot run (a secondary null-space task) steps as before: bit for bit
    the stepped numbers (the compiled march would drop the secondary velocities)."""

    def secondary(k, t, q, qd, terms):
        return np.tile([0.5, -0.5, 0.5], (len(q), 1))  # [rad/s]

    stepped, fast = both(LSV(), lines(0.3), np.tile(Q4, (4, 1)), EngineSettings(),
                         secondary=secondary)  # fmt: skip
    for name in ("q", "qd", "qdd", "tau"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(stepped, name))
