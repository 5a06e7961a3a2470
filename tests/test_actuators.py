"""Actuator models and the motor costs and limits (issue 16).

Independent sources: the motor equations written out here with numpy on Pinocchio's rnea
(1e-10), the CasADi integrands against the numeric ones at seeded random states (1e-10), a
10x finer resampling of a trajectory (scipy cubic spline, trapezoid rule) for the electrical
energy (0.5 %), and the smoothing error against its stated bound.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from scipy.interpolate import CubicSpline

from ikopt.config import load_problem
from ikopt.constraints import MotorCurrentLimit, MotorVoltageLimit
from ikopt.costs import CopperLosses, ElectricalEnergy, KineticEnergy, PositiveWork
from ikopt.errors import ConfigError, ModelError, ProblemError
from ikopt.evaluation import JointTrajectory, evaluate
from ikopt.model import build_chain
from ikopt.model.actuators import Actuator, ActuatorSet
from ikopt.model.builtin import planar3r_spec
from ikopt.model.series import NodeSeries
from ikopt.planners import IbgkpPlanner, IbgkpSettings
from ikopt.settings import SettingsError
from tests.electrical_reference import fine_electrical_energy, supply_by_hand
from tests.helpers import CONFIGS, PROBLEMS, assert_close, random_states

TOL = 1e-10
ELECTRICAL = PROBLEMS / "electrical"
#: a planar3r in a vertical plane with one actuator per joint (Coulomb friction and braking on)
MOTOR = Actuator(
    gear_ratio=40.0, torque_constant=0.03, resistance=1.2, rotor_inertia=2e-6,
    viscous_friction=0.002, coulomb_friction=0.01, efficiency=0.85, regeneration=0.4,
)  # fmt: skip
#: a coarse, fast IBGKP (tests only)
COARSE = IbgkpSettings(first_dt=0.08, final_dt=0.04, initial_configurations=12, n_runs=6,
                       processes=1)  # fmt: skip


def vertical_robot(actuators: ActuatorSet | None = None):
    spec = dataclasses.replace(planar3r_spec(), gravity=(0.0, -9.81, 0.0))
    robot = build_chain(spec, source="test: vertical planar3r")
    robot.actuators = actuators if actuators is not None else ActuatorSet.uniform(3, MOTOR)
    return robot


def motor_by_hand(robot, q, qd, qdd, motor: Actuator):
    """tau_m, i, V, P (N, 3) written out from the motor equations on pinocchio.rnea."""
    data = robot.model.createData()
    tau = np.array([pin.rnea(robot.model, data, a, b, c) for a, b, c in zip(q, qd, qdd)])
    G, kt, R = motor.gear_ratio, motor.torque_constant, motor.resistance
    tm = (tau + G**2 * motor.rotor_inertia * qdd + motor.viscous_friction * qd
          + motor.coulomb_friction * np.sign(qd))  # fmt: skip
    i = tm / (G * kt)
    V = kt * G * qd + R * i
    return tm, i, V, V * i


# -- the model --------------------------------------------------------------------------------
def test_actuator_rejects_a_negative_gear_ratio():
    with pytest.raises(SettingsError, match="gear_ratio"):
        Actuator(gear_ratio=-1.0, torque_constant=0.1, resistance=1.0)


def test_actuator_rejects_regeneration_above_one():
    with pytest.raises(SettingsError, match="regeneration"):
        dataclasses.replace(MOTOR, regeneration=1.5)


def test_robot_refuses_actuators_of_the_wrong_count():
    robot = vertical_robot()
    with pytest.raises(ModelError, match="3 actuated joints"):
        robot.actuators = ActuatorSet.uniform(2, MOTOR)


def test_motor_state_matches_the_equations_on_rnea():
    """series.motor (exact) equals the motor equations written out on rnea (1e-10)."""
    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 16)
    motor = NodeSeries(robot, q, qd, qdd).motor
    tm, i, V, P = motor_by_hand(robot, q, qd, qdd, MOTOR)
    for got, want, what in ((motor.torque, tm, "torque"), (motor.current, i, "current"),
                            (motor.voltage, V, "voltage"), (motor.power, P, "power")):  # fmt: skip
        assert_close(got, want, TOL, what)


@pytest.mark.parametrize("regeneration", (0.0, 0.4, 1.0))
def test_electrical_energy_values_are_the_clipped_supply_power(regeneration):
    """ElectricalEnergy.values: sum_i P_i / eta (P > 0), r eta P_i (P < 0) per node (1e-10)."""
    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 7)
    series = NodeSeries(robot, q, qd, qdd)
    P = motor_by_hand(robot, q, qd, qdd, MOTOR)[3]
    assert (P < 0).any() and (P > 0).any()
    want = supply_by_hand(P, MOTOR.efficiency, regeneration).sum(axis=1)
    assert_close(ElectricalEnergy(regeneration=regeneration).values(series), want, TOL)


def test_positive_work_and_copper_losses_values():
    """PositiveWork = sum max(tau_m qd, 0), CopperLosses = sum R i^2 per node (1e-10)."""
    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 8)
    series = NodeSeries(robot, q, qd, qdd)
    tm, i, _, _ = motor_by_hand(robot, q, qd, qdd, MOTOR)
    assert_close(PositiveWork().values(series), np.maximum(tm * qd, 0).sum(axis=1), TOL)
    assert_close(CopperLosses().values(series), (MOTOR.resistance * i**2).sum(axis=1), TOL)


@pytest.mark.parametrize("cost", (ElectricalEnergy(), PositiveWork(), CopperLosses()),
                         ids=lambda c: c.name)  # fmt: skip
def test_symbolic_integrand_matches_the_numeric_smoothed_one(cost):
    """cost.function(robot) (CasADi) equals cost.smoothed_values (numpy on rnea) (1e-10)."""
    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 9)
    fn = cost.function(robot)
    got = np.array([float(fn(a, b, c)) for a, b, c in zip(q, qd, qdd)])
    assert_close(got, cost.smoothed_values(NodeSeries(robot, q, qd, qdd)), TOL, cost.name)


@pytest.mark.parametrize("cls", (MotorCurrentLimit, MotorVoltageLimit), ids=lambda c: c.name)
def test_motor_limit_expression_matches_values_away_from_rest(cls):
    """The SX expression of a motor limit equals the exact values where |qd| >> the width
    (tanh = sign to 1e-12 there) (1e-10)."""
    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 10)
    qd = np.where(np.abs(qd) < 0.5, 0.5, qd)
    con = cls(np.full(3, 1.0))
    sq, sqd, sqdd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3), ca.SX.sym("qdd", 3)
    fn = ca.Function("h", [sq, sqd, sqdd], [con.expression(robot, sq, sqd, sqdd)])
    got = np.array([np.asarray(fn(a, b, c)).ravel() for a, b, c in zip(q, qd, qdd)])
    assert_close(got, con.values(NodeSeries(robot, q, qd, qdd)), TOL, con.name)


def test_motor_cost_needs_actuators():
    """A problem with a motor cost on a robot without actuators fails on one line."""
    problem = load_problem(PROBLEMS / "validation_line.yaml")
    with pytest.raises(ProblemError, match=r"costs\[0\].*actuator"):
        dataclasses.replace(problem, costs=((1.0, ElectricalEnergy()),))


# -- along trajectories ------------------------------------------------------------------------
def quickstart_trajectory(problem):
    """The LSV trajectory of the quick start (dt = 0.01 s) on the validation line."""
    data = np.loadtxt(CONFIGS / "data" / "quickstart_lsv.csv", delimiter=",", skiprows=1)
    return JointTrajectory.from_positions(data[:, 0], data[:, 1:], zero_initial=True)


def test_electrical_energy_agrees_with_a_ten_times_finer_integration():
    """The evaluation's electrical energy of the quick start's LSV motion on the 0.005 s grid
    (IBGKP's final dt of configs/validation_ibgkp.yaml) is within 0.5 % of rnea + the motor
    equations on a 10x finer spline resampling. (The motor costs integrate on central
    differences, second order: -0.011 % here, -0.062 % at 0.01 s; the backward scheme of
    eq. 3-20 gave +0.29 % and +0.59 %.)"""
    problem = load_problem(ELECTRICAL / "validation_line.yaml")
    lsv = quickstart_trajectory(problem)
    spline = CubicSpline(lsv.t, lsv.q, bc_type=((1, np.zeros(3)), "not-a-knot"))
    t = np.linspace(0.0, lsv.t[-1], 201)
    ev = evaluate(problem, JointTrajectory.from_positions(t, spline(t)))
    grid = ev.cost_integrals["electrical_energy"]
    fine = fine_electrical_energy(problem.robot, t, spline(t))
    assert abs(grid - fine) <= 5e-3 * fine, (grid, fine)


def test_backward_scheme_copy_integrates_on_the_grid_nodes():
    """with_scheme("backward") sums the exact integrand at the evaluation's own (backward)
    nodes with the rectangle weights (1e-12 rel), the default on the central scheme differs."""
    problem = load_problem(ELECTRICAL / "validation_line.yaml")
    ev = evaluate(problem, quickstart_trajectory(problem))
    cost = ElectricalEnergy()
    by_hand = float(ev.weights @ cost.values(ev.series))
    assert cost.with_scheme("backward").integral(ev.series, ev.weights) == pytest.approx(
        by_hand, rel=1e-12
    )
    assert abs(cost.integral(ev.series, ev.weights) - by_hand) > 1e-4 * by_hand


def test_unknown_scheme_fails():
    with pytest.raises(ModelError, match="scheme = forward"):
        ElectricalEnergy().with_scheme("forward")


def solve_coarse(problem, cost=None):
    if cost is not None:
        problem = dataclasses.replace(problem, costs=((1.0, cost),))
    return IbgkpPlanner(COARSE, seed=0).solve(problem)


#: IBGKP at the final dt of the reproduction (0.01 s), fewer starts (tests only)
FINE_DT = IbgkpSettings(first_dt=0.08, final_dt=0.01, initial_configurations=12, n_runs=4,
                        processes=1)  # fmt: skip


@pytest.mark.parametrize(
    "regeneration", (pytest.param(0.0, marks=pytest.mark.slow), 1.0)  # r = 0: 12 s
)  # fmt: skip
def test_electrical_optimum_agrees_with_a_ten_times_finer_integration(regeneration):
    """IBGKP's electrical-energy optimum on the validation line at dt = 0.01 s: its evaluated
    energy is within 0.5 % of rnea + the motor equations on the spline through its nodes 10x
    finer. (On the backward scheme the gap was +3.1 % and +7.9 %: the lag between velocity and
    acceleration adds (1/2) sum dqd^T M dqd of spurious inertial work.)"""
    problem = load_problem(ELECTRICAL / "validation_line.yaml")
    ((_, own),) = problem.costs
    cost = ElectricalEnergy(own.smoothing, regeneration=regeneration)
    problem = dataclasses.replace(problem, costs=((1.0, cost),))
    res = IbgkpPlanner(FINE_DT, seed=0).solve(problem)
    assert res.success
    ev = res.evaluation
    grid = ev.cost_integrals["electrical_energy"]
    fine = fine_electrical_energy(problem.robot, ev.trajectory.t, ev.trajectory.q, 10, regeneration)
    assert abs(grid - fine) <= 5e-3 * fine, (grid, fine)


def test_smoothing_error_is_below_its_bound_on_the_validation_line():
    """At the coarse electrical-energy optimum of the validation line (where many joint powers
    sit at the clip), |smoothed - exact| <= the stated bound, for each motor cost."""
    problem = load_problem(ELECTRICAL / "validation_line.yaml")
    ev = solve_coarse(problem).evaluation
    for cost in (ElectricalEnergy(), PositiveWork(), CopperLosses()):
        exact = cost.integral(ev.series, ev.weights)
        smooth = cost.smoothed_integral(ev.series, ev.weights)
        bound = cost.smoothing_bound(ev.series, ev.weights)
        assert abs(smooth - exact) <= bound, (cost.name, smooth, exact, bound)


def test_lifted_clip_is_tight_at_the_optimum():
    """The NLP lifts the braking clip with slacks; at IBGKP's coarse optimum of the validation
    line (braking at many nodes) its objective equals the integral with the exact clip (and the
    smoothed Coulomb sign) to 1e-7 relative: the slacks sit at max(-P, 0) dt."""
    problem = load_problem(ELECTRICAL / "validation_line.yaml")
    ((_, cost),) = problem.costs
    res = solve_coarse(problem)
    assert res.success
    ev = res.evaluation
    objective = res.details["optima"][0]["objective"]
    assert objective == pytest.approx(cost.smoothed_integral(ev.series, ev.weights), rel=1e-7)


def test_clipped_cost_with_a_negative_weight_fails():
    """A weighted sum (a planner's cost override; problems refuse negative weights themselves)
    that subtracts a clipped cost cannot be lifted (its slack would be unbounded): ModelError
    naming the weight."""
    from ikopt.costs import WeightedSum
    from ikopt.transcription.nlp import Transcription

    problem = load_problem(ELECTRICAL / "validation_line.yaml")
    cost = WeightedSum(((1.0, KineticEnergy()), (-0.5, ElectricalEnergy())))
    with pytest.raises(ModelError, match=r"weight = -0\.5"):
        Transcription(problem, 6, cost=cost)


#: IBGKP on the Panda pose line from its fixed start at dt = 0.005 s (tests only: few runs)
PANDA = IbgkpSettings(first_dt=0.08, final_dt=0.005, initial_configurations=1, n_runs=2,
                      processes=1)  # fmt: skip


def panda_problem(cost=None):
    problem = load_problem(ELECTRICAL / "panda_pose_line_fixed.yaml")
    if cost is None:
        return problem
    return dataclasses.replace(problem, costs=((1.0, cost),))


@pytest.fixture(scope="module")
def panda_ke_plan():
    """IBGKP's kinetic-energy optimum on the Panda pose line (fixed start, 0.005 s)."""
    return IbgkpPlanner(PANDA, seed=0).solve(panda_problem(KineticEnergy()))


@pytest.mark.parametrize("regeneration", (0.0, 1.0))
def test_panda_electrical_energy_agrees_with_a_ten_times_finer_integration(
    regeneration, panda_ke_plan
):
    """The electrical energy of IBGKP's kinetic-energy optimum on the Panda pose line (fixed
    start, 0.005 s) is within 0.5 % of rnea + the motor equations on the spline through its
    nodes 10x finer, with and without regeneration (measured -0.02 %)."""
    assert panda_ke_plan.success
    ev = panda_ke_plan.evaluation
    grid = ElectricalEnergy(regeneration=regeneration).integral(ev.series, ev.weights)
    robot, tr = ev.series.robot, ev.trajectory
    fine = fine_electrical_energy(robot, tr.t, tr.q, 10, regeneration)
    assert abs(grid - fine) <= 5e-3 * abs(fine), (grid, fine)


@pytest.mark.slow  # about 80 s
@pytest.mark.parametrize("regeneration", (0.0, 1.0))
def test_panda_electrical_optimum_agrees_and_saves_energy(regeneration, panda_ke_plan):
    """IBGKP minimising the electrical energy on the Panda pose line (fixed start, 0.005 s)
    converges; its energy is within 0.5 % of the 10x finer integration, its smoothing error
    below the stated bound, and it draws less than the kinetic-energy optimum by the same
    measure (REPRODUCTION.md: -2.1 % and -72 %)."""
    ((_, own),) = panda_problem().costs
    cost = ElectricalEnergy(own.smoothing, regeneration=regeneration)
    res = IbgkpPlanner(PANDA, seed=0).solve(panda_problem(cost))
    assert res.success
    ev = res.evaluation
    grid = cost.integral(ev.series, ev.weights)
    robot, tr = ev.series.robot, ev.trajectory
    fine = fine_electrical_energy(robot, tr.t, tr.q, 10, regeneration)
    assert abs(grid - fine) <= 5e-3 * abs(fine), (grid, fine)
    smooth = cost.smoothed_integral(ev.series, ev.weights)
    assert abs(smooth - grid) <= cost.smoothing_bound(ev.series, ev.weights)
    ke = panda_ke_plan.evaluation
    assert grid < cost.integral(ke.series, ke.weights)


def central_by_hand(q: np.ndarray, dt: float):
    """Velocities and accelerations of the central scheme at a rest start, written out: interior
    (q_{k+1} - q_{k-1}) / (2 dt), (q_{k+1} - 2 q_k + q_{k-1}) / dt^2; each end node the mean
    and the difference over its half cell of the face velocities (rest v_0 = 0; the one-sided
    second-order v_N at the end)."""
    qd, qdd = np.empty_like(q), np.empty_like(q)
    for k in range(1, len(q) - 1):
        qd[k] = (q[k + 1] - q[k - 1]) / (2 * dt)
        qdd[k] = (q[k + 1] - 2 * q[k] + q[k - 1]) / dt**2
    v_half = (q[1] - q[0]) / dt
    qd[0], qdd[0] = v_half / 2, v_half / (dt / 2)
    v_last, v_end = (q[-1] - q[-2]) / dt, (3 * q[-1] - 4 * q[-2] + q[-3]) / (2 * dt)
    qd[-1], qdd[-1] = (v_last + v_end) / 2, (v_end - v_last) / (dt / 2)
    return qd, qdd


def test_summary_reports_the_electrical_metrics():
    """Evaluation.summary has the electrical block when the robot has actuators, and its peak
    current and voltage are the largest |i|, |V| of the motor equations written out here on
    the central scheme's velocities and accelerations, the nodes the energy integrates on and
    the limits hold at (1e-10)."""
    problem = load_problem(ELECTRICAL / "validation_line.yaml")
    traj = quickstart_trajectory(problem)
    out = evaluate(problem, traj).summary()["electrical"]
    act = problem.robot.actuators.actuators[0]
    qd, qdd = central_by_hand(traj.q, traj.dt)
    _, i, V, _ = motor_by_hand(problem.robot, traj.q, qd, qdd, act)
    assert_close(out["peak_current_A"], np.abs(i).max(), TOL)
    assert_close(out["peak_voltage_V"], np.abs(V).max(), TOL)
    assert out["electrical_energy_full_regeneration_J"] <= out["electrical_energy_J"]
    plain = load_problem(PROBLEMS / "validation_line.yaml")
    assert "electrical" not in evaluate(plain, traj).summary()


@pytest.mark.parametrize("cls", (MotorCurrentLimit, MotorVoltageLimit), ids=lambda c: c.name)
def test_motor_limit_is_active_and_kept(cls):
    """With the limit at 80 % of the unconstrained optimum's peak, IBGKP's optimum keeps it to
    1e-6 (exact evaluation on the central scheme's nodes, written out independently in
    test_summary_reports_the_electrical_metrics) and touches it (within 1e-4 of the limit).
    With the NLP's limit on the backward scheme's nodes instead, both cases fail here."""
    problem = load_problem(ELECTRICAL / "validation_line.yaml")
    problem = dataclasses.replace(problem, costs=((1.0, KineticEnergy()),))
    free = solve_coarse(problem).evaluation
    con = cls(np.full(3, 1.0))
    peak = np.abs(con.values(con.on_scheme(free.series))).max(axis=0)
    limit = 0.8 * peak.max()
    limited = dataclasses.replace(problem, constraints=(cls(np.full(3, limit)),))
    res = solve_coarse(limited)
    assert res.success
    values = np.abs(con.values(con.on_scheme(res.evaluation.series)))
    assert res.evaluation.violations[cls.name] <= 1e-6
    assert values.max() >= limit - 1e-4


# -- YAML -------------------------------------------------------------------------------------
def write_problem(tmp_path, robot: str, extra: str = "", cost: str = "electrical_energy"):
    text = f"""name: t
robot:
{robot}
task: {{kind: line, start: [0.4678, 0.0], end: [0.0983, 0.1526], duration: 1.0}}
cost: {cost}
{extra}
"""
    path = tmp_path / "p.yaml"
    path.write_text(text)
    return path


ONE_MOTOR = """  builtin: planar3r
  actuators: {gear_ratio: 50, torque_constant: 0.025, resistance: 1.5, max_current: 2.0}"""


def test_yaml_one_actuator_mapping_is_every_joint(tmp_path):
    robot = load_problem(write_problem(tmp_path, ONE_MOTOR)).robot
    assert len(robot.actuators) == 3
    assert np.all(robot.actuators.gear == 50.0)


def test_yaml_actuator_list_of_the_wrong_length_fails(tmp_path):
    robot = """  builtin: planar3r
  actuators: [{gear_ratio: 50, torque_constant: 0.025, resistance: 1.5}]"""
    with pytest.raises(ConfigError, match=r"p\.yaml: robot\.actuators = .*expected 3"):
        load_problem(write_problem(tmp_path, robot))


def test_yaml_bad_actuator_value_names_its_key(tmp_path):
    robot = """  builtin: planar3r
  actuators: {gear_ratio: 50, torque_constant: 0.025, resistance: 1.5, efficiency: 1.2}"""
    with pytest.raises(ConfigError, match=r"robot\.actuators\.efficiency = 1\.2: must be in"):
        load_problem(write_problem(tmp_path, robot))


def test_yaml_electrical_cost_without_actuators_fails(tmp_path):
    with pytest.raises(ConfigError, match=r"p\.yaml: cost = .*actuators"):
        load_problem(write_problem(tmp_path, "  builtin: planar3r"))


def test_yaml_motor_current_robot_takes_the_ratings(tmp_path):
    extra = "constraints: {motor_current: robot, motor_voltage: 12.0}"
    problem = load_problem(write_problem(tmp_path, ONE_MOTOR, extra))
    current = problem.constraint("motor_current")
    assert np.all(current.limit == 2.0)
    assert np.all(problem.constraint("motor_voltage").limit == 12.0)


def test_yaml_motor_voltage_robot_without_a_rating_fails(tmp_path):
    extra = "constraints: {motor_voltage: robot}"
    with pytest.raises(ConfigError, match=r"constraints\.motor_voltage = 'robot'"):
        load_problem(write_problem(tmp_path, ONE_MOTOR, extra))


def test_yaml_smoothing_on_a_plain_cost_fails(tmp_path):
    cost = "{kind: kinetic_energy, smoothing: {velocity: 0.1}}"
    with pytest.raises(ConfigError, match=r"only the motor costs"):
        load_problem(write_problem(tmp_path, ONE_MOTOR, cost=cost))


def test_yaml_smoothing_sets_the_width(tmp_path):
    cost = "{kind: electrical_energy, smoothing: {velocity: 0.05}}"
    ((_, c),) = load_problem(write_problem(tmp_path, ONE_MOTOR, cost=cost)).costs
    assert c.smoothing.velocity == 0.05


def test_yaml_smoothing_power_width_is_refused(tmp_path):
    """The clip is lifted, not smoothed: a power width is an unknown key."""
    cost = "{kind: electrical_energy, smoothing: {velocity: 0.05, power: 0.1}}"
    with pytest.raises(ConfigError, match="power"):
        load_problem(write_problem(tmp_path, ONE_MOTOR, cost=cost))


def test_motor_limit_expression_uses_its_own_smoothing_near_rest():
    """Near rest (|qd| below the width) the SX current of a motor limit is the smoothed motor
    equation with the limit's own width: (tau + G^2 J_r qdd + b qd + f_c tanh(qd / delta))
    / (G k_t) on rnea, delta = 0.05 rad/s, not the exact sign (1e-10)."""
    from ikopt.model.actuators import Smoothing

    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 31)
    qd = 0.05 * np.linspace(-0.9, 0.9, qd.size).reshape(qd.shape)
    con = MotorCurrentLimit(np.full(3, 1.0), Smoothing(velocity=0.05))
    sq, sqd, sqdd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3), ca.SX.sym("qdd", 3)
    fn = ca.Function("h", [sq, sqd, sqdd], [con.expression(robot, sq, sqd, sqdd)])
    got = np.array([np.asarray(fn(a, b, c)).ravel() for a, b, c in zip(q, qd, qdd)])
    data = robot.model.createData()
    tau = np.array([pin.rnea(robot.model, data, a, b, c) for a, b, c in zip(q, qd, qdd)])
    G, m = MOTOR.gear_ratio, MOTOR
    tm = (tau + G**2 * m.rotor_inertia * qdd + m.viscous_friction * qd
          + m.coulomb_friction * np.tanh(qd / 0.05))  # fmt: skip
    assert_close(got, tm / (G * m.torque_constant), TOL, "smoothed current")


