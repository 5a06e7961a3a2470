"""ikopt.costs: every integrand, evaluated through ``cost.function(robot)``, against Pinocchio's
numeric algorithms on ``robot.model`` (computeKineticEnergy, rnea) at seeded random states.

Tolerance: 1e-10, element-wise relative above 1 (``assert_close``).
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from ikopt.config import load_problem
from ikopt.config.parse import Reader
from ikopt.config.registry import COSTS, make_cost
from ikopt.costs import (
    KineticEnergy,
    SquaredTorque,
    SquaredTorqueFriction,
    WeightedSum,
    objective,
)
from tests.helpers import PROBLEMS, assert_close, get_robot, random_states

TOL = 1e-10
SAMPLES = 20
#: planar3r (horizontal), planar3r in a vertical plane (gravity), the Panda (gravity, URDF
#: damping as friction), and case 3a's planar3r with 0.3 N m s/rad viscous friction.
ROBOTS = ("planar3r", "planar3r_vertical", "panda", "planar3r_friction")


def robot_named(name: str):
    if name == "planar3r_friction":
        return case_3a_robot()
    return get_robot(name)


@functools.cache
def case_3a_robot():
    robot = load_problem(PROBLEMS / "global" / "case_3a.yaml").robot
    assert np.allclose(robot.friction, 0.3)  # the test needs a nonzero friction
    return robot


@functools.cache
def states(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Seeded random (q, qd, qdd): q uniform within finite joint limits, else [-pi, pi]."""
    return random_states(robot_named(name), SAMPLES, sum(map(ord, name)))


def integrand_values(cost, robot, q, qd, qdd) -> np.ndarray:
    """The integrand at each state through ``cost.function(robot)``."""
    return evaluate_fn(cost.function(robot), q, qd, qdd)


def integrand_values_direct(cost, robot, q, qd, qdd) -> np.ndarray:
    """The integrand at each state through ``cost.integrand`` wrapped in a validly named
    CasADi function (what the transcription does), bypassing ``cost.function``."""
    sq, sqd, sqdd = ca.SX.sym("q", robot.nq), ca.SX.sym("qd", robot.nv), ca.SX.sym("a", robot.nv)
    fn = ca.Function("G", [sq, sqd, sqdd], [cost.integrand(robot, sq, sqd, sqdd)])
    return evaluate_fn(fn, q, qd, qdd)


def evaluate_fn(fn, q, qd, qdd) -> np.ndarray:
    return np.array([float(fn(a, b, c)) for a, b, c in zip(q, qd, qdd)])


def pin_kinetic(robot, q, qd) -> np.ndarray:
    data = robot.model.createData()
    return np.array([pin.computeKineticEnergy(robot.model, data, a, b) for a, b in zip(q, qd)])


def pin_torques(robot, q, qd, qdd) -> np.ndarray:
    data = robot.model.createData()
    return np.array([pin.rnea(robot.model, data, a, b, c).copy() for a, b, c in zip(q, qd, qdd)])


@pytest.mark.parametrize("name", ROBOTS)
def test_kinetic_energy_integrand_matches_pinocchio(name):
    """KineticEnergy's integrand equals pinocchio.computeKineticEnergy (1e-10)."""
    robot = robot_named(name)
    q, qd, qdd = states(name)
    assert_close(
        integrand_values(KineticEnergy(), robot, q, qd, qdd), pin_kinetic(robot, q, qd), TOL, name
    )


@pytest.mark.parametrize("name", ROBOTS)
def test_squared_torque_integrand_matches_rnea(name):
    """SquaredTorque's integrand equals ||pinocchio.rnea||^2 (1e-10)."""
    robot = robot_named(name)
    q, qd, qdd = states(name)
    expected = np.sum(pin_torques(robot, q, qd, qdd) ** 2, axis=1)
    assert_close(integrand_values(SquaredTorque(), robot, q, qd, qdd), expected, TOL, name)


