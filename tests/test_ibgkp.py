"""IBGKP on the thesis's 15 global cases (Table 4-1, configs/global/case_*.yaml) and the Panda
line: issue 4's "Done when", each result checked against sources independent of the NLP.

* Solves: status success, constraint violation <= 1e-6 (Ipopt's own), node tracking error
  <= 1e-8 m recomputed with Pinocchio's forward kinematics (``robot.frame_placement``).
* Limits: every declared limit (joint positions, velocity, torque, power) checked on the returned
  trajectories with numeric Pinocchio (``pinocchio.rnea`` plus the robot's viscous friction
  ``friction * qd``), to 1e-6 in the limit's unit (the NLP's feasibility tolerance; Ipopt may
  also relax bounds by ~1e-8).
* Boundary conditions: the backward-difference scheme of ikopt.transcription.differences, written
  out here with numpy: rest start qd_0 = 0 and qd_k = (q_k - q_{k-1}) / dt (1e-9 rad/s); cyclic
  q_N = q_0 (1e-9 rad), qd_N = qd_0 = (q_0 - q_{N-1}) / dt (1e-9 rad/s).
* Costs: kinetic-energy integral sum_k 0.5 qd_k^T M(q_k) qd_k dt (``pinocchio.crba``) and
  squared-torque integrals sum_k |rnea + friction qd|^2 dt recomputed from the returned positions
  against the NLP's reported objective and the reported integrals, 1e-10 relative: both sides are
  the same finite sums in double precision (measured <= 1e-15 relative on the planar cases; the
  second differences at dt = 0.01 s may cost ~4 digits). Measured on the solutions, modelling
  slips show far above it: friction left out 0.87 (3a); qd_0 = qd_1 instead of the rest start
  8e-3 (2a), 2e-6 (3a); no wrap-around at the seam 7e-4 (2e). On 1a that qd_0 slip shows only at
  2e-11 (the path profile starts like t^4, so q_1 ~ q_0): the rest-start test covers it.
* Validation line (1a): >= 3 distinct optima, each a strict local minimum (reduced Hessian > 0),
  the best agreeing across 5 seeds within 0.5%.
* Dense reference (tests/dense_reference.py, independent of ikopt's candidate generator): on
  every case IBGKP's best is not above the best of 256 starts spread evenly round the whole
  self-motion manifold (each guess solved on its own, coarse-then-final; on 1a also directly on
  the final grid) by more than 0.1%. Each case's reference takes 14-27 s of CPU, so these are
  slow tests (scripts/test_slow.sh); REPRODUCTION.md's dense-reference section runs the same
  comparison from scripts/reference/reference_dense.py.

Every case is solved once per session (``solved``, cached) with its config's settings; the
default selection solves the Panda with a reduced search (``REDUCED``).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from unittest import mock

import numpy as np
import pinocchio as pin
import pytest

from ikopt.config import load_run
from ikopt.planners import make_planner
from ikopt.planners.base import Status
from ikopt.problem import InitialKind
from ikopt.transcription.nlp import CONVERGED, Transcription
from tests.dense_reference import dense_reference
from tests.helpers import CONFIGS

CASES = [f"{c}{r}" for c in "123" for r in "abcde"]
#: The Panda's shipped config takes about a minute: the default run solves it with a reduced
#: search (the properties checked hold for every converged optimum); the shipped settings run
#: as "panda_shipped" with the slow tests (scripts/test_slow.sh).
REDUCED = {"panda": {"levels": (7, 13), "initial_configurations": 8, "n_runs": 4, "processes": 1}}
PANDA_SHIPPED = pytest.param("panda_shipped", marks=pytest.mark.slow)
ALL = [*CASES, "panda", PANDA_SHIPPED]
VIOLATION_TOL = 1e-6  # constraint units ([rad], [rad/s], [N m], [W])
TRACK_TOL = 1e-8  # [m]
BC_TOL = 1e-9  # [rad], [rad/s]
COST_RTOL = 1e-10  # relative, see the module docstring
SEED_RTOL = 5e-3  # best cost across seeds
DENSE_RTOL = 1e-3  # IBGKP best above the dense reference's best
DENSE_CASES = ("1a", "1b", "1c", "1d")  # the constrained and unconstrained lines (issue 4)
N_SEEDS = 5  # the config's seed and four others


def config_path(case: str):
    name = "panda_line" if case.startswith("panda") else f"case_{case}"
    return CONFIGS / "global" / f"{name}.yaml"


#: (case, seed) -> how many final-level NLP solves (``Transcription.solve`` on the final grid)
#: its run in ``solved`` made
FINAL_SOLVES: dict[tuple[str, int | None], int] = {}


def solve_counted(planner, problem, final: int):
    """``planner.solve(problem)`` and how many of its NLP solves were on the ``final``-interval
    grid (``Transcription.solve`` wrapped for the call)."""
    solve, count = Transcription.solve, [0]

    def counted(trans, *args, **kwargs):
        count[0] += trans.intervals == final
        return solve(trans, *args, **kwargs)

    with mock.patch.object(Transcription, "solve", counted):
        return planner.solve(problem), count[0]


@functools.cache
def solved(case: str, seed: int | None = None):
    """(run config, IBGKP result) of a case with the config's settings (reduced for the default
    Panda run, ``REDUCED``), solved once per session; its final-level solves in
    ``FINAL_SOLVES``."""
    cfg = load_run(config_path(case), seed=seed)
    settings = dataclasses.replace(cfg.settings, **REDUCED.get(case, {}))
    final = settings.level_intervals(cfg.problem.task.duration)[-1]
    planner = make_planner(cfg.planner, settings, seed=cfg.seed)
    res, FINAL_SOLVES[case, seed] = solve_counted(planner, cfg.problem, final)
    return cfg, res


@functools.cache
def dense(case: str, direct: bool = False):
    """The dense reference of a case on IBGKP's final grid (coarse level: its first grid)."""
    cfg, res = solved(case)
    levels = res.details["levels_intervals"]
    return dense_reference(cfg.problem, levels[-1], None if direct else levels[0])