def test_electrical_energy_describes_scheme_smoothing_clip_and_regeneration():
    """describe(): kind, unit [J], the difference scheme, the smoothing width [rad/s], the
    lifted clip, and the regeneration only when it overrides the actuators' own."""
    from ikopt.model.actuators import Smoothing

    assert ElectricalEnergy().describe() == {
        "kind": "electrical_energy", "unit": "J", "scheme": "central",
        "smoothing": {"velocity_rad_s": 0.01}, "clip": "lifted"}  # fmt: skip
    cost = ElectricalEnergy(Smoothing(velocity=0.02), regeneration=0.4).with_scheme("backward")
    assert cost.describe() == {
        "kind": "electrical_energy", "unit": "J", "scheme": "backward",
        "smoothing": {"velocity_rad_s": 0.02}, "clip": "lifted", "regeneration": 0.4}  # fmt: skip


def test_motor_cost_repr_names_the_class_and_its_smoothing():
    from ikopt.model.actuators import Smoothing

    assert repr(PositiveWork(Smoothing(velocity=0.02))) == "PositiveWork(Smoothing(velocity=0.02))"


def test_electrical_smoothing_bound_per_node_is_its_stated_formula():
    """ElectricalEnergy.node_bound per node and joint is (1/eta) [d |qd| + R k^2 d (2 |tau_m|
    + d)], k = 1/(G k_t), d = f_c (1 - tanh(|qd| / delta)), written out here on rnea's motor
    torques (1e-10 relative)."""
    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 32)
    qd = qd * np.linspace(0.0005, 0.015, len(qd))[:, None]  # within 3 widths of rest
    tm = motor_by_hand(robot, q, qd, qdd, MOTOR)[0]
    delta = 1e-2
    d = MOTOR.coulomb_friction * (1.0 - np.tanh(np.abs(qd) / delta))
    k = 1.0 / (MOTOR.gear_ratio * MOTOR.torque_constant)
    want = (d * np.abs(qd) + MOTOR.resistance * k**2 * d * (2.0 * np.abs(tm) + d)) / MOTOR.efficiency
    series = NodeSeries(robot, q, qd, qdd)
    got = ElectricalEnergy().node_bound(robot.actuators, series.motor, qd)
    assert np.all(want > 0)
    assert_close(got, want, TOL, "node bound")


