"""The variational (Nedungadi) planner on the validation line: every reported solution of the
two-point boundary value problem tracks the path, starts and ends at rest and satisfies the
Euler-Lagrange conditions (checked with Pinocchio's numerics); it is a stationary point of the
transcribed cost along null-space perturbations, minima and saddles are told apart by the second
variation; the sign of eq. 4-24 as printed is shown wrong; the null vector and the self-motion
manifold tracer; configs the method cannot take are refused."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
import yaml

from ikopt.cli import main
from ikopt.config import load_run
from ikopt.evaluation import JointTrajectory
from ikopt.planners.variational import (
    ManifoldProjector,
    Shooter,
    null_vector,
    trace_manifold,
)
from ikopt.results.folder import load_result_folder
from ikopt.transcription.nlp import Transcription
from tests.helpers import CONFIGS, PROBLEMS, null_torque_ratio

CONFIG = CONFIGS / "variational_validation.yaml"
#: KE integrals [J s] of the five minima, measured (REPRODUCTION.md, Table 4-4 reproduction).
KNOWN_MINIMA = (0.038334, 0.039832, 0.042347, 0.049516, 0.053618)
KNOWN_SOLUTIONS = 8
EPS = 1e-3  # [rad] amplitude of the null-space perturbations
GRIDS = (200, 400)  # transcription intervals of the stationarity checks
#: Interior bumps b(s), s = t/T, vanishing at both ends (the Euler-Lagrange equation proper).
BUMPS = {
    "sin^2": lambda s: np.sin(np.pi * s) ** 2,
    "sin*sin2": lambda s: np.sin(np.pi * s) * np.sin(2 * np.pi * s),
}
#: Shapes moving the end of the motion along the manifold (b(0) = 0, b(T) = 1).
RAMPS = {f"sin(pi s/2)^{k}": (lambda s, k=k: np.sin(np.pi * s / 2) ** k) for k in (1, 2, 3)}
INTERIOR = np.arange(50, 1000, 50)  # node indices of the sampled times (t = 0.05 ... 0.95 s)


# -- fixtures -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cfg():
    return load_run(CONFIG)


@pytest.fixture(scope="module")
def result(variational_validation_run):
    """The planner's result on the validation line, read back from the session's ``ikopt run``
    of CONFIG (seed 0; computed once, ~10 s, shared with tests/test_validation.py): status,
    message, details, the best trajectory and every solution's trajectory as written."""
    rc, out = variational_validation_run
    assert rc == 0
    folder = load_result_folder(out, rebuild=False)
    doc = folder.document
    with np.load(out / "trajectory.npz") as z:
        best = JointTrajectory(z["t"], z["q"], z["qd"], z["qdd"])
    return SimpleNamespace(success=doc["success"], message=doc["message"],
                           details=doc["details"], trajectory=best,
                           optima=list(folder.trajectories))  # fmt: skip


@pytest.fixture(scope="module")
def reports(result):
    return result.details["optima"]


@pytest.fixture(scope="module")
def shooter(cfg):
    return Shooter(cfg.problem, cfg.settings)


@pytest.fixture(scope="module")
def solutions(result, reports, shooter):
    """(report, trajectory at dt = 0.001 s) of every solution, best first: the best from
    result.trajectory, the others re-integrated from their start configuration."""
    out = [(reports[0], result.trajectory)]
    for o in reports[1:]:
        out.append((o, shooter.trajectory(np.array(o["start_configuration"]))))
    return out


@pytest.fixture(scope="module")
def zero_gravity(cfg):
    """A Pinocchio model of the arm with gravity zero (the kinetic energy has no gravity term)."""
    model = cfg.problem.robot.model.copy()
    model.gravity = pin.Motion.Zero()
    return model, model.createData()


def _project(robot, task, q, x, steps: int = 10):
    """Gauss-Newton projection of q onto x(q) = x (minimum-norm steps), x(q) the task value."""
    for _ in range(steps):
        e = x - task.value(robot, q)
        if np.linalg.norm(e) < 1e-15:
            break
        J = task.jacobian(robot, q)
        q = q + J.T @ np.linalg.solve(J @ J.T, e)
    return q


