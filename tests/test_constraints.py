"""ikopt.constraints: the path-constraint expressions against numeric values (qd, Pinocchio's
rnea with and without viscous friction, rnea * qd), their bounds, and which constraints each
Table 4-1 case declares.

Tolerance of the expression values: 1e-10, element-wise relative above 1 (``assert_close``).
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from ikopt.config import load_problem
from ikopt.constraints import (
    JointPowerLimit,
    JointTorqueLimit,
    JointVelocityLimit,
)
from tests.helpers import PROBLEMS, assert_close, get_robot, random_states

TOL = 1e-10
SAMPLES = 20
GLOBAL = PROBLEMS / "global"
INF = np.inf


def states(robot, seed: int):
    """Seeded random (q, qd, qdd) within the joint limits."""
    return random_states(robot, SAMPLES, seed)


def expression_values(constraint, robot, q, qd, qdd) -> np.ndarray:
    """The constraint expression at each state, via a CasADi function of SX symbols."""
    sq, sqd = ca.SX.sym("q", robot.nq), ca.SX.sym("qd", robot.nv)
    sqdd = ca.SX.sym("qdd", robot.nv)
    fn = ca.Function("h", [sq, sqd, sqdd], [constraint.expression(robot, sq, sqd, sqdd)])
    return np.array([np.array(fn(a, b, c), dtype=float).ravel() for a, b, c in zip(q, qd, qdd)])


def rnea(robot, q, qd, qdd) -> np.ndarray:
    data = robot.model.createData()
    return np.array([pin.rnea(robot.model, data, a, b, c).copy() for a, b, c in zip(q, qd, qdd)])


@functools.cache
def friction_robot():
    return load_problem(GLOBAL / "case_3c.yaml").robot


# a limit with an unbounded middle joint: that row must be dropped
PLANAR_LIMIT = np.array([1.5, INF, 0.25])


@pytest.mark.parametrize("name", ("planar3r", "panda"))
def test_velocity_limit_expression_is_qd(name):
    """JointVelocityLimit's expression is qd on its finite rows (1e-10)."""
    robot = get_robot(name)
    limit = robot.limits.velocity if name == "panda" else PLANAR_LIMIT
    c = JointVelocityLimit(limit)
    rows = np.flatnonzero(np.isfinite(limit))
    q, qd, qdd = states(robot, 1)
    assert_close(expression_values(c, robot, q, qd, qdd), qd[:, rows], TOL, name)


@pytest.mark.parametrize("friction", (False, True))
@pytest.mark.parametrize("name", ("planar3r_vertical", "panda", "planar3r_friction"))
def test_torque_limit_expression_is_rnea(name, friction):
    """JointTorqueLimit's expression is rnea (+ friction * qd when asked) on finite rows (1e-10)."""
    robot = friction_robot() if name == "planar3r_friction" else get_robot(name)
    limit = robot.limits.torque if name == "panda" else PLANAR_LIMIT
    c = JointTorqueLimit(limit, friction)
    rows = np.flatnonzero(np.isfinite(limit))
    q, qd, qdd = states(robot, 2)
    tau = rnea(robot, q, qd, qdd) + (robot.friction * qd if friction else 0.0)
    assert_close(expression_values(c, robot, q, qd, qdd), tau[:, rows], TOL, name)


@pytest.mark.parametrize("friction", (False, True))
@pytest.mark.parametrize("name", ("planar3r_vertical", "panda", "planar3r_friction"))
def test_power_limit_expression_is_rnea_times_qd(name, friction):
    """JointPowerLimit's expression is (rnea [+ friction qd]) * qd per joint (1e-10)."""
    robot = friction_robot() if name == "planar3r_friction" else get_robot(name)
    limit = np.full(robot.nv, 3.0) if name == "panda" else PLANAR_LIMIT
    c = JointPowerLimit(limit, friction)
    rows = np.flatnonzero(np.isfinite(limit))
    q, qd, qdd = states(robot, 3)
    tau = rnea(robot, q, qd, qdd) + (robot.friction * qd if friction else 0.0)
    assert_close(expression_values(c, robot, q, qd, qdd), (tau * qd)[:, rows], TOL, name)


