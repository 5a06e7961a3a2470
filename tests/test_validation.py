"""Validation of IBGKP against the variational method on the validation line (thesis Table 4-4):
every minimum of the boundary value problem (from `ikopt run configs/variational_validation.yaml`)
is found by IBGKP at final dt = 0.005 s (configs/validation_ibgkp.yaml) as its own distinct
optimum, with the cost within 1% and the joints within 1e-2 rad (mean absolute difference on
IBGKP's grid), the best being the same optimum; a lost optimum fails these tests."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from ikopt.config import load_run
from ikopt.planners.ibgkp import IbgkpPlanner
from ikopt.transcription.nlp import Transcription
from tests.helpers import CONFIGS

VARIATIONAL = CONFIGS / "variational_validation.yaml"
IBGKP = CONFIGS / "validation_ibgkp.yaml"
COST_RTOL = 0.01  # pairwise cost agreement (first-order transcription error at dt = 0.005 s)
JOINT_TOL = 1e-2  # [rad] pairwise mean absolute joint difference
RANGE_RTOL = 0.01  # margin of the minima's cost range when counting IBGKP's optima in it


@pytest.fixture(scope="module")
def cli_run(variational_validation_run):
    """`ikopt run configs/variational_validation.yaml --out <tmp> --no-figures` (run once per
    session, shared with tests/test_variational.py)."""
    return variational_validation_run


@pytest.fixture(scope="module")
def variational(cli_run):
    """The variational run's reports and trajectories, read back from its result folder."""
    rc, out = cli_run
    assert rc == 0
    doc = json.loads((out / "result.json").read_text(encoding="utf-8"))
    with np.load(out / "optima.npz") as z:
        arrays = {k: z[k] for k in z.files}
    return doc, arrays


@pytest.fixture(scope="module")
def minima(variational):
    """[(report, q on the dt = 0.001 s grid)] of the variational minima, best first."""
    doc, arrays = variational
    return [(o, arrays[f"q_{o['rank']}"]) for o in doc["details"]["optima"] if o["minimum"]]


@pytest.fixture(scope="module")
def ibgkp_cfg():
    return load_run(IBGKP)


@pytest.fixture(scope="module")
def ibgkp(ibgkp_cfg):
    """IBGKP on the validation line, final dt 0.005 s, one process (computed once, ~1.5 s)."""
    settings = dataclasses.replace(ibgkp_cfg.settings, processes=1)
    return IbgkpPlanner(settings, seed=0).solve(ibgkp_cfg.problem)


@pytest.fixture(scope="module")
def on_ibgkp_grid(variational, ibgkp, minima):
    """Each variational minimum sampled at the nodes of IBGKP's final grid."""
    _, arrays = variational
    t_var, t_ib = arrays["t"], ibgkp.optima[0].t
    idx = np.round(t_ib / (t_var[1] - t_var[0])).astype(int)
    np.testing.assert_allclose(t_var[idx], t_ib, atol=1e-12)
    return [q[idx] for _, q in minima]


@pytest.fixture(scope="module")
def distances(on_ibgkp_grid, ibgkp):
    """Mean absolute joint difference [rad] of minimum i to IBGKP optimum j."""
    return np.array([[np.mean(np.abs(Q - o.q)) for o in ibgkp.optima] for Q in on_ibgkp_grid])


@pytest.fixture(scope="module")
def pairs(distances):
    """The nearest IBGKP optimum (index, best first) of each variational minimum."""
    return distances.argmin(axis=1)


def _ibgkp_costs(ibgkp) -> np.ndarray:
    return np.array([o["objective"] for o in ibgkp.details["optima"]])


# -- the runs themselves -----------------------------------------------------------------------


def test_cli_run_reports_at_least_five_minima(cli_run, variational):
    """`ikopt run ... --no-figures` exits 0 and result.json says success with >= 5 minima."""
    rc, out = cli_run
    assert rc == 0
    assert (out / "result.json").is_file()
    doc, _ = variational
    assert doc["status"] == "success"
    assert doc["details"]["minima"] >= 5
    assert sum(o["minimum"] for o in doc["details"]["optima"]) == doc["details"]["minima"]