def _perturbed(robot, task, Q, x_ref, b, eps):
    """Q moved by eps * b_k * nu(q_k) (nu the normalised null vector) and re-projected."""
    out = np.empty_like(Q)
    for k, (q, x, bk) in enumerate(zip(Q, x_ref, b)):
        nu = null_vector(task.jacobian(robot, q))
        out[k] = _project(robot, task, q + eps * bk * nu / np.linalg.norm(nu), x)
    return out


def _differences(trans: Transcription, Q, b, eps: float = EPS) -> tuple[float, float]:
    """First (J+ - J-)/(2 eps) and second (J+ + J- - 2 J0)/eps^2 differences of the transcribed
    cost along the perturbation b(t) nu(q(t))."""
    robot, task = trans.problem.robot, trans.problem.task
    x_ref = task.reference(trans.t).value
    J0 = trans.objective(Q)
    Jp = trans.objective(_perturbed(robot, task, Q, x_ref, b, eps))
    Jm = trans.objective(_perturbed(robot, task, Q, x_ref, b, -eps))
    return (Jp - Jm) / (2 * eps), (Jp + Jm - 2 * J0) / eps**2


@pytest.fixture(scope="module")
def variations(cfg, reports):
    """{(intervals, rank, shape): (first, second difference)} for every solution: the bumps on
    both grids, the ramps on the coarser one."""
    problem, T = cfg.problem, cfg.problem.task.duration
    out = {}
    for n in GRIDS:
        trans = Transcription(problem, n)
        fine = Shooter(problem, dataclasses.replace(cfg.settings, dt=T / n))
        s = trans.t / T
        shapes = dict(BUMPS) | (dict(RAMPS) if n == GRIDS[0] else {})
        for o in reports:
            traj = fine.trajectory(np.array(o["start_configuration"]))
            assert np.allclose(traj.t, trans.t, atol=1e-12)
            for name, shape in shapes.items():
                out[n, o["rank"], name] = _differences(trans, traj.q, shape(s))
    return out


def _own_ode(problem, sign: float, rate: float, grid: np.ndarray, q0: np.ndarray):
    """Integrate qdd = J_M+ a + sign (I - J_M+ J) M^-1 n from rest at q0 (CasADi CVODES), with
    a the Baumgarte-stabilised task acceleration; sign = -1 is the derived law, +1 eq. 4-24 as
    printed. Returns the trajectory on ``grid`` (qdd from the right-hand side)."""
    robot, S = problem.robot, problem.robot.symbolic
    T = problem.task.functions(robot)
    n = robot.nv
    q, qd, t = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("t")
    x, xd, xdd = problem.task.symbolic_reference(t)
    M, J = S.mass_matrix(q), T.jacobian(q)
    coriolis = S.nonlinear(q, qd) - S.gravity(q)
    Minv = ca.inv(M)
    pinv = Minv @ J.T @ ca.inv(J @ Minv @ J.T)  # J_M+, the inertia-weighted pseudoinverse
    a = xdd - T.drift(q, qd) + 2 * rate * (xd - J @ qd) + rate**2 * (x - T.value(q))
    qdd = pinv @ a + sign * (ca.DM.eye(n) - pinv @ J) @ Minv @ coriolis
    z = ca.vertcat(q, qd)
    rhs = ca.Function("rhs", [t, z], [qdd])
    opts = {"abstol": 1e-13, "reltol": 1e-11, "max_num_steps": 100000}
    integ = ca.integrator("own", "cvodes", {"x": z, "t": t, "ode": ca.vertcat(qd, qdd)}, 0.0,
                          grid[1:], opts)  # fmt: skip
    z0 = np.concatenate([q0, np.zeros(n)])
    Z = np.column_stack([z0, np.asarray(integ(x0=z0)["xf"])]).T
    Qdd = np.array([np.asarray(rhs(tk, zk)).ravel() for tk, zk in zip(grid, Z)])
    return JointTrajectory(grid, Z[:, :n], Z[:, n:], Qdd)


@pytest.fixture(scope="module")
def own_trajectories(cfg, result):
    """Both sign conventions integrated from the best solution's start configuration."""
    q0 = result.trajectory.q[0]
    return {
        sign: _own_ode(cfg.problem, sign, cfg.settings.stabilisation, result.trajectory.t, q0)
        for sign in (-1.0, 1.0)
    }