def converged_optima(res):
    """(report, trajectory) of every reported optimum whose final solve converged."""
    return [(o, t) for o, t in zip(res.details["optima"], res.optima) if o["status"] in CONVERGED]


# -- independent numerics -------------------------------------------------------------------------
def ee_position(robot, q: np.ndarray) -> np.ndarray:
    """The end effector's world position [m] on the task-space axes (Pinocchio's frame
    placement)."""
    return robot.frame_placement(q).translation[list(robot.task_space.rows)]


def declared_limits(problem):
    """The problem's declared limits read off its constraints: the joint position box (None
    without one) [rad], and per joint |qd| [rad/s], |tau| [N m], |tau qd| [W] (inf where
    undeclared)."""
    inf = np.full(problem.robot.nv, np.inf)

    def limit(name):
        c = problem.constraint(name)
        return inf if c is None else c.limit

    box = problem.position_bounds()
    lower, upper = (None, None) if box is None else box
    return lower, upper, limit("joint_velocity"), limit("joint_torque"), limit("joint_power")


def differences(q: np.ndarray, dt: float, zero_initial: bool, cyclic: bool):
    """qd, qdd by the documented backward differences (numpy, written out) [rad/s], [rad/s^2]."""
    qd = np.empty_like(q)
    qd[1:] = (q[1:] - q[:-1]) / dt
    qd[0] = (q[0] - q[-2]) / dt if cyclic else (0.0 if zero_initial else qd[1])
    qdd = np.empty_like(q)
    qdd[1:] = (qd[1:] - qd[:-1]) / dt
    qdd[0] = (qd[0] - qd[-2]) / dt if cyclic else qdd[1]
    return qd, qdd