def test_positive_work_smoothing_bound_per_node_is_its_stated_formula():
    """PositiveWork.node_bound per node and joint is d |qd|, d = f_c (1 - tanh(|qd| / delta))
    the Coulomb torque's smoothing error, written out here (1e-10 relative)."""
    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 36)
    qd = qd * np.linspace(0.0005, 0.015, len(qd))[:, None]  # within 3 widths of rest
    d = MOTOR.coulomb_friction * (1.0 - np.tanh(np.abs(qd) / 1e-2))
    series = NodeSeries(robot, q, qd, qdd)
    got = PositiveWork().node_bound(robot.actuators, series.motor, qd)
    assert np.all(d * np.abs(qd) > 0)
    assert_close(got, d * np.abs(qd), TOL, "node bound")


def test_smoothing_bound_of_nodes_without_a_grid_weights_the_node_bounds():
    """On nodes without a grid (no central twin) smoothing_bound is the given weights [s] times
    the per-node sum over the joints of the stated bound (1/eta) [d |qd| + R k^2 d (2 |tau_m| +
    d)] written out here on rnea (1e-10 relative)."""
    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 33)
    qd = qd * np.linspace(0.0005, 0.015, len(qd))[:, None]
    tm = motor_by_hand(robot, q, qd, qdd, MOTOR)[0]
    d = MOTOR.coulomb_friction * (1.0 - np.tanh(np.abs(qd) / 1e-2))
    k = 1.0 / (MOTOR.gear_ratio * MOTOR.torque_constant)
    node = (d * np.abs(qd) + MOTOR.resistance * k**2 * d * (2.0 * np.abs(tm) + d)) / MOTOR.efficiency
    weights = np.random.default_rng(33).uniform(0.001, 0.01, len(q))
    got = ElectricalEnergy().smoothing_bound(NodeSeries(robot, q, qd, qdd), weights)
    assert_close(got, float(weights @ node.sum(axis=1)), TOL, "smoothing bound")