@pytest.fixture(scope="module")
def curve(cfg, result):
    """The self-motion manifold of the start point traced from the best solution's start."""
    problem = cfg.problem
    points, closed = trace_manifold(
        ManifoldProjector(problem.robot, problem.task, problem.task.start_value),
        result.trajectory.q[0],
        cfg.settings.manifold_step,
    )
    assert closed
    return points


def _ranks(reports, minimum: bool | None = None):
    return [o["rank"] for o in reports if minimum is None or o["minimum"] is minimum]


# -- the solutions --------------------------------------------------------------------------------


def test_solution_count_and_minima_costs(result, reports):
    """8 solutions, 5 minima whose KE integrals match the measured Table 4-4 values (1e-4 rel)."""
    assert result.success, result.message
    assert result.details["solutions"] == len(reports) == KNOWN_SOLUTIONS
    minima = [o["objective"] for o in reports if o["minimum"]]
    assert result.details["minima"] == len(minima) == len(KNOWN_MINIMA)
    np.testing.assert_allclose(minima, KNOWN_MINIMA, rtol=1e-4)


def test_reported_optima_are_the_reintegrated_solutions(result, solutions):
    """result.optima holds each solution's trajectory: the re-integration agrees (1e-9 rad)."""
    assert len(result.optima) == len(solutions)
    for (o, traj), planned in zip(solutions, result.optima):
        np.testing.assert_allclose(planned.t, traj.t, atol=1e-12)
        np.testing.assert_allclose(planned.q, traj.q, atol=1e-9, err_msg=f"rank {o['rank']}")
        np.testing.assert_allclose(planned.qd, traj.qd, atol=1e-8, err_msg=f"rank {o['rank']}")


def test_solutions_track_the_path(cfg, solutions):
    """At dt = 0.001 s along the whole motion |fk(q(t)) - x_ref(t)| <= 1e-6 m (Pinocchio fk)."""
    robot, task = cfg.problem.robot, cfg.problem.task
    for o, traj in solutions:
        assert np.allclose(np.diff(traj.t), 0.001, atol=1e-12)
        assert traj.t[-1] == pytest.approx(task.duration, abs=1e-12)
        x = np.array([task.value(robot, q) for q in traj.q])
        err = np.linalg.norm(x - task.reference(traj.t).value, axis=1)
        assert err.max() <= 1e-6, f"rank {o['rank']}: tracking error {err.max():.3g} m"


def test_solutions_start_on_the_start_point(cfg, solutions):
    """|fk(q(0)) - x0| <= 1e-9 m for every solution."""
    robot, task = cfg.problem.robot, cfg.problem.task
    x0 = task.start_value
    for o, traj in solutions:
        err = np.linalg.norm(task.value(robot, traj.q[0]) - x0)
        assert err <= 1e-9, f"rank {o['rank']}: start error {err:.3g} m"
        np.testing.assert_allclose(traj.q[0], o["start_configuration"], atol=1e-12)


def test_solutions_start_at_rest(solutions):
    """qd(0) = 0 exactly for every solution."""
    for o, traj in solutions:
        assert np.all(traj.qd[0] == 0.0), f"rank {o['rank']}: qd(0) = {traj.qd[0]}"


def test_solutions_end_at_rest(solutions):
    """|qd(T)| <= 1e-6 rad/s for every solution (the boundary condition eq. 4-25)."""
    for o, traj in solutions:
        speed = np.abs(traj.qd[-1]).max()
        assert speed <= 1e-6, f"rank {o['rank']}: |qd(T)| = {speed:.3g} rad/s"


def test_torque_lies_in_the_range_of_jacobian_transpose(cfg, solutions, zero_gravity):
    """Euler-Lagrange: M qdd + n (Pinocchio RNEA) has no null-space component (1e-6 relative)."""
    for o, traj in solutions:
        ratio = null_torque_ratio(cfg.problem.robot, cfg.problem.task, zero_gravity, traj, INTERIOR)
        assert ratio.max() <= 1e-6, f"rank {o['rank']}: null-space torque ratio {ratio.max():.3g}"


