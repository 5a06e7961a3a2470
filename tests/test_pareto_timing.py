"""The Pareto study (ikopt.studies.pareto) on a problem whose timing is free: the validation
line on a coarse grid with the path parameter free at every node. Every front point is checked
on its own optimised timing by the evaluation (Pinocchio, an independent route from the NLP
that produced it): the epsilon bound kept to 1e-6, the objective values the study reports, the
nodes on the line to 1e-8 against the line's own formula, s monotone; and each point's minimised
objective is at most the fixed-law optimum of the same IBGKP run (same bound, same start)."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from ikopt.config.problem import load_problem
from ikopt.costs import KineticEnergy, SquaredTorque
from ikopt.errors import ProblemError
from ikopt.evaluation import evaluate
from ikopt.planners.ibgkp import IbgkpSettings
from ikopt.problem.timing import FreeTiming
from ikopt.studies.pareto import IbgkpBiObjective, ParetoMethod, pareto_front
from tests.helpers import PROBLEMS

VALID = PROBLEMS / "validation_line.yaml"
BOUND_TOL = 1e-6  # [J s], [N^2 m^2 s] an epsilon bound kept, on the optimised timing
TRACK_TOL = 1e-8  # [m] nodes on the line
MONOTONE_TOL = 1e-12  # [m] s_k - s_{k-1} >= -this
COST_TOL = 1e-12  # free timing's optimum at most the fixed law's plus this
#: 41 nodes on the final grid (coarser grids leave the line between the nodes by > 1 mm at
#: the free-timing optima: the continuity check calls those points discontinuous)
SMALL = IbgkpSettings(first_dt=0.2, final_dt=0.025, initial_configurations=4, n_runs=2,
                      candidates=60, processes=1)  # fmt: skip
#: a path speed [m/s] and acceleration [m/s^2] bound keep the timing smooth enough on that grid
TIMING = FreeTiming(max_speed=0.6, max_acceleration=5.0)
K = 2  # epsilon levels per direction


@functools.cache
def problem():
    return dataclasses.replace(load_problem(VALID), timing=TIMING)


@functools.cache
def front():
    study = IbgkpBiObjective(problem(), (KineticEnergy(), SquaredTorque()), SMALL, seed=0)
    return pareto_front(study, K, ParetoMethod.EPSILON, processes=1)


def epsilon_points():
    return [p for p in front().points if p.sweep.startswith("epsilon")]


def test_every_point_is_feasible_and_timed():
    """Both anchors and every epsilon level: feasible, each trajectory carries its own path
    parameters on the final grid (41 nodes)."""
    points = front().points
    assert len(points) == 2 + 2 * K
    for p in points:
        assert p.feasible, (p.sweep, p.level, p.status)
        assert p.payload.path_parameter is not None and len(p.payload.t) == 41


def test_epsilon_bounds_hold_on_the_optimised_timing():
    """Each epsilon level's bound on the other objective, recomputed by the evaluation of the
    point's trajectory on its optimised timing, kept to 1e-6; the study's f are those values."""
    costs = (KineticEnergy(), SquaredTorque())
    for p in epsilon_points():
        ev = evaluate(problem(), p.payload)
        f = np.array([ev.integral(c) for c in costs])
        np.testing.assert_allclose(p.f, f, rtol=1e-12, atol=0)
        other = 1 if p.sweep == "epsilon_f2" else 0
        assert f[other] <= p.parameter + BOUND_TOL, (p.sweep, p.level, f, p.parameter)


def test_nodes_on_the_line_and_s_monotone():
    """Every point's nodes on the line to 1e-8 at their own s_k (planar forward kinematics
    against start + s u), s monotone from 0 to the line's length."""
    p0 = problem()
    line = p0.task.trajectory
    for p in front().points:
        s = p.payload.path_parameter
        x = p0.task.values(p0.robot, p.payload.q)
        expected = line.start + s[:, None] * line.direction
        assert np.max(np.linalg.norm(x - expected, axis=1)) <= TRACK_TOL
        assert s[0] == 0.0 and s[-1] == pytest.approx(line.length, abs=1e-15)
        assert np.min(np.diff(s)) >= -MONOTONE_TOL
        assert evaluate(p0, p.payload).tracking_error.max() <= TRACK_TOL


def test_free_timing_at_most_the_fixed_law_at_the_same_bound():
    """Each point's minimised objective at most the fixed-law optimum its IBGKP run refined
    (same bound, same start; for a level solved from its neighbour's timing, the fixed-law
    optimum of its own IBGKP run); the timing gains more than 5 % on at least one point."""
    gains = []
    for p in front().points:
        fixed = p.timing["fixed_law_objective"]
        value = p.f[1 if p.sweep in ("epsilon_f1", "anchor_f2") else 0]
        assert value <= fixed + COST_TOL, (p.sweep, p.level, value, fixed)
        gains.append((fixed - value) / abs(fixed))
    assert max(gains) > 0.05