def test_friction_changes_the_torque_expression():
    """With 0.3 N m s/rad friction, friction=True differs from False by 0.3 qd (1e-10)."""
    robot = friction_robot()
    q, qd, qdd = states(robot, 4)
    limit = np.full(3, 1.0)
    with_f = expression_values(JointTorqueLimit(limit, True), robot, q, qd, qdd)
    without = expression_values(JointTorqueLimit(limit, False), robot, q, qd, qdd)
    assert_close(with_f - without, 0.3 * qd, TOL)


@pytest.mark.parametrize("cls", (JointVelocityLimit, JointTorqueLimit, JointPowerLimit))
def test_bounds_are_symmetric_limits_on_finite_rows(cls):
    """bounds() are (-limit, +limit) over the finite entries only (exact)."""
    c = cls(PLANAR_LIMIT) if cls is JointVelocityLimit else cls(PLANAR_LIMIT, False)
    lo, hi = c.bounds()
    np.testing.assert_array_equal(hi, [1.5, 0.25])
    np.testing.assert_array_equal(lo, [-1.5, -0.25])
    np.testing.assert_array_equal(c.rows, [0, 2])
    robot = get_robot("planar3r")
    q, qd, qdd = states(robot, 5)
    assert expression_values(c, robot, q[:1], qd[:1], qdd[:1]).shape == (1, 2)


# case -> (constraint class, limit [per joint], friction flag or None for velocity)
DECLARED = {
    "case_1b": (JointVelocityLimit, 3.8, None),
    "case_1c": (JointTorqueLimit, 0.4, False),
    "case_1d": (JointPowerLimit, 0.7, False),
    "case_2b": (JointVelocityLimit, 3.8, None),
    "case_2c": (JointTorqueLimit, 0.4, False),
    "case_2d": (JointPowerLimit, 0.7, False),
    "case_3b": (JointVelocityLimit, 3.8, None),
    "case_3c": (JointTorqueLimit, 1.0, True),
    "case_3d": (JointPowerLimit, 2.75, True),
    "case_1e": (JointVelocityLimit, 3.8, None),
}


@pytest.mark.parametrize("case", sorted(DECLARED))
def test_path_constraints_are_what_the_case_declares(case):
    """problem.path_constraints() is the single constraint of the YAML with its limit (1e-12)."""
    cls, limit, friction = DECLARED[case]
    problem = load_problem(GLOBAL / f"{case}.yaml")
    cons = problem.path_constraints()
    assert [type(c) for c in cons] == [cls]
    lo, hi = cons[0].bounds()
    assert_close(hi, np.full(3, limit), 1e-12, case)
    assert_close(lo, np.full(3, -limit), 1e-12, case)
    if friction is not None:
        assert cons[0].friction is friction


def test_case_3c_torque_constraint_includes_friction_numerically():
    """Case 3c's torque constraint evaluates rnea + 0.3 qd (1e-10)."""
    problem = load_problem(GLOBAL / "case_3c.yaml")
    robot = problem.robot
    (c,) = problem.path_constraints()
    q, qd, qdd = states(robot, 6)
    expected = rnea(robot, q, qd, qdd) + 0.3 * qd
    assert_close(expression_values(c, robot, q, qd, qdd), expected, TOL)


@pytest.mark.parametrize("case", ("case_1a", "case_2a", "case_3a"))
def test_unconstrained_cases_have_no_path_constraints(case):
    """Cases without velocity, torque or power limits get an empty list (exact)."""
    assert load_problem(GLOBAL / f"{case}.yaml").path_constraints() == []


# -- gaps found by mutation testing (docs/mutation-testing.md) ----------------------------------
@pytest.mark.parametrize("friction", (False, True))
def test_power_limit_values_are_rnea_times_qd_numerically(friction):
    """The evaluation's values of JointPowerLimit: (rnea [+ friction qd]) * qd per finite row,
    from Pinocchio (1e-10), and its violation the largest excess over the limit."""
    from ikopt.model.series import NodeSeries

    robot = friction_robot()
    c = JointPowerLimit(PLANAR_LIMIT, friction)
    q, qd, qdd = states(robot, 5)
    tau = rnea(robot, q, qd, qdd) + (robot.friction * qd if friction else 0.0)
    series = NodeSeries(robot, q, qd, qdd)
    expected = (tau * qd)[:, [0, 2]]
    assert_close(c.values(series), expected, TOL, "power values")
    excess = np.abs(expected) - PLANAR_LIMIT[[0, 2]]
    assert abs(c.violation(series) - max(excess.max(), 0.0)) <= 1e-10