@pytest.mark.parametrize("name", ROBOTS)
def test_squared_torque_friction_integrand_matches_rnea_plus_friction(name):
    """SquaredTorqueFriction's integrand equals ||rnea + friction * qd||^2 (1e-10)."""
    robot = robot_named(name)
    q, qd, qdd = states(name)
    expected = np.sum((pin_torques(robot, q, qd, qdd) + robot.friction * qd) ** 2, axis=1)
    got = integrand_values(SquaredTorqueFriction(), robot, q, qd, qdd)
    assert_close(got, expected, TOL, name)


def test_friction_term_is_exercised():
    """On case 3a's robot the friction integrand differs from the frictionless one (> 1e-3 rel)."""
    robot = case_3a_robot()
    q, qd, qdd = states("planar3r_friction")
    plain = integrand_values(SquaredTorque(), robot, q, qd, qdd)
    fric = integrand_values(SquaredTorqueFriction(), robot, q, qd, qdd)
    assert np.all(np.abs(fric - plain) > 1e-3 * np.abs(plain))


@pytest.mark.parametrize("name", ROBOTS)
def test_weighted_sum_integrand_matches_weighted_pinocchio_values(name):
    """objective of three weighted terms is their weighted Pinocchio sum (1e-10)."""
    robot = robot_named(name)
    q, qd, qdd = states(name)
    w = (0.7, 2.5, 0.125)
    cost = objective(
        [
            (w[0], KineticEnergy()),
            (w[1], SquaredTorque()),
            (w[2], SquaredTorqueFriction()),
        ]
    )
    assert isinstance(cost, WeightedSum)
    tau = pin_torques(robot, q, qd, qdd)
    expected = (
        w[0] * pin_kinetic(robot, q, qd)
        + w[1] * np.sum(tau**2, axis=1)
        + w[2] * np.sum((tau + robot.friction * qd) ** 2, axis=1)
    )
    assert_close(integrand_values_direct(cost, robot, q, qd, qdd), expected, TOL, name)


def test_single_weighted_term_is_scaled():
    """A single term with weight 3 gives three times the Pinocchio kinetic energy (1e-10)."""
    robot = get_robot("planar3r")
    q, qd, qdd = states("planar3r")
    cost = objective([(3.0, KineticEnergy())])
    assert isinstance(cost, WeightedSum)
    expected = 3 * pin_kinetic(robot, q, qd)
    assert_close(integrand_values_direct(cost, robot, q, qd, qdd), expected, TOL)


def test_weighted_sum_function_evaluates():
    """cost.function(robot) of a WeightedSum builds and matches the Pinocchio sum (1e-10)."""
    robot = get_robot("planar3r")
    q, qd, qdd = states("planar3r")
    cost = objective([(0.7, KineticEnergy()), (2.5, SquaredTorque())])
    expected = 0.7 * pin_kinetic(robot, q, qd) + 2.5 * np.sum(
        pin_torques(robot, q, qd, qdd) ** 2, axis=1
    )
    assert_close(integrand_values(cost, robot, q, qd, qdd), expected, TOL)


@pytest.mark.parametrize("name", sorted(COSTS))
def test_single_unit_term_is_the_plain_cost(name):
    """objective of one unit-weight term is the cost itself, and the YAML registry's
    make_cost builds the registered class (exact type)."""
    cost = objective([(1.0, COSTS[name]())])
    assert type(cost) is COSTS[name]
    built = make_cost(name, Reader("test"), "cost")
    assert type(built) is COSTS[name]
    assert built.name == name