def test_cli_writes_every_solution_trajectory(variational):
    """optima.npz holds one trajectory per solution, each starting at its start configuration."""
    doc, arrays = variational
    reports = doc["details"]["optima"]
    assert len(reports) == doc["details"]["solutions"]
    for o in reports:
        q = arrays[f"q_{o['rank']}"]
        assert q.shape == (len(arrays["t"]), 3)
        np.testing.assert_allclose(q[0], o["start_configuration"], atol=1e-12)


def test_ibgkp_optima_converged_on_the_same_problem(ibgkp, ibgkp_cfg, variational):
    """IBGKP solved the same line to dt 0.005 s; every optimum converged, one trajectory each."""
    doc, _ = variational
    assert ibgkp_cfg.problem.name == doc["problem"]["name"]
    assert ibgkp.details["levels_intervals"][-1] == 200
    reports = ibgkp.details["optima"]
    assert len(ibgkp.optima) == len(reports) >= 1
    for o, traj in zip(reports, ibgkp.optima):
        assert o["status"] == "Solve_Succeeded", o
        assert o["max_constraint_violation"] <= 1e-9
        np.testing.assert_allclose(traj.q[0], o["start_configuration"], atol=1e-12)
    np.testing.assert_allclose(ibgkp.optima[0].q, ibgkp.trajectory.q, atol=0)


# -- the pairing -----------------------------------------------------------------------------------


def test_every_minimum_has_its_own_ibgkp_optimum(pairs, distances):
    """No optimum lost: each minimum's nearest IBGKP optimum is within 1e-2 rad and distinct."""
    nearest = distances[np.arange(len(pairs)), pairs]
    assert np.all(nearest < JOINT_TOL), nearest
    assert len(set(pairs.tolist())) == len(pairs), f"two minima share an optimum: {pairs}"


def test_paired_costs_agree(minima, pairs, ibgkp):
    """Each minimum's KE integral and its paired IBGKP objective agree within 1%."""
    costs = _ibgkp_costs(ibgkp)
    for (o, _), j in zip(minima, pairs):
        rel = abs(costs[j] - o["objective"]) / o["objective"]
        assert rel <= COST_RTOL, f"minimum {o['rank']}: {o['objective']:.6g} vs {costs[j]:.6g}"


def test_paired_joint_differences_are_small(minima, pairs, distances):
    """Each pair's mean absolute joint difference on IBGKP's grid is below 1e-2 rad."""
    for i, ((o, _), j) in enumerate(zip(minima, pairs)):
        assert distances[i, j] < JOINT_TOL, f"minimum {o['rank']}: {distances[i, j]:.3g} rad"


def test_best_is_the_same_optimum(minima, pairs, on_ibgkp_grid, ibgkp):
    """The best variational minimum pairs with IBGKP's best (result.trajectory), < 1e-2 rad."""
    assert minima[0][0]["rank"] == 1
    assert pairs[0] == 0
    assert np.mean(np.abs(on_ibgkp_grid[0] - ibgkp.trajectory.q)) < JOINT_TOL


def test_minima_count_equals_ibgkp_optima_in_their_cost_range(minima, ibgkp):
    """As many IBGKP optima cost within the minima's range (1% margin) as there are minima."""
    lo = min(o["objective"] for o, _ in minima) * (1 - RANGE_RTOL)
    hi = max(o["objective"] for o, _ in minima) * (1 + RANGE_RTOL)
    costs = _ibgkp_costs(ibgkp)
    assert np.sum((costs >= lo) & (costs <= hi)) == len(minima), costs


def test_resolved_minima_land_on_their_ibgkp_optima(ibgkp_cfg, on_ibgkp_grid, pairs, ibgkp):
    """The final-level NLP solved from each minimum reaches its paired optimum (1e-6 rel, rad)."""
    trans = Transcription(ibgkp_cfg.problem, ibgkp.details["levels_intervals"][-1])
    costs = _ibgkp_costs(ibgkp)
    for Q, j in zip(on_ibgkp_grid, pairs):
        out = trans.solve(Q)
        assert out.converged, out.status
        assert out.objective == pytest.approx(costs[j], rel=1e-6)
        assert np.abs(out.Q - ibgkp.optima[j].q).max() <= 1e-6
