"""The Python API: a cost and a path constraint defined here reach IBGKP, a local method and
the evaluation; Python and YAML users get the same one-line errors; the entry points are
documented."""

from __future__ import annotations

import inspect
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

import ikopt
from ikopt.errors import ConfigError, ProblemError
from ikopt.settings import SettingsError

ROOT = Path(__file__).resolve().parents[1]
VALIDATION = ROOT / "problems" / "validation_line.yaml"


class ElbowEffort(ikopt.Cost):
    """A cost only this test knows: G = (qd_2 qdd_2)^2 [rad^2/s^6] of the second joint."""

    name = "elbow_effort"
    unit = "rad^2/s^5"

    def integrand(self, robot, q, qd, qdd):
        return (qd[1] * qdd[1]) ** 2

    def values(self, series):
        return (series.qd[:, 1] * series.qdd[:, 1]) ** 2


class WristBelowShoulder(ikopt.Constraint):
    """A path constraint only this test knows: the third joint's angle relative to the first,
    q_3 - q_1 <= bound [rad]."""

    name = "wrist_below_shoulder"
    unit = "rad"

    def __init__(self, bound: float) -> None:
        self.bound = bound

    def expression(self, robot, q, qd, qdd):
        return ca.vertcat(q[2] - q[0])

    def bounds(self):
        return np.array([-np.inf]), np.array([self.bound])

    def values(self, series):
        return (series.q[:, 2] - series.q[:, 0])[:, None]


@pytest.fixture(scope="module")
def base():
    return ikopt.load_problem(VALIDATION)


def custom_problem(base, bound):
    return ikopt.Problem(
        name="custom", robot=base.robot, task=base.task,
        costs=[(1.0, ikopt.KineticEnergy()), (1e-3, ElbowEffort())],
        constraints=[WristBelowShoulder(bound)],
    )  # fmt: skip


@pytest.fixture(scope="module")
def free_optimum(base):
    return ikopt.plan(base, "ibgkp", final_dt=0.04, n_runs=12)


def test_custom_cost_and_constraint_in_ibgkp(base, free_optimum):
    q = free_optimum.trajectory.q
    free_max = float(np.max(q[:, 2] - q[:, 0]))
    bound = free_max - 0.2  # the free optimum breaks it: the constraint must act
    result = ikopt.plan(custom_problem(base, bound), "ibgkp", final_dt=0.04, n_runs=12)
    assert result.success
    q = result.trajectory.q
    assert np.max(q[:, 2] - q[:, 0]) <= bound + 1e-6
    # the free optimum is outside the constrained set, so the constrained plan pays for it
    ke = result.evaluation.kinetic_energy_integral
    assert ke >= free_optimum.evaluation.kinetic_energy_integral * (1 - 1e-9)
    # the objective IBGKP minimised is the weighted sum, recomputed independently here
    traj, dt = result.trajectory, result.trajectory.dt
    effort = dt * np.sum((traj.qd[:, 1] * traj.qdd[:, 1]) ** 2)
    assert result.evaluation.objective == pytest.approx(ke + 1e-3 * effort, rel=1e-10)
    assert result.evaluation.cost_integrals["elbow_effort"] == pytest.approx(effort, rel=1e-10)


def test_custom_cost_and_constraint_in_a_local_method(base):
    problem = custom_problem(base, bound=-10.0)  # a bound LSV cannot keep
    result = ikopt.plan(problem, "local", method="lsv", feedback_gain=50.0)
    traj = result.trajectory
    assert result.status is ikopt.Status.INFEASIBLE
    excess = float(np.max(traj.q[:, 2] - traj.q[:, 0]) + 10.0)
    assert result.evaluation.violations["wrist_below_shoulder"] == pytest.approx(excess, rel=1e-12)
    effort = traj.dt * np.sum((traj.qd[:, 1] * traj.qdd[:, 1]) ** 2)
    assert result.evaluation.cost_integrals["elbow_effort"] == pytest.approx(effort, rel=1e-10)


def test_custom_cost_and_constraint_in_the_evaluation(base, free_optimum):
    problem = custom_problem(base, bound=0.0)
    ev = ikopt.evaluate(problem, free_optimum.trajectory)
    q = free_optimum.trajectory.q
    assert ev.violations["wrist_below_shoulder"] == pytest.approx(max(np.max(q[:, 2] - q[:, 0]), 0))
    assert ev.integral(ElbowEffort()) == pytest.approx(ev.cost_integrals["elbow_effort"], rel=1e-15)


