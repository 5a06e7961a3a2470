"""The public contract checkers (:mod:`ikopt.testing`) over every built-in term: each cost of the
YAML registry, each constraint class ikopt exports and each task space of the YAML registry, so
a new built-in is checked as soon as it is registered (or, for a constraint, exported); and
that the checkers fail on a term whose two sides disagree."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import ikopt.constraints as constraints_module
from ikopt.config.parse import Reader
from ikopt.config.registry import COSTS
from ikopt.config.schema import TaskKind, TaskYaml
from ikopt.config.task_spaces import TASK_SPACES, TaskInput
from ikopt.constraints import Constraint
from ikopt.costs import KineticEnergy
from ikopt.model.actuators import Actuator, ActuatorSet
from ikopt.scene import Capsule, LinkPrimitive, Scene, Sphere
from ikopt.task import Line, PositionTask, SmoothProfile
from ikopt.testing import check_constraint, check_cost, check_task, random_states
from tests.helpers import get_robot

MOTOR = Actuator(
    gear_ratio=50.0, torque_constant=0.025, resistance=1.5, rotor_inertia=1.1e-6,
    viscous_friction=1e-3, coulomb_friction=5e-3, efficiency=0.8, regeneration=0.0,
    max_current=2.0, max_voltage=24.0,
)  # fmt: skip


@pytest.fixture(scope="module")
def motor_robot():
    """planar3r with gravity (a vertical plane), friction and an actuator on every joint."""
    import dataclasses

    from ikopt.model import build_chain
    from ikopt.model.builtin import planar3r_spec

    robot = build_chain(dataclasses.replace(planar3r_spec(), gravity=(0.0, -9.81, 0.0)))
    robot.friction = np.array([0.01, 0.02, 0.03])
    robot.actuators = ActuatorSet.uniform(3, MOTOR)
    return robot


@pytest.mark.parametrize("name", sorted(COSTS))
def test_every_registered_cost_keeps_its_contract(name, motor_robot):
    """Each registered cost: CasADi integrand = numeric values (smoothed for the motor costs)
    and lifted form = integrand, within 1e-9, at five random states."""
    check_cost(COSTS[name](), motor_robot)


def _constraint_instances(robot) -> dict[type, Constraint]:
    """One instance of every constraint class ikopt exports (a new one needs a line here,
    which the test below enforces)."""
    c = constraints_module
    limit = np.array([1.0, 2.0, np.inf])
    scene = Scene(
        [Sphere([0.2, 0.15, 0.0], 0.03), Capsule([0.3, -0.2, -0.1], [0.3, -0.15, 0.1], 0.02)],
        [LinkPrimitive("link2", [0, 0, 0], 0.02, b=[0.176, 0, 0])], margin=0.01,
    )  # fmt: skip
    return {
        c.JointPositionLimit: c.JointPositionLimit(robot.limits.lower, robot.limits.upper),
        c.JointVelocityLimit: c.JointVelocityLimit(limit),
        c.JointTorqueLimit: c.JointTorqueLimit(limit, True),
        c.JointPowerLimit: c.JointPowerLimit(limit, True),
        c.MotorCurrentLimit: c.MotorCurrentLimit(limit),
        c.MotorVoltageLimit: c.MotorVoltageLimit(limit),
        c.ObstacleClearance: c.ObstacleClearance(scene),
    }


def _exported_constraints() -> list[type]:
    out = []
    for name in constraints_module.__all__:
        obj = getattr(constraints_module, name)
        if inspect.isclass(obj) and issubclass(obj, Constraint) and not inspect.isabstract(obj):
            out.append(obj)
    return out


def test_every_exported_constraint_has_an_instance_to_check(motor_robot):
    """A constraint class ikopt exports without an instance above fails here."""
    missing = set(_exported_constraints()) - set(_constraint_instances(motor_robot))
    assert not missing, f"add an instance of {sorted(c.__name__ for c in missing)}"


@pytest.mark.parametrize("cls", _exported_constraints(), ids=lambda c: c.__name__)
def test_every_exported_constraint_keeps_its_contract(cls, motor_robot):
    """Each exported constraint: CasADi expression = numeric values within 1e-9 at five random
    states; bounds one per row, lower <= upper."""
    check_constraint(_constraint_instances(motor_robot)[cls], motor_robot)


def _space_task(name: str, robot):
    """The task of registered space ``name`` along a 4 cm line from the frame's position at a
    reference configuration, its orientation that configuration's (turned at the end)."""
    entry = TASK_SPACES[name]
    axes = tuple(entry.axes(robot))
    q = np.array([0.3, 0.6, -0.4, 0.8, 0.5, 0.2])[: robot.nq]
    M = robot.frame_placement(q)
    start = M.translation[list(axes)]
    direction = np.ones(len(axes)) / np.sqrt(len(axes))
    line = Line(start, direction, SmoothProfile(length=0.04, duration=1.0))
    end = None
    if entry.orientation:
        from ikopt.task import rotation

        end = M.rotation @ rotation.rpy_matrix(np.array([0.1, -0.2, 0.3]))
    spec = TaskYaml(kind=TaskKind.LINE, duration=1.0, space=name)
    inp = TaskInput(line, axes, None, spec, Reader("test"),
                    M.rotation if entry.orientation else None, end)  # fmt: skip
    return entry.build(inp)