def test_joint_bound_describes_kind_unit_limit_and_friction():
    """describe(): kind, unit, the limit per joint with None where unlimited, friction; repr
    names the class and the limits."""
    c = JointTorqueLimit(PLANAR_LIMIT, friction=True)
    assert c.describe() == {"kind": "joint_torque", "unit": "N m", "limit": [1.5, None, 0.25],
                            "friction": True}  # fmt: skip
    assert JointVelocityLimit([2.0, 3.0]).describe() == {
        "kind": "joint_velocity", "unit": "rad/s", "limit": [2.0, 3.0], "friction": False}  # fmt: skip
    assert repr(c) == "JointTorqueLimit([1.5, inf, 0.25])"


def test_constraint_describes_its_finite_bounds():
    """The base describe(): kind, unit, lower and upper bounds with None where infinite."""
    from ikopt.constraints import JointPositionLimit

    c = JointPositionLimit([-1.0, -np.inf], [2.0, np.inf])
    assert c.describe() == {"kind": "joint_position", "unit": "rad", "lower": [-1.0, None],
                            "upper": [2.0, None]}  # fmt: skip


def test_motor_bound_describes_its_smoothing_and_scheme():
    """A motor limit's describe(): kind, unit, limit, the smoothing velocity [rad/s] and the
    central scheme, and no friction key (the motor model has its own)."""
    from ikopt.constraints import MotorCurrentLimit, MotorVoltageLimit
    from ikopt.model.actuators import Smoothing

    c = MotorCurrentLimit([4.0, np.inf, 2.5], Smoothing(velocity=0.02))
    assert c.describe() == {"kind": "motor_current", "unit": "A", "limit": [4.0, None, 2.5],
                            "smoothing_velocity_rad_s": 0.02, "scheme": "central"}  # fmt: skip
    v = MotorVoltageLimit([24.0, 24.0, 24.0]).describe()
    assert (v["kind"], v["unit"], v["smoothing_velocity_rad_s"]) == ("motor_voltage", "V", 1e-2)


def test_clearance_describes_its_rows_and_scene():
    """ObstacleClearance.describe(): kind, unit, one row per primitive-obstacle pair and the
    scene's own description; repr counts obstacles and primitives and gives the margin."""
    from ikopt.constraints import ObstacleClearance
    from ikopt.scene import LinkPrimitive, Scene, Sphere

    prims = [LinkPrimitive("link1", [0, 0, 0], 0.02, b=[0.176, 0, 0]),
             LinkPrimitive("link2", [0, 0, 0], 0.02, b=[0.176, 0, 0])]  # fmt: skip
    obstacles = [Sphere([0.3, 0.3, 0.0], 0.05, name="a"), Sphere([-0.3, 0.3, 0.0], 0.05, name="b")]
    scene = Scene(obstacles, prims, margin=0.01, tolerance=0.005)
    c = ObstacleClearance(scene)
    assert c.describe() == {"kind": "clearance", "unit": "m", "rows": 4,
                            "scene": scene.describe()}  # fmt: skip
    assert repr(c) == "ObstacleClearance(2 obstacles, 2 primitives, margin 0.01 m)"


def test_torque_limit_values_include_friction_numerically():
    """JointTorqueLimit(friction=True).values: rnea + friction qd from Pinocchio (1e-10)."""
    from ikopt.model.series import NodeSeries

    robot = friction_robot()
    assert np.any(robot.friction != 0)
    q, qd, qdd = states(robot, 6)
    series = NodeSeries(robot, q, qd, qdd)
    expected = (rnea(robot, q, qd, qdd) + robot.friction * qd)[:, [0, 2]]
    assert_close(JointTorqueLimit(PLANAR_LIMIT, True).values(series), expected, TOL, "torque")


def test_position_limit_refuses_lower_above_upper_and_accepts_equal_bounds():
    """lower > upper on a joint is a ProblemError naming the constraint, the lower and the upper
    bounds; lower == upper (a locked joint) is accepted; integer bounds are kept as floats
    [rad]."""
    from ikopt.constraints import JointPositionLimit
    from ikopt.errors import ProblemError

    with pytest.raises(ProblemError, match=r"^JointPositionLimit: lower = \[0\.0, 2\.0\]: above "
                       r"upper \[1\.0, 1\.0\]$"):  # fmt: skip
        JointPositionLimit([0.0, 2.0], [1.0, 1.0])
    locked = JointPositionLimit([0.5, -1.0], [0.5, 1.0])
    assert locked.bounds()[0].tolist() == [0.5, -1.0]
    ints = JointPositionLimit([-1, 0], [2, 3])
    assert ints.lower.dtype == np.float64 and ints.upper.dtype == np.float64