def write_run(tmp_path: Path, cost: str, planner: dict) -> Path:
    problem = yaml.safe_load(VALIDATION.read_text())
    problem["cost"] = cost
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(problem))
    run = {"problem": "p.yaml", "planner": planner}
    (tmp_path / "run.yaml").write_text(yaml.safe_dump(run))
    return tmp_path / "run.yaml"


def test_unsupported_combination_same_line_from_python_and_yaml(tmp_path):
    path = write_run(tmp_path, "torque", {"kind": "variational"})
    with pytest.raises(ProblemError) as from_yaml:
        ikopt.load_run(path)
    problem = ikopt.load_problem(tmp_path / "p.yaml")
    with pytest.raises(ProblemError) as from_python:
        ikopt.plan(problem, "variational")
    assert str(from_python.value) == str(from_yaml.value)
    assert str(from_yaml.value) == (
        f"{tmp_path / 'p.yaml'}: cost = ['torque']: "
        "the variational method solves the kinetic-energy problem only"
    )
    # built in Python without a file, the line names the problem instead
    built = ikopt.Problem("mine", problem.robot, problem.task, costs=[ikopt.SquaredTorque()])
    with pytest.raises(
        ProblemError, match=r"^problem 'mine': cost = \['torque'\]: the variational"
    ):
        ikopt.plan(built, "variational")


def test_bad_setting_same_reason_from_python_and_yaml(tmp_path):
    path = write_run(tmp_path, "kinetic_energy", {"kind": "ibgkp", "first_dt": 0.005})
    with pytest.raises(ConfigError) as from_yaml:
        ikopt.load_run(path)
    with pytest.raises(SettingsError) as from_python:
        ikopt.IbgkpSettings(first_dt=0.005)
    assert str(from_yaml.value) == f"{path}: planner.first_dt = 0.005: below final_dt 0.01"
    assert str(from_python.value) == "IbgkpSettings: first_dt = 0.005: below final_dt 0.01"


def test_plan_rejects_unknown_settings_and_planners(base):
    with pytest.raises(SettingsError, match=r"IbgkpSettings: final_step = 0\.1: unknown setting"):
        ikopt.plan(base, "ibgkp", final_step=0.1)
    with pytest.raises(SettingsError, match="LocalSettings: method = 'fast': expected one of"):
        ikopt.plan(base, "local", method="fast")
    with pytest.raises(ikopt.IkoptError, match="planner = 'nope': unknown planner"):
        ikopt.plan(base, "nope")


def test_problem_checks_its_parts(base):
    with pytest.raises(ProblemError, match=r"costs\[0\].weight = -1.0: must be a positive number"):
        ikopt.Problem("p", base.robot, base.task, costs=[(-1.0, ikopt.KineticEnergy())])
    with pytest.raises(ProblemError, match="a problem needs at least one cost"):
        ikopt.Problem("p", base.robot, base.task, costs=[])
    far = ikopt.PositionTask(
        ikopt.Line(np.array([2.0, 0.0]), np.array([0.0, 1.0]), ikopt.SmoothProfile(0.1, 1.0)),
        axes=(0, 1),
    )
    with pytest.raises(ProblemError, match=r"problem 'p': task.start = \[2.0, 0.0\]: out of reach"):
        ikopt.Problem("p", base.robot, far, costs=[ikopt.KineticEnergy()])


def test_plan_and_the_api_are_documented():
    doc = inspect.getdoc(ikopt.plan)
    for part in ("Args:", "Returns:", "Raises:", "Example::"):
        assert part in doc
    for name in ikopt.__all__:
        assert getattr(ikopt, name) is not None
        assert name in dir(ikopt)


def test_result_save_writes_the_folder_and_typed_solutions(base, free_optimum, tmp_path):
    folder = free_optimum.save(tmp_path / "r")
    assert {p.name for p in folder.iterdir()} == {
        "result.json", "trajectory.npz", "trajectory.csv", "optima.npz",
        ".ikopt-output.json",  # the marker: an ikopt run output (ikopt.files)
    }  # fmt: skip
    solutions = free_optimum.solutions
    assert len(solutions) == len(free_optimum.optima) >= 2
    assert solutions[0].objective == pytest.approx(free_optimum.evaluation.objective, rel=1e-8)
    assert all(isinstance(s, ikopt.Solution) for s in solutions)