#: (space, robot) pairs that do not fit: each space is still checked on the other robot.
_UNFIT = {
    ("pose", "planar3r"): "a spatial orientation on a planar arm",
    ("position_axis", "planar3r"): "a spatial tool axis on a planar arm",
    ("planar", "ur5"): "the yaw's rate is omega_z only for rotations about z (planar arms)",
}


@pytest.mark.parametrize("robot_name", ["planar3r", "ur5"])
@pytest.mark.parametrize("name", sorted(TASK_SPACES))
def test_every_registered_task_space_keeps_its_contract(name, robot_name):
    """Each registered task space (on the planar arm where it fits its axes, and on the UR5):
    Jacobian and drift = finite differences within 1e-5, symbolic = numeric within 1e-9, its
    reference's derivatives = differences of its values."""
    robot = get_robot(robot_name)
    if (name, robot_name) in _UNFIT:
        pytest.skip(_UNFIT[name, robot_name])
    check_task(_space_task(name, robot), robot)


class _WrongDrift(PositionTask):
    """A position task whose drift misses its last row (a bug the checker must catch)."""

    def drift(self, robot, q, qd):
        out = super().drift(robot, q, qd).copy()
        out[-1] += 0.1
        return out


def test_check_task_catches_a_wrong_drift():
    """The task checker fails on a drift off by 0.1 m/s^2 in one row."""
    robot = get_robot("planar3r")
    line = Line([0.4, 0.0], [0.0, 1.0], SmoothProfile(length=0.1, duration=1.0))
    with pytest.raises(AssertionError, match="drift vs finite differences"):
        check_task(_WrongDrift(line, axes=(0, 1)), robot)


class _WrongValues(KineticEnergy):
    """Kinetic energy whose numeric side is 1 % too large."""

    def values(self, series):
        return 1.01 * super().values(series)


def test_check_cost_catches_disagreeing_sides():
    """The cost checker fails when values are 1 % off the integrand."""
    with pytest.raises(AssertionError, match="integrand vs values"):
        check_cost(_WrongValues(), get_robot("planar3r"))


def test_random_states_keep_the_joint_limits():
    """random_states stays within finite joint limits."""
    robot = get_robot("ur5")
    Q, _, _ = random_states(robot, count=20, spread=10.0)
    lo, hi = robot.limits.lower, robot.limits.upper
    assert np.all(lo - 1e-12 <= Q) and np.all(hi + 1e-12 >= Q)