def test_squared_torque_ignores_unactuated_coordinates():
    """On planar3r_floating only actuated rnea components enter SquaredTorque (1e-10)."""
    robot = get_robot("planar3r_floating")
    assert not np.all(robot.actuated)
    rng = np.random.default_rng(3)
    q = rng.uniform(-np.pi, np.pi, size=(SAMPLES, robot.nq))
    qd = rng.uniform(-2.0, 2.0, size=(SAMPLES, robot.nv))
    qdd = rng.uniform(-5.0, 5.0, size=(SAMPLES, robot.nv))
    tau = pin_torques(robot, q, qd, qdd)
    actuated = np.sum(tau[:, robot.actuated] ** 2, axis=1)
    everything = np.sum(tau**2, axis=1)
    # the base's generalised forces are not negligible, so leaving them in would be detected
    assert np.all(everything - actuated > 1e-3 * everything)
    got = integrand_values(SquaredTorque(), robot, q, qd, qdd)
    assert_close(got, actuated, TOL, "floating")
    got_f = integrand_values(SquaredTorqueFriction(), robot, q, qd, qdd)
    assert_close(got_f, actuated, TOL, "floating, zero friction")


def test_kinetic_energy_of_floating_robot_counts_the_base():
    """KineticEnergy on planar3r_floating includes the base motion (Pinocchio, 1e-10)."""
    robot = get_robot("planar3r_floating")
    rng = np.random.default_rng(4)
    q = rng.uniform(-np.pi, np.pi, size=(SAMPLES, robot.nq))
    qd = rng.uniform(-2.0, 2.0, size=(SAMPLES, robot.nv))
    got = integrand_values(KineticEnergy(), robot, q, qd, np.zeros_like(qd))
    assert_close(got, pin_kinetic(robot, q, qd), TOL, "floating")


# -- gaps found by mutation testing (docs/mutation-testing.md) ----------------------------------
def _pinocchio_ke_and_torque(robot, q, qd, qdd, friction: bool):
    """Per node: 0.5 qd^T M qd [J] (CRBA) and ||rnea (+ friction qd)||^2 [N^2 m^2] (Pinocchio)."""
    model, data = robot.model, robot.model.createData()
    ke, tau2 = [], []
    for a, b, c in zip(q, qd, qdd):
        M = pin.crba(model, data, a)
        M = np.triu(M) + np.triu(M, 1).T
        ke.append(0.5 * b @ M @ b)
        tau = pin.rnea(model, data, a, b, c) + (robot.friction * b if friction else 0.0)
        tau2.append(float(np.sum(tau**2)))
    return np.array(ke), np.array(tau2)


@pytest.mark.parametrize("friction", (False, True))
def test_numeric_values_and_integral_against_pinocchio(friction):
    """values() of the kinetic energy and squared torque (with and without friction) are
    Pinocchio's per node, and integral(weights) is weights @ those (1e-10)."""
    from ikopt.model.series import NodeSeries

    robot = case_3a_robot()
    q, qd, qdd = states("planar3r_friction")
    series = NodeSeries(robot, q, qd, qdd)
    ke, tau2 = _pinocchio_ke_and_torque(robot, q, qd, qdd, friction)
    torque = SquaredTorqueFriction() if friction else SquaredTorque()
    weights = np.linspace(0.01, 0.03, len(q))
    assert_close(torque.values(series), tau2, TOL, "torque values")
    assert_close(KineticEnergy().values(series), ke, TOL, "KE values")
    assert abs(torque.integral(series, weights) - weights @ tau2) <= TOL * abs(weights @ tau2)
    assert abs(KineticEnergy().integral(series, weights) - weights @ ke) <= TOL * (weights @ ke)