def pinocchio_series(problem, q: np.ndarray, dt: float):
    """Per node: qd, kinetic energy [J] (CRBA), motor torque rnea + friction qd [N m]."""
    robot, cyclic = problem.robot, problem.initial.kind is InitialKind.CYCLIC
    qd, qdd = differences(q, dt, problem.initial.zero_velocity, cyclic)
    model, data = robot.model, robot.model.createData()
    E, tau = np.empty(len(q)), np.empty_like(qd)
    for k in range(len(q)):
        M = pin.crba(model, data, q[k])
        M = np.triu(M) + np.triu(M, 1).T
        E[k] = 0.5 * qd[k] @ M @ qd[k]
        tau[k] = pin.rnea(model, data, q[k], qd[k], qdd[k]) + robot.friction * qd[k]
    rnea = tau - robot.friction * qd
    return qd, E, rnea, tau


def integrals(problem, q: np.ndarray, dt: float) -> dict[str, float]:
    """Rectangle sums over the nodes (the cyclic seam's duplicate node left out)."""
    _, E, rnea, tau = pinocchio_series(problem, q, dt)
    w = np.full(len(q), dt)
    if problem.initial.kind is InitialKind.CYCLIC:
        w[-1] = 0.0
    return {
        "kinetic_energy": float(w @ E),
        "torque": float(w @ np.sum(rnea**2, axis=1)),
        "torque_friction": float(w @ np.sum(tau**2, axis=1)),
    }


# -- all 15 cases and the Panda -------------------------------------------------------------------
@pytest.mark.parametrize("case", ALL)
def test_solves_with_success(case):
    """Status success; the best optimum's constraint violation <= 1e-6, tracking <= 1e-8 m."""
    _, res = solved(case)
    assert res.status is Status.SUCCESS, res.message
    best = res.details["optima"][0]
    assert best["status"] in CONVERGED, best["status"]
    assert best["max_constraint_violation"] <= VIOLATION_TOL
    assert best["max_node_tracking_error_m"] <= TRACK_TOL
    np.testing.assert_array_equal(res.trajectory.q, res.optima[0].q)


@pytest.mark.parametrize("case", ALL)
def test_tracks_every_node_by_pinocchio(case):
    """|fk(q_k) - x_ref(t_k)| <= 1e-8 m at every node of every converged optimum (Pinocchio)."""
    cfg, res = solved(case)
    problem = cfg.problem
    for report, traj in converged_optima(res):
        x = np.array([ee_position(problem.robot, q) for q in traj.q])
        err = np.linalg.norm(x - problem.task.reference(traj.t).value, axis=1)
        assert err.max() <= TRACK_TOL, f"optimum {report['rank']}: {err.max():.3g} m"


@pytest.mark.parametrize("case", ALL)
def test_respects_every_declared_limit(case):
    """Joint, velocity, torque (rnea + friction) and power limits hold to 1e-6 on every optimum."""
    cfg, res = solved(case)
    problem = cfg.problem
    lower, upper, velocity, torque, power = declared_limits(problem)
    declared = [lower is not None] + [np.isfinite(b).any() for b in (velocity, torque, power)]
    assert any(declared) == (case not in ("1a", "2a", "3a")), declared
    for report, traj in converged_optima(res):
        qd, _, _, tau = pinocchio_series(problem, traj.q, traj.dt)
        excess = {
            "velocity [rad/s]": np.max(np.abs(qd) - velocity),
            "torque [N m]": np.max(np.abs(tau) - torque),
            "power [W]": np.max(np.abs(tau * qd) - power),
        }
        if lower is not None:
            excess["joint [rad]"] = max(np.max(lower - traj.q), np.max(traj.q - upper))
        bad = {k: float(v) for k, v in excess.items() if v > VIOLATION_TOL}
        assert not bad, f"optimum {report['rank']} exceeds {bad}"


@pytest.mark.parametrize(
    "case", [*[c for c in CASES if not c.endswith("e")], "panda", PANDA_SHIPPED]
)
def test_rest_start(case):
    """Rest start: qd_0 = 0 and qd_k = (q_k - q_{k-1}) / dt on every optimum (1e-9 rad/s)."""
    cfg, res = solved(case)
    assert cfg.problem.initial.zero_velocity and cfg.problem.initial.kind is InitialKind.FREE
    for report, traj in zip(res.details["optima"], res.optima):
        assert np.abs(traj.qd[0]).max() <= BC_TOL, f"optimum {report['rank']}: qd_0 = {traj.qd[0]}"
        np.testing.assert_allclose(traj.qd[1:], np.diff(traj.q, axis=0) / traj.dt, atol=BC_TOL)


