"""A local method added from outside the package, in this one file: a constant diagonal
weighted pseudoinverse (eq. 3-8) with its own settings class, registered with
:func:`ikopt.register_local_method`, run by the local planner from Python and by ``ikopt run``
on a YAML file naming it (its settings under ``options:``), and scored by the evaluation."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest

import ikopt
from ikopt.cli import main
from ikopt.evaluation import evaluate
from ikopt.local.methods import VelocityMethod
from ikopt.settings import field
from tests.helpers import PROBLEMS


@dataclass(frozen=True)
class DiagonalWeights(ikopt.MethodSettings):
    weights: tuple[float, ...] = field(
        (1.0, 1.0, 1.0), unit="[kg m^2]", check=lambda w: min(w) > 0, reason="must be positive",
        doc="the diagonal of W",
    )  # fmt: skip


class DiagonalPseudoinverse(VelocityMethod):
    """qd = W^-1 J^T (J W^-1 J^T)^-1 v for W = diag(weights)."""

    name = "diagonal"

    def __init__(self, weights, damping: float = 0.0) -> None:
        super().__init__(damping)
        self.w_inv = 1.0 / np.asarray(weights, dtype=float)

    def joint_velocity(self, terms, v, secondary=None):
        J = terms.J
        Winv_JT = self.w_inv[None, :, None] * np.swapaxes(J, 1, 2)
        G = J @ Winv_JT
        return (Winv_JT @ np.linalg.solve(G, v[..., None]))[..., 0]


def _build(options: DiagonalWeights, settings, robot, tasks, scene):
    return DiagonalPseudoinverse(options.weights, settings.damping), None


ikopt.register_local_method("diagonal", _build, DiagonalWeights)

DT = 0.002  # [s]


@pytest.fixture(scope="module")
def problem():
    return ikopt.load_problem(PROBLEMS / "validation_line.yaml")


def _run(problem, **options):
    settings = ikopt.LocalSettings(method="diagonal", dt=DT, options=DiagonalWeights(**options))
    return ikopt.plan(problem, ikopt.LocalPlanner(settings))


def test_unit_weights_are_lsv(problem):
    """W = I gives LSV's trajectory (the Moore-Penrose pseudoinverse) within 1e-10 rad."""
    mine = _run(problem, weights=(1.0, 1.0, 1.0))
    lsv = ikopt.plan(problem, "local", method="lsv", dt=DT)
    assert mine.success and mine.details["method"] == "diagonal"
    np.testing.assert_allclose(mine.trajectory.q, lsv.trajectory.q, rtol=0, atol=1e-10)


def test_weighted_velocities_are_the_weighted_minimum_norm_ones(problem):
    """With W = diag(1, 4, 9), the velocity of each Euler step (qd_k, taken at q_(k-1)) is
    W-orthogonal to the Jacobian's null space there ((I - J+ J) W qd = 0 within 1e-9, J+ from
    numpy's SVD of Pinocchio's Jacobian), and the run differs from LSV's."""
    result = _run(problem, weights=(1.0, 4.0, 9.0))
    W = np.diag([1.0, 4.0, 9.0])
    for q, qd in zip(result.trajectory.q[1:-1:50], result.trajectory.qd[2::50]):
        J = problem.task.jacobian(problem.robot, q)
        P = np.eye(3) - np.linalg.pinv(J) @ J
        assert np.max(np.abs(P @ W @ qd)) < 1e-9
    lsv = ikopt.plan(problem, "local", method="lsv", dt=DT)
    assert np.max(np.abs(result.trajectory.q - lsv.trajectory.q)) > 1e-3


def test_the_evaluation_scores_the_plugin_run(problem):
    """The result's evaluation is evaluate() of its own trajectory (the objective, 1e-12)."""
    result = _run(problem, weights=(1.0, 4.0, 9.0))
    again = evaluate(problem, result.trajectory)
    assert result.evaluation.objective == pytest.approx(again.objective, rel=1e-12)


def _run_file(tmp_path, planner: str):
    path = tmp_path / "run.yaml"
    path.write_text(
        f"problem: {PROBLEMS / 'validation_line.yaml'}\n"
        f"planner: {planner}\n"
        f"output: {{dir: {tmp_path / 'out'}, figures: false}}\n",
        encoding="utf-8",
    )
    return path


def test_ikopt_run_takes_the_method_and_its_options(tmp_path, capsys):
    """``ikopt run`` on ``method: diagonal`` with ``options: {weights: ...}`` writes the run."""
    run = _run_file(tmp_path, f"{{kind: local, method: diagonal, dt: {DT}, "
                              "options: {weights: [1.0, 4.0, 9.0]}}")  # fmt: skip
    assert main(["run", str(run), "--no-view"]) == 0, capsys.readouterr().err
    doc = json.loads((tmp_path / "out" / "result.json").read_text(encoding="utf-8"))
    assert doc["planner"] == "local:diagonal" and doc["status"] == "success"


@pytest.mark.parametrize(
    ("planner", "line"),
    [
        ("{kind: local, method: diagonal, options: {weights: [1.0, -1.0, 1.0]}}",
         "planner.options.weights = [1.0, -1.0, 1.0]: must be positive"),
        ("{kind: local, method: diagonal, options: {bogus: 1}}", "planner.options.bogus"),
        ("{kind: local, method: diagonal, horizon: 2}",
         "planner.horizon = 2: only for the predictive methods (not diagonal)"),
    ],
)  # fmt: skip
def test_bad_method_settings_fail_on_one_line(tmp_path, capsys, planner, line):
    """A bad option, an unknown option and a flat key the method does not take each exit 2
    naming the file and the key."""
    run = _run_file(tmp_path, planner)
    assert main(["run", str(run), "--no-view"]) == 2
    err = capsys.readouterr().err
    assert f"{run}: {line}" in err and "Traceback" not in err