# -- stationarity and the second variation ---------------------------------------------------------


def _offset(variations, n, rank) -> float:
    """max over the bumps of |first / second difference| [rad]: the perturbation amplitude at
    which the first-order change would equal the second-order one."""
    return max(abs(variations[n, rank, b][0] / variations[n, rank, b][1]) for b in BUMPS)


@pytest.mark.parametrize("rank", range(1, KNOWN_SOLUTIONS + 1))
def test_solution_is_stationary_along_null_space(variations, rank):
    """On 400 intervals |dJ/deps| / (d2J/deps2) <= 1e-2 rad for interior null-space bumps."""
    offset = _offset(variations, GRIDS[1], rank)
    assert offset <= 1e-2, f"rank {rank}: first/second difference {offset:.3g} rad"


def test_minima_are_stationary_to_discretisation_accuracy(variations, reports):
    """For the best and each minimum the first/second difference ratio is <= 5e-3 rad (400)."""
    for rank in _ranks(reports, minimum=True):
        offset = _offset(variations, GRIDS[1], rank)
        assert offset <= 5e-3, f"rank {rank}: first/second difference {offset:.3g} rad"


@pytest.mark.parametrize("rank", range(1, KNOWN_SOLUTIONS + 1))
def test_stationarity_residual_shrinks_with_the_grid(variations, rank):
    """The residual is discretisation error: from 200 to 400 intervals it falls to <= 0.6x."""
    coarse, fine = (_offset(variations, n, rank) for n in GRIDS)
    assert fine <= 0.6 * coarse, f"rank {rank}: {coarse:.3g} -> {fine:.3g} rad"


def test_minima_have_positive_second_difference(variations, reports):
    """Minima: (J+ + J- - 2 J0)/eps^2 >= 1e-3 J s/rad^2 along every bump and end-moving ramp."""
    for rank in _ranks(reports, minimum=True):
        for (n, r, shape), (_, second) in variations.items():
            if r == rank:
                assert second >= 1e-3, f"rank {rank}, {shape} on {n}: {second:.3g}"


def test_non_minima_have_a_descent_direction(variations, reports):
    """Each 'not a minimum' has a ramp with second difference <= -1e-4 J s/rad^2."""
    saddles = _ranks(reports, minimum=False)
    assert saddles
    for rank in saddles:
        worst = min(variations[GRIDS[0], rank, shape][1] for shape in RAMPS)
        assert worst <= -1e-4, f"rank {rank}: smallest second difference {worst:.3g}"


# -- the sign of eq. 4-24 ------------------------------------------------------------------------


def test_own_ode_with_derived_sign_reproduces_the_planner(result, own_trajectories):
    """The independent ODE with the minus sign retraces the best solution (1e-7 rad)."""
    np.testing.assert_allclose(own_trajectories[-1.0].q, result.trajectory.q, atol=1e-7)


def test_printed_sign_violates_the_range_condition(cfg, own_trajectories, zero_gravity):
    """With eq. 4-24's plus sign the torque has a null-space component >= 1e-2 relative."""
    ratio = null_torque_ratio(
        cfg.problem.robot, cfg.problem.task, zero_gravity, own_trajectories[1.0], INTERIOR
    )
    assert ratio.max() >= 1e-2, f"null-space torque ratio only {ratio.max():.3g}"


def test_printed_sign_is_not_stationary(cfg, own_trajectories):
    """With the plus sign |dJ/deps| / (d2J/deps2) >= 0.1 rad (200 intervals), the minus < 5e-3."""
    trans = Transcription(cfg.problem, GRIDS[0])
    stride = round(trans.dt / own_trajectories[1.0].dt)
    b = BUMPS["sin^2"](trans.t / cfg.problem.task.duration)
    offsets = {}
    for sign, traj in own_trajectories.items():
        Q = traj.q[::stride]
        assert Q.shape == (trans.nodes, 3)
        first, second = _differences(trans, Q, b)
        offsets[sign] = abs(first / second)
    assert offsets[-1.0] <= 5e-3, offsets
    assert offsets[1.0] >= 0.1, offsets


# -- null_vector and trace_manifold -----------------------------------------------------------------