@pytest.mark.parametrize("case", [c for c in CASES if c.endswith("e")])
def test_cyclic_wrap_around(case):
    """Cyclic: q_N = q_0 (1e-9 rad) and qd_N = qd_0 = (q_0 - q_{N-1}) / dt (1e-9 rad/s), moving."""
    cfg, res = solved(case)
    assert cfg.problem.initial.kind is InitialKind.CYCLIC
    for traj in res.optima:
        q, qd, dt = traj.q, traj.qd, traj.dt
        np.testing.assert_allclose(q[-1], q[0], atol=BC_TOL)
        np.testing.assert_allclose(qd[0], (q[0] - q[-2]) / dt, atol=BC_TOL)
        np.testing.assert_allclose(qd[-1], qd[0], atol=BC_TOL)
        assert np.abs(qd[0]).max() > 1e-3, "the circle must be under way at the seam"


@pytest.mark.parametrize("case", ALL)
def test_reported_objective_matches_pinocchio(case):
    """Every optimum's NLP objective equals the Pinocchio recomputation of its cost (1e-10 rel)."""
    cfg, res = solved(case)
    problem = cfg.problem
    for report, traj in zip(res.details["optima"], res.optima):
        sums = integrals(problem, traj.q, traj.dt)
        expected = sum(w * sums[c.name] for w, c in problem.costs)
        assert report["objective"] == pytest.approx(expected, rel=COST_RTOL), report["rank"]


@pytest.mark.parametrize("case", ALL)
def test_reported_integrals_match_pinocchio(case):
    """Each optimum's reported kinetic-energy and torque integrals match Pinocchio (1e-10 rel)."""
    cfg, res = solved(case)
    for report, traj in zip(res.details["optima"], res.optima):
        sums = integrals(cfg.problem, traj.q, traj.dt)
        assert report["kinetic_energy_integral_Js"] == pytest.approx(
            sums["kinetic_energy"], rel=COST_RTOL
        )
        assert report["torque_integral_N2m2s"] == pytest.approx(sums["torque"], rel=COST_RTOL)
        assert report["torque_friction_integral_N2m2s"] == pytest.approx(
            sums["torque_friction"], rel=COST_RTOL
        )


def test_cost_kinds_cover_the_three_costs():
    """Cases 1x, 2x, 3x optimise kinetic energy, torque, torque with friction (0.3 N m s/rad)."""
    kinds = {case[0]: solved(case)[0].problem.costs[0][1].name for case in CASES}
    assert kinds == {"1": "kinetic_energy", "2": "torque", "3": "torque_friction"}
    for case in CASES:
        friction = solved(case)[0].problem.robot.friction
        np.testing.assert_array_equal(friction, 0.3 if case[0] == "3" else 0.0)


# -- the validation line (case 1a) ----------------------------------------------------------------
def test_validation_line_has_three_distinct_optima():
    """Case 1a: >= 3 converged optima, pairwise > 0.02 rad apart (mean |dq|) or > 0.1% in cost."""
    cfg, res = solved("1a")
    reports = converged_optima(res)
    assert len(reports) >= 3, [o["objective"] for o, _ in reports]
    for (a, ta), (b, tb) in itertools.combinations(reports, 2):
        far = np.mean(np.abs(ta.q - tb.q)) > cfg.settings.cluster_joint_tol
        cost = abs(a["objective"] - b["objective"]) > 1e-3 * min(a["objective"], b["objective"])
        assert far or cost, f"optima {a['rank']} and {b['rank']} are the same"


def test_validation_line_optima_are_strict_local_minima():
    """Case 1a: every optimum's reduced Hessian (tracking constraints' null space) is > 0."""
    cfg, res = solved("1a")
    trans = Transcription(cfg.problem, res.details["levels_intervals"][-1])
    for report, traj in converged_optima(res):
        eig = trans.reduced_hessian_eigenvalues(traj.q)
        assert eig.min() > 1e-9 * eig.max(), f"optimum {report['rank']}: {eig.min():.3g}"