def test_weighted_sum_values_integral_and_identity():
    """0.7 KE + 0.3 torque: values, integral and integrand are the weighted sums of the terms'
    (1e-12), name, unit ("mixed"), friction and describe() follow the terms."""
    from ikopt.model.series import NodeSeries

    robot = case_3a_robot()
    q, qd, qdd = states("planar3r_friction")
    series = NodeSeries(robot, q, qd, qdd)
    ke, tq = KineticEnergy(), SquaredTorqueFriction()
    s = WeightedSum([(0.7, ke), (0.3, tq)])
    weights = np.full(len(q), 0.02)
    assert_close(s.values(series), 0.7 * ke.values(series) + 0.3 * tq.values(series), 1e-12, "v")
    expected = 0.7 * ke.integral(series, weights) + 0.3 * tq.integral(series, weights)
    assert abs(s.integral(series, weights) - expected) <= 1e-12 * abs(expected)
    direct = integrand_values(s, robot, q, qd, qdd)
    terms = 0.7 * integrand_values(ke, robot, q, qd, qdd) + 0.3 * integrand_values(tq, robot, q, qd, qdd)
    assert_close(direct, terms, 1e-12, "integrand")
    assert s.name == "0.7*kinetic_energy+0.3*torque_friction" and s.unit == "mixed"
    assert s.friction is True and s.requires_actuators is False
    assert s.describe() == {"kind": "weighted_sum", "terms": [
        {"weight": 0.7, "kind": "kinetic_energy", "unit": "J s"},
        {"weight": 0.3, "kind": "torque_friction", "unit": "N^2 m^2 s"}]}  # fmt: skip
    same = WeightedSum([(2.0, SquaredTorque()), (1.0, SquaredTorque())])
    assert same.unit == "N^2 m^2 s" and not same.friction


def test_objective_keeps_a_single_unit_term_and_sums_the_others():
    ke = KineticEnergy()
    assert objective([(1.0, ke)]) is ke
    assert isinstance(objective([(2.0, ke)]), WeightedSum)
    assert objective([(2.0, ke)]).name == "2*kinetic_energy"


def test_cost_lifted_has_no_clips_and_is_the_integrand():
    """A cost without clipped parts lifts to its integrand, no weights and an empty clip
    column; describe() and repr name it."""
    robot = get_robot("planar3r")
    q, qd, qdd = states("planar3r")
    sq, sqd, sqdd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3), ca.SX.sym("qdd", 3)
    for cost in (KineticEnergy(), SquaredTorque()):  # the torque's integrand needs qdd
        lifted = cost.lifted(robot, sq, sqd, sqdd)
        assert lifted.size == 0 and lifted.clipped.shape == (0, 1)
        fn = ca.Function("smooth", [sq, sqd, sqdd], [lifted.smooth])
        assert_close(evaluate_fn(fn, q, qd, qdd), integrand_values(cost, robot, q, qd, qdd),
                     1e-12, "lifted")  # fmt: skip
    assert KineticEnergy().describe() == {"kind": "kinetic_energy", "unit": "J s"}
    assert repr(SquaredTorque()) == "SquaredTorque()"


def test_integrand_function_is_named_with_named_inputs_and_output():
    """cost.function(robot): a CasADi function named integrand_<cost name, non-word characters
    as _>, inputs q, qd, qdd and output G."""
    robot = get_robot("planar3r")
    f = WeightedSum([(0.7, KineticEnergy()), (0.3, SquaredTorque())]).function(robot)
    assert f.name() == "integrand_0_7_kinetic_energy_0_3_torque"
    assert f.name_in() == ["q", "qd", "qdd"] and f.name_out() == ["G"]
    assert KineticEnergy().function(robot).name() == "integrand_kinetic_energy"


def test_positive_work_clips_the_mechanical_power_with_unit_weights():
    """PositiveWork's lifted parts: no smooth part (0 * p), weight 1 per joint, clipped p = the
    mechanical power tau_m qd [W] (the integrand sum max(p, 0))."""
    from types import SimpleNamespace

    from ikopt.costs import PositiveWork

    p = np.array([1.5, -2.0, 0.0])  # a joint at rest: p = 0
    smooth, weights, clipped = PositiveWork().clip_parts([object()] * 3, SimpleNamespace(mechanical=p))
    assert np.all(smooth == 0.0) and weights.tolist() == [1.0, 1.0, 1.0]
    assert clipped is p