@pytest.mark.parametrize("smoothed", (False, True), ids=("exact", "smoothed"))
def test_motor_integrals_of_nodes_without_a_grid_use_the_given_weights(smoothed):
    """On nodes without a grid PositiveWork's integral (exact sign) and smoothed integral
    (tanh(qd / 0.01)) are the given weights [s] times sum_i max(tau_m,i qd_i, 0), tau_m
    written out here on rnea (1e-10 relative)."""
    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 34)
    qd = qd * np.linspace(0.002, 0.2, len(qd))[:, None]  # from within the width to 0.4 rad/s
    data = robot.model.createData()
    tau = np.array([pin.rnea(robot.model, data, a, b, c) for a, b, c in zip(q, qd, qdd)])
    m = MOTOR
    sign = np.tanh(qd / 1e-2) if smoothed else np.sign(qd)
    tm = (tau + m.gear_ratio**2 * m.rotor_inertia * qdd + m.viscous_friction * qd
          + m.coulomb_friction * sign)  # fmt: skip
    weights = np.random.default_rng(34).uniform(0.001, 0.01, len(q))
    want = float(weights @ np.maximum(tm * qd, 0.0).sum(axis=1))
    series = NodeSeries(robot, q, qd, qdd)
    cost = PositiveWork()
    got = cost.smoothed_integral(series, weights) if smoothed else cost.integral(series, weights)
    assert_close(got, want, TOL, "integral")