@pytest.mark.parametrize(("lower", "upper", "message"), [
    ("abc", [1.0], "JointPositionLimit: lower = 'abc': expected numbers [rad], one per joint"),
    ([0.0], ["x"], "JointPositionLimit: upper = ['x']: expected numbers [rad], one per joint"),
])  # fmt: skip
def test_position_limit_names_itself_the_key_and_the_unit_of_a_bound_that_is_not_numbers(
    lower, upper, message
):
    """A lower or upper bound that is not numbers is the one line 'JointPositionLimit: KEY =
    VALUE: expected numbers [rad], one per joint', the key being the bound that is wrong."""
    from ikopt.constraints import JointPositionLimit
    from ikopt.errors import ProblemError

    with pytest.raises(ProblemError) as err:
        JointPositionLimit(lower, upper)
    assert str(err.value) == message


def test_a_limit_without_a_finite_bound_is_never_violated():
    """A joint limit whose every entry is inf has no rows: its violation along any motion is
    0.0 (the largest of no excess is none), whatever the velocities."""
    from ikopt.model.series import NodeSeries

    robot = get_robot("planar3r")
    q, qd, qdd = states(robot, 21)
    c = JointVelocityLimit([INF, INF, INF])
    assert c.values(NodeSeries(robot, q, qd, qdd)).shape == (SAMPLES, 0)
    assert c.violation(NodeSeries(robot, q, 100.0 * qd, qdd)) == 0.0


def test_position_limit_refuses_bounds_of_different_lengths_naming_upper():
    """Two lower bounds and three upper bounds: the one line 'JointPositionLimit: upper =
    [1.0, 1.0, 1.0]: expected 2 values, as lower has'."""
    from ikopt.constraints import JointPositionLimit
    from ikopt.errors import ProblemError

    with pytest.raises(ProblemError) as err:
        JointPositionLimit([0, 0], [1, 1, 1])
    assert str(err.value) == ("JointPositionLimit: upper = [1.0, 1.0, 1.0]: expected 2 values, "
                              "as lower has")  # fmt: skip


@pytest.mark.parametrize(("limit", "shown", "reason"), [
    (b"ab", "b'ab'", "expected numbers [N m], one per joint"),
    (["x", 1.0], "['x', 1.0]", "expected numbers [N m], one per joint"),
    ([1j, 1.0], "[1j, 1.0]", "expected numbers [N m], one per joint"),
    ([[1.0, 2.0]], "[[1.0, 2.0]]", "expected a list of numbers [N m], one per joint"),
    (3.0, "3.0", "expected a list of numbers [N m], one per joint"),
    ([1.0, np.nan], "[1.0, nan]", "expected numbers, not NaN"),
    ([-1.0, 2.0], "[-1.0, 2.0]", "cannot be negative"),
])  # fmt: skip
def test_a_joint_limit_that_is_not_a_list_of_non_negative_numbers_is_one_line(limit, shown,
                                                                               reason):
    """JointTorqueLimit(limit) with bytes, non-numbers, a nested list, a scalar, NaN or a
    negative entry: the one line 'JointTorqueLimit: limit = VALUE: reason' with the unit."""
    from ikopt.errors import ProblemError

    with pytest.raises(ProblemError) as err:
        JointTorqueLimit(limit)
    assert str(err.value) == f"JointTorqueLimit: limit = {shown}: {reason}"


def test_a_joint_limit_too_large_for_a_float_is_refused():
    """An integer beyond the float range (10^400) is refused on one line naming the key."""
    from ikopt.errors import ProblemError

    with pytest.raises(ProblemError) as err:
        JointTorqueLimit([10**400, 1.0])
    assert str(err.value).startswith("JointTorqueLimit: limit = [1000")
    assert err.value.reason == "expected numbers [N m], one per joint"


def test_a_zero_joint_limit_is_accepted_and_kept_as_a_bound():
    """A limit of 0 (a joint held still) is not negative: bounds (-0, 0) on that row."""
    lo, hi = JointTorqueLimit([0.0, INF, 2]).bounds()
    assert lo.tolist() == [-0.0, -2.0] and hi.tolist() == [0.0, 2.0]