def test_weighted_sum_on_the_optimised_timing():
    """A weighted-sum point with free timing (w = 1/2 on the anchors' spans): its f are the
    evaluation's on its optimised timing, its nodes on the line to 1e-8, and w f1 / s1 +
    (1 - w) f2 / s2 at most the fixed-law optimum its run refined."""
    a0, a1 = front().anchors
    scales = (a1.f[0] - a0.f[0], a0.f[1] - a1.f[1])
    study = IbgkpBiObjective(problem(), (KineticEnergy(), SquaredTorque()), SMALL, seed=0)
    p = study.minimise_weighted(0.5, scales, warm=a1.payload)
    assert p.feasible and p.payload.path_parameter is not None
    ev = evaluate(problem(), p.payload)
    f = np.array([ev.integral(KineticEnergy()), ev.integral(SquaredTorque())])
    np.testing.assert_allclose(p.f, f, rtol=1e-12, atol=0)
    assert ev.tracking_error.max() <= TRACK_TOL
    value = 0.5 * f[0] / scales[0] + 0.5 * f[1] / scales[1]
    assert value <= p.timing["fixed_law_objective"] + COST_TOL


def test_levels_are_solved_from_the_neighbours_timing():
    """An epsilon level of a free-timing sweep is also solved from the previous level's timed
    trajectory (its positions and path parameters): on the tightest kinetic-energy bound of the
    torque sweep that point is kept and is lower than IBGKP's cold solve at the same bound (no
    warm start: its multi-start from the fixed law), which keeps the bound too."""
    level = next(p for p in epsilon_points() if p.sweep == "epsilon_f1" and p.level == K)
    assert "timed from the warm start" in level.status
    assert level.feasible and level.f[0] <= level.parameter + BOUND_TOL
    study = IbgkpBiObjective(problem(), (KineticEnergy(), SquaredTorque()), SMALL, seed=0)
    cold = study.minimise(1, bound=level.parameter)
    assert cold.feasible and cold.f[0] <= level.parameter + BOUND_TOL
    assert level.f[1] < cold.f[1]


def test_time_objectives_are_refused():
    """A Pareto study minimises its own objectives: a free timing that minimises time (or
    cost + w T) is refused in one line naming the problem and the key."""
    p = dataclasses.replace(problem(), timing=FreeTiming(duration="free", objective="time"))
    with pytest.raises(ProblemError, match=r"validation_line\.yaml: timing\.objective = 'time'"):
        IbgkpBiObjective(p, (KineticEnergy(), SquaredTorque()), SMALL)


def test_pareto_config_takes_the_problem_timing(tmp_path):
    """A Pareto config whose problem file says ``timing: {kind: free, ...}`` studies that
    timing, and its records' fingerprint differs from the fixed law's."""
    import yaml

    from ikopt.config.loader import load_pareto
    from ikopt.studies.pareto import study_fingerprint

    fingerprints = []
    for timing in ("", "\ntiming: {kind: free, max_speed: 0.6, max_acceleration: 5.0}\n"):
        prob = tmp_path / f"p{len(fingerprints)}.yaml"
        prob.write_text(VALID.read_text() + timing)
        cfg_path = tmp_path / f"c{len(fingerprints)}.yaml"
        cfg_path.write_text(yaml.safe_dump({"problem": str(prob), "points": 2,
                                            "objectives": ["kinetic_energy", "torque"]}))  # fmt: skip
        cfg = load_pareto(cfg_path)
        fingerprints.append(study_fingerprint(cfg))
    assert cfg.problem.timing == TIMING
    assert fingerprints[0] != fingerprints[1]


def test_nlp_planner_from_a_timed_start_keeps_the_bound():
    """The nlp planner from a timed start (the torque anchor: its grid, positions, path
    parameters and duration) with the study's cost, extra cost and bound: one timed solve on
    the start's own 41 nodes (no fixed-law solve), and the kinetic-energy bound, which the start
    breaks, kept to 1e-6 by the evaluation (Pinocchio) of the result on its optimised timing."""
    from ikopt.planners.nlp import NlpPlanner, NlpSettings

    a0, a1 = front().anchors
    bound = 0.5 * (a0.f[0] + a1.f[0])  # [J s] between the anchors' kinetic energies
    assert a1.f[0] > bound + 1e-3
    planner = NlpPlanner(NlpSettings(trust_radius=None, tol=SMALL.tol, max_iter=SMALL.max_iter),
                         start=a1.payload, cost=SquaredTorque(), extra=(KineticEnergy(),),
                         extra_upper=[bound])  # fmt: skip
    res = planner.solve(problem())
    assert res.success, res.message
    assert res.details["solves"] == 1 and res.details["timing"]["fixed_law_objective"] is None
    assert len(res.trajectory.t) == 41 and res.trajectory.path_parameter is not None
    ev = evaluate(problem(), res.trajectory)
    assert ev.integral(KineticEnergy()) <= bound + BOUND_TOL
    assert ev.integral(SquaredTorque()) > a1.f[1]  # the bound costs torque