def test_copper_losses_lifted_is_its_smooth_integrand_with_nothing_clipped():
    """CopperLosses has no clip: lifted() is sum_i R i_i^2 (i from the smoothed motor torque,
    tanh(qd / 0.01), written out here on rnea; 1e-10 relative) with no weights and an empty
    (0 x 1) clipped column."""
    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 35)
    qd = qd * np.linspace(0.002, 0.2, len(qd))[:, None]
    sq, sqd, sqdd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3), ca.SX.sym("qdd", 3)
    lifted = CopperLosses().lifted(robot, sq, sqd, sqdd)
    assert lifted.size == 0 and lifted.weights.shape == (0,)
    assert lifted.clipped.shape == (0, 1)
    fn = ca.Function("copper", [sq, sqd, sqdd], [lifted.smooth])
    got = np.array([float(fn(a, b, c)) for a, b, c in zip(q, qd, qdd)])
    data = robot.model.createData()
    tau = np.array([pin.rnea(robot.model, data, a, b, c) for a, b, c in zip(q, qd, qdd)])
    m = MOTOR
    tm = (tau + m.gear_ratio**2 * m.rotor_inertia * qdd + m.viscous_friction * qd
          + m.coulomb_friction * np.tanh(qd / 1e-2))  # fmt: skip
    i = tm / (m.gear_ratio * m.torque_constant)
    assert_close(got, (m.resistance * i**2).sum(axis=1), TOL, "copper losses")