@pytest.mark.parametrize("m", [1, 2, 3, 5])
def test_null_vector_annihilates_random_jacobians(m):
    """|J null_vector(J)| <= 1e-12 for random m x (m+1) Jacobians (and the vector is nonzero)."""
    rng = np.random.default_rng(m)
    for _ in range(20):
        J = rng.standard_normal((m, m + 1))
        nu = null_vector(J)
        assert np.abs(J @ nu).max() <= 1e-12
        assert np.linalg.norm(nu) > 1e-6


@pytest.mark.parametrize("m", [1, 2, 3, 5])
def test_null_vector_norm_is_the_gram_determinant_root(m):
    """|null_vector(J)|^2 = det(J J^T) (Cauchy-Binet), 1e-10 relative."""
    rng = np.random.default_rng(100 + m)
    for _ in range(20):
        J = rng.standard_normal((m, m + 1))
        assert np.linalg.norm(null_vector(J)) ** 2 == pytest.approx(
            np.linalg.det(J @ J.T), rel=1e-10
        )


def test_null_vector_is_continuous_along_the_manifold(cfg, curve):
    """Consecutive normalised null vectors along the traced curve (closing it too) have dot >= 0.99."""
    robot, task = cfg.problem.robot, cfg.problem.task
    nus = np.array([null_vector(task.jacobian(robot, q)) for q in curve])
    nus /= np.linalg.norm(nus, axis=1, keepdims=True)
    dots = np.sum(nus * np.roll(nus, -1, axis=0), axis=1)
    assert dots.min() >= 0.99, f"smallest dot product {dots.min():.3g}"


def test_trace_manifold_stays_on_the_start_point(cfg, curve):
    """Every traced point satisfies |fk(q) - x0| <= 1e-10 m."""
    robot, task = cfg.problem.robot, cfg.problem.task
    x0 = task.start_value
    err = np.array([np.linalg.norm(task.value(robot, q) - x0) for q in curve])
    assert err.max() <= 1e-10


def test_trace_manifold_is_a_closed_curve(cfg, curve):
    """Steps of 0.9-1.1 manifold_step, and the last point within 2 steps of the first."""
    step = cfg.settings.manifold_step
    assert len(curve) > 100
    gaps = np.linalg.norm(np.diff(curve, axis=0), axis=1)
    assert gaps.min() >= 0.9 * step and gaps.max() <= 1.1 * step, (gaps.min(), gaps.max())
    assert np.linalg.norm(curve[-1] - curve[0]) <= 2 * step


def test_trace_manifold_covers_both_elbow_branches(curve):
    """Along the curve joints 2 and 3 each take both signs (beyond +-0.5 rad)."""
    for j in (1, 2):
        assert curve[:, j].min() < -0.5 and curve[:, j].max() > 0.5, (j, curve[:, j].min())


def test_trace_manifold_passes_every_solution_start(curve, reports, cfg):
    """Every solution's start configuration is within one manifold_step of the traced curve."""
    step = cfg.settings.manifold_step
    for o in reports:
        d = np.linalg.norm(curve - np.array(o["start_configuration"]), axis=1).min()
        assert d <= step, f"rank {o['rank']}: {d:.3g} rad from the curve"


# -- configs the method cannot take ----------------------------------------------------------------


@pytest.mark.parametrize(
    "problem, key, value, reason",
    [
        ("case_1b.yaml", "constraints", "['joint_position', 'joint_velocity']",
         "the variational method cannot take inequality constraints"),
        ("case_2a.yaml", "cost", "['torque']",
         "the variational method solves the kinetic-energy problem only"),
    ],
)  # fmt: skip
def test_validate_refuses_unsupported_problem(problem, key, value, reason, tmp_path, capsys):
    """A variational run config on a constrained or torque-cost case: exit 2, one line naming the
    problem file and its key."""
    config = tmp_path / "variational.yaml"
    path = PROBLEMS / "global" / problem
    doc = {"problem": str(path), "planner": {"kind": "variational"}}
    config.write_text(yaml.safe_dump(doc), encoding="utf-8")
    rc = main(["validate", str(config)])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1, err
    assert err.strip() == f"ikopt: error: {path}: {key} = {value}: {reason}", err