def test_validation_line_best_agrees_across_seeds():
    """Case 1a: the best objective of 5 seeds agrees within 0.5% (max - min over min)."""
    cfg, _ = solved("1a")
    others = [s for s in range(N_SEEDS) if s != cfg.seed] + [N_SEEDS]
    runs = [solved("1a")] + [solved("1a", s) for s in others[: N_SEEDS - 1]]
    best = [res.details["optima"][0]["objective"] for _, res in runs]
    assert len({c.seed for c, _ in runs}) == N_SEEDS
    assert (max(best) - min(best)) / min(best) <= SEED_RTOL, best


# -- the final level: its grid, and every optimum below its coarse-level parent ---------------------
@pytest.mark.parametrize("case", ["1a", "2a"])
def test_returned_optima_are_on_the_final_levels_grid(case):
    """Every returned trajectory has the final level's nodes: levels[-1] + 1 of them, a uniform
    step duration / levels[-1] [s] (1e-12 s) ending at the duration, and every optimum's last
    level record is the final level."""
    cfg, res = solved(case)
    levels = res.details["levels_intervals"]
    n, duration = levels[-1], cfg.problem.task.duration
    assert len(levels) >= 2
    for traj in (res.trajectory, *res.optima):
        assert len(traj.t) == n + 1, (len(traj.t), n + 1)
        assert traj.q.shape[0] == n + 1
        assert np.max(np.abs(np.diff(traj.t) - duration / n)) <= 1e-12
        assert abs(traj.t[-1] - duration) <= 1e-12
    for report in res.details["optima"]:
        assert report["levels"][-1]["intervals"] == n


@functools.cache
def parents(case: str):
    """The same IBGKP run stopped one level earlier (same settings and seed): the coarse-level
    optima the final level refines, as (objective, trajectory)."""
    cfg, res = solved(case)
    levels = tuple(res.details["levels_intervals"][:-1])
    settings = dataclasses.replace(cfg.settings, **REDUCED.get(case, {}), levels=levels)
    coarse = make_planner(cfg.planner, settings, seed=cfg.seed).solve(cfg.problem)
    return [(o["objective"], t) for o, t in zip(coarse.details["optima"], coarse.optima)]


@pytest.mark.parametrize("case", ["1a", "2a"])
def test_final_optima_are_below_their_coarse_level_parents(case):
    """Each converged final optimum's objective is no greater than its coarse-level parent's
    (the optimum its level history came from, found in the run stopped one level earlier by its
    objective, 1e-9 relative), the parent interpolated onto the final grid as IBGKP's warm start
    and evaluated by Pinocchio on the same problem; each final optimum has a parent."""
    from ikopt.evaluation import JointTrajectory, evaluate
    from ikopt.transcription.spline import interpolate

    cfg, res = solved(case)
    problem = cfg.problem
    cyclic = problem.initial.kind is InitialKind.CYCLIC
    candidates = parents(case)
    for report, traj in converged_optima(res):
        assert report["levels"][-1]["intervals"] == res.details["levels_intervals"][-1]
        was = report["levels"][-2]["objective"]
        match = [t for obj, t in candidates if abs(obj - was) <= 1e-9 * abs(was)]
        assert match, f"optimum {report['rank']}: no coarse parent of objective {was}"
        parent = match[0]
        assert len(parent.t) < len(traj.t)
        guess = interpolate(parent.q, parent.t, traj.t, cyclic)
        on_final = evaluate(problem, JointTrajectory.from_positions(
            traj.t, guess, problem.initial.zero_velocity, cyclic)).objective  # fmt: skip
        final = evaluate(problem, traj).objective
        assert final <= on_final, (report["rank"], final, on_final)