def test_electrical_summary_of_nodes_without_a_grid_integrates_with_the_given_weights():
    """On nodes without a grid electrical_summary's energies are the given weights [s] times
    the per-node sums written out here on rnea: the supply power with the motors' own
    regeneration (0.4), none and full, the positive work max(tau_m qd, 0) and the copper
    losses R i^2 (1e-10 relative), each under its key."""
    from ikopt.evaluation import electrical_summary

    robot = vertical_robot()
    q, qd, qdd = random_states(robot, 20, 37)
    tm, i, _, P = motor_by_hand(robot, q, qd, qdd, MOTOR)
    weights = np.random.default_rng(37).uniform(0.001, 0.01, len(q))
    out = electrical_summary(NodeSeries(robot, q, qd, qdd), weights)
    eta = MOTOR.efficiency
    want = {"electrical_energy_J": supply_by_hand(P, eta, MOTOR.regeneration),
            "electrical_energy_no_regeneration_J": supply_by_hand(P, eta, 0.0),
            "electrical_energy_full_regeneration_J": supply_by_hand(P, eta, 1.0),
            "positive_work_J": np.maximum(tm * qd, 0.0),
            "copper_losses_J": MOTOR.resistance * i**2}  # fmt: skip
    for key, node in want.items():
        assert_close(out[key], float(weights @ node.sum(axis=1)), TOL, key)


def test_summary_reports_the_peak_current_and_voltage_of_every_joint():
    """The electrical block's per-joint peaks are max |i_j|, max |V_j| over the nodes of the
    motor equations written out here on the central scheme's velocities and accelerations
    (1e-10), one per actuated joint."""
    problem = load_problem(ELECTRICAL / "validation_line.yaml")
    traj = quickstart_trajectory(problem)
    out = evaluate(problem, traj).summary()["electrical"]
    act = problem.robot.actuators.actuators[0]
    qd, qdd = central_by_hand(traj.q, traj.dt)
    _, i, V, _ = motor_by_hand(problem.robot, traj.q, qd, qdd, act)
    assert len(out["peak_current_per_joint_A"]) == problem.robot.nv
    assert_close(np.array(out["peak_current_per_joint_A"]), np.abs(i).max(axis=0), TOL)
    assert_close(np.array(out["peak_voltage_per_joint_V"]), np.abs(V).max(axis=0), TOL)


def test_summary_electrical_energy_is_the_no_regeneration_one_for_motors_without_it():
    """The validation line's motors regenerate nothing (r = 0): the electrical energy with
    the actuators' own r equals the one without regeneration (1e-12 relative), and full
    recovery (r = 1) draws strictly less (the motion brakes)."""
    problem = load_problem(ELECTRICAL / "validation_line.yaml")
    assert all(a.regeneration == 0.0 for a in problem.robot.actuators.actuators)
    out = evaluate(problem, quickstart_trajectory(problem)).summary()["electrical"]
    own, none = out["electrical_energy_J"], out["electrical_energy_no_regeneration_J"]
    assert own == pytest.approx(none, rel=1e-12)
    assert out["electrical_energy_full_regeneration_J"] < none - 1e-9