# -- dense reference (slow: 14-27 s of CPU per case) -----------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("case", DENSE_CASES)
def test_dense_reference_spreads_over_the_manifold(case):
    """>= 200 starts kept, on both elbow branches, all on fk(q) = x0 (1e-12 m); >= 50 converge."""
    cfg, _ = solved(case)
    ref = dense(case)
    problem = cfg.problem
    assert len(ref.starts) >= 200
    assert (ref.starts[:, 1] > 0).sum() >= 50 and (ref.starts[:, 1] < 0).sum() >= 50
    x0 = problem.task.trajectory.start
    err = [np.linalg.norm(ee_position(problem.robot, q) - x0) for q in ref.starts]
    assert max(err) <= 1e-12
    assert ref.n_converged >= 50, ref.n_converged


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_dense_reference_finds_nothing_lower(case):
    """IBGKP's best is not above the dense reference's best (coarse-then-final) by > 0.1%."""
    _, res = solved(case)
    ref = dense(case)
    ibgkp = res.details["optima"][0]["objective"]
    i = ref.best()
    dense_best = ref.best_objective
    assert ibgkp <= dense_best * (1 + DENSE_RTOL), (
        f"dense {dense_best:.8g} < IBGKP {ibgkp:.8g}: start {ref.starts[ref.start_index[i]]}"
        f" ({ref.family[i]} guess)"
    )


@pytest.mark.slow
def test_dense_reference_direct_finds_nothing_lower_on_1a():
    """Case 1a, each guess solved directly on the final grid: IBGKP's best within 0.1% of it."""
    _, res = solved("1a")
    ref = dense("1a", direct=True)
    assert ref.n_converged >= 200
    dense_best = ref.best_objective
    assert res.details["optima"][0]["objective"] <= dense_best * (1 + DENSE_RTOL)


def test_stop_repeated_solves_fewer_and_keeps_case_2c_optima():
    """stop_repeated on case 2c (two of its chains reach one point): fewer final-level solves
    than following every chain, the same optima (count, objectives within 1e-9 relative). The
    run following every chain is the config's own (stop_repeated off by default), solved once
    for the module by ``solved``."""
    cfg, follow = solved("2c")
    assert not cfg.settings.stop_repeated
    final = cfg.settings.level_intervals(cfg.problem.task.duration)[-1]
    settings = dataclasses.replace(cfg.settings, stop_repeated=True)
    planner = make_planner(cfg.planner, settings, seed=cfg.seed)
    stop, stop_solves = solve_counted(planner, cfg.problem, final)
    counts = [FINAL_SOLVES["2c", None], stop_solves]
    objectives = [
        np.array([o["objective"] for o in res.details["optima"]]) for res in (follow, stop)
    ]
    assert counts[1] < counts[0], counts
    assert len(objectives[1]) == len(objectives[0])
    np.testing.assert_allclose(objectives[1], objectives[0], rtol=1e-9)


def test_parallel_refinement_gives_the_serial_plan(monkeypatch):
    """parallel_refinement on case 1a, the refinement's solves on two forked workers (fewer
    solves in this process): the same optima as the serial refinement, every objective and
    every node bit for bit."""
    from ikopt.execution import ProcessExecutor

    cfg = load_run(config_path("1a"))
    first = cfg.settings.level_intervals(cfg.problem.task.duration)[0]
    solve, counts = Transcription.solve, []

    def counted(trans, *args, **kwargs):  # the refinement's solves run in this process
        counts[-1] += trans.intervals != first
        return solve(trans, *args, **kwargs)

    monkeypatch.setattr(Transcription, "solve", counted)
    plans = []
    for parallel in (False, True):
        counts.append(0)
        settings = dataclasses.replace(cfg.settings, parallel_refinement=parallel)
        executor = ProcessExecutor(2) if parallel else None
        plans.append(make_planner(cfg.planner, settings, seed=cfg.seed,
                                  executor=executor).solve(cfg.problem))  # fmt: skip
    serial, parallel = plans
    assert counts[1] < counts[0], counts
    assert len(serial.optima) == len(parallel.optima) >= 2
    assert [o["objective"] for o in parallel.details["optima"]] == [
        o["objective"] for o in serial.details["optima"]
    ]
    for a, b in zip(serial.optima, parallel.optima, strict=True):
        np.testing.assert_array_equal(a.q, b.q)