def test_electrical_energy_lifts_the_clip_of_every_joint_with_a_positive_weight():
    """Motors with eta = 0.85 and r = 0.4: the lifted integrand clips all 3 terminal powers
    with weight 1/eta - r eta (1e-15); lossless motors with full recovery (eta = r = 1,
    weight 0) clip nothing."""
    sq, sqd, sqdd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3), ca.SX.sym("qdd", 3)
    lifted = ElectricalEnergy().lifted(vertical_robot(), sq, sqd, sqdd)
    assert lifted.size == 3 and lifted.clipped.shape == (3, 1)
    w = 1.0 / MOTOR.efficiency - MOTOR.regeneration * MOTOR.efficiency
    assert np.max(np.abs(lifted.weights - w)) <= 1e-15
    ideal = dataclasses.replace(MOTOR, efficiency=1.0, regeneration=1.0)
    robot = vertical_robot(ActuatorSet.uniform(3, ideal))
    assert ElectricalEnergy().lifted(robot, sq, sqd, sqdd).size == 0


def test_electrical_energy_refuses_a_regeneration_above_one():
    with pytest.raises(ModelError) as err:
        ElectricalEnergy(regeneration=1.5)
    assert str(err.value) == "electrical_energy: regeneration = 1.5: not in [0, 1]"
