"""PMKE and PMCI (ikopt.local.predictive, thesis §6.2) checked against independent sources: the
null-space property with Pinocchio Jacobians, the spline's boundary conditions by exact cubic
fits of its values, the prediction window's sample times against the task, the prediction NLP
against scipy on the same cost built from Pinocchio numerics, KI against numpy SVD, and both
methods through ``ikopt run`` on planar3r and panda."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import scipy.optimize
import yaml

from ikopt.cli import main
from ikopt.config.loader import load_problem
from ikopt.local import LSV, EngineSettings, kinematic_indices, run_batch
from ikopt.local.predictive import (
    KI_COEFFICIENTS,
    HermiteSpline,
    PredictionNlp,
    PredictionSettings,
    PredictiveSecondary,
    index_cost,
)
from ikopt.planners import make_planner
from ikopt.planners.local import LocalSettings, MethodKind
from ikopt.task import Line, PositionTask, SmoothProfile

from .helpers import PROBLEMS, get_robot

LINE_040 = PROBLEMS / "chapter6" / "c4_line_7_8pi_040.yaml"  # the shipped PMKE/PMCI configs' task
LINE_070 = PROBLEMS / "chapter6" / "c4_line_7_8pi_070.yaml"
PANDA_Q0 = [-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]  # problems/panda_line.yaml's start [rad]
DT = 0.001  # [s]


def ee_position(robot, q: np.ndarray) -> np.ndarray:
    """Pinocchio's world position [m] of the end-effector frame on the robot's task axes."""
    return robot.frame_placement(q).translation[list(robot.task_space.rows)]


def ee_jacobian(robot, q: np.ndarray) -> np.ndarray:
    """Pinocchio's world-aligned linear Jacobian [m/rad] of the end effector, task-axes rows."""
    return robot.frame_jacobian(q)[list(robot.task_space.rows)]


def robot_task(robot) -> PositionTask:
    """The position task of a bare robot on its task axes (the reference is never sampled: only
    the task functions are used)."""
    m = len(robot.task_space.rows)
    line = Line(np.zeros(m), np.eye(m)[0], SmoothProfile(0.1, 1.0))
    return PositionTask(line, axes=robot.task_space.rows)


def panda_problem(directory: Path) -> Path:
    """problems/panda_line.yaml's 0.3 m line, started from its start configuration (fixed)."""
    spec = {
        "name": "panda_fixed_line",
        "robot": "panda",
        "task": {
            "kind": "line",
            "start_configuration": PANDA_Q0,
            "direction": [0.0, 1.0, 0.0],
            "length": 0.3,
            "duration": 1.0,
        },
        "initial": {"kind": "fixed", "configuration": PANDA_Q0},
    }
    path = directory / "panda_fixed_line.yaml"
    path.write_text(yaml.safe_dump(spec), encoding="utf-8")
    return path


@functools.cache
def problem(name: str):
    """The planar3r 0.40 m chapter-6 line or the fixed-start panda line, loaded once."""
    if name == "planar3r":
        return load_problem(LINE_040)
    import tempfile

    with tempfile.TemporaryDirectory(prefix="ikopt-test-") as directory:
        return load_problem(panda_problem(Path(directory)))


class Recording:
    """Wraps a secondary task: keeps (k, q, secondary velocity) of every step of trajectory 0."""

    def __init__(self, inner) -> None:
        self.inner, self.steps = inner, []

    def __call__(self, k, t, q, qd, terms):
        out = self.inner(k, t, q, qd, terms)
        self.steps.append((k, q[0].copy(), out[0].copy()))
        return out


@functools.cache
def pmke_run(name: str):
    """A whole PMKE run (Table 6-2 settings, open loop) of ``problem(name)`` with its recording."""
    p = problem(name)
    rec = Recording(PredictiveSecondary(p.robot, [p.task], PredictionSettings(), DT))
    q0 = p.initial.configuration[None]
    run = run_batch(p.robot, LSV(), [p.task], q0, EngineSettings(indices=False), secondary=rec)
    return p, run, rec


# -- null space ----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["planar3r", "panda"])
def test_secondary_velocity_in_null_space_moves_no_end_effector(name):
    """Along a PMKE run, J(q) (I - J+ J) qd_secondary = 0 with J from Pinocchio (1e-10 m/s,
    relative above 1), while the projected secondary velocity itself is not negligible."""
    p, _, rec = pmke_run(name)
    worst, largest = 0.0, 0.0
    for _, q, qd0 in rec.steps[::5]:
        J = ee_jacobian(p.robot, q)
        projected = LSV().null_space(J[None], qd0[None])[0]
        worst = max(worst, np.abs(J @ projected).max() / max(1.0, np.abs(qd0).max()))
        largest = max(largest, np.abs(projected).max())
    assert worst <= 1e-10, f"J (I - J+ J) qd_secondary up to {worst:.3g}"
    assert largest > 1e-2, f"the secondary task never acted (largest {largest:.3g} rad/s)"


@pytest.mark.parametrize("name", ["planar3r", "panda"])
def test_pmke_joint_velocity_has_plain_lsv_task_velocity(name):
    """Along a PMKE run, J(q_k) qd_{k+1} equals J(q_k) J+ v_k of plain LSV (numpy pinv, Pinocchio
    J, v_k the task's reference chord) to 1e-10 m/s, though the joint velocities differ."""
    p, run, _ = pmke_run(name)
    x = p.task.reference(run.t).value
    worst, differs = 0.0, 0.0
    for k in range(0, len(run.t) - 1, 5):
        q, qd_next = run.q[0, k], run.qd[0, k + 1]
        J = ee_jacobian(p.robot, q)
        v = (x[k + 1] - x[k]) / DT
        qd_lsv = np.linalg.pinv(J) @ v
        worst = max(worst, np.abs(J @ qd_next - J @ qd_lsv).max() / max(1.0, np.abs(v).max()))
        differs = max(differs, np.abs(qd_next - qd_lsv).max())
    assert worst <= 1e-10, f"J qd differs from plain LSV's by up to {worst:.3g}"
    assert differs > 1e-2, f"PMKE's joint velocities equal plain LSV's (max diff {differs:.3g})"


# -- spline ------------------------------------------------------------------------------------------
def cubic_at(spline: HermiteSpline, coef: np.ndarray, u: float, span: tuple[float, float]):
    """Value, first and second u-derivative at ``u`` from the exact cubic through four of the
    spline's values inside one knot span (independent of any spline derivative code)."""
    nodes = np.linspace(span[0], span[1], 4)
    values = spline.basis_at(nodes) @ coef  # (4, n)
    V = np.vander(nodes - u, 4, increasing=True)  # c0 + c1 s + c2 s^2 + c3 s^3
    c = np.linalg.solve(V, values)
    return c[0], c[1], 2 * c[2]


@pytest.mark.parametrize("h", [1, 2, 4])
@pytest.mark.parametrize("dT", [0.1, 0.037])
def test_spline_meets_boundary_conditions(h, dT):
    """The spline starts at q0 with qd0, qdd0 [rad/s, rad/s^2], passes through every predicted
    configuration and ends at the last with zero velocity and acceleration (1e-10, relative)."""
    rng = np.random.default_rng(h)
    n = 3
    q0, qd0, qdd0 = rng.normal(size=n), rng.normal(size=n), 5 * rng.normal(size=n)
    Q = q0 + rng.normal(scale=0.3, size=(h, n))
    spline = HermiteSpline(h)
    coef = spline.coefficients(q0, qd0, qdd0, Q, dT)
    knots = np.unique(spline.knots)
    value, d1, d2 = cubic_at(spline, coef, 0.0, (knots[0], knots[1]))
    tol = 1e-10
    np.testing.assert_allclose(value, q0, rtol=tol, atol=tol)
    np.testing.assert_allclose(d1 / dT, qd0, rtol=tol, atol=tol)
    np.testing.assert_allclose(d2 / dT**2, qdd0, rtol=tol, atol=tol)
    np.testing.assert_allclose(spline.basis_at(np.arange(1, h + 1)) @ coef, Q, rtol=tol, atol=tol)
    value, d1, d2 = cubic_at(spline, coef, float(h), (knots[-2], knots[-1]))
    np.testing.assert_allclose(value, Q[-1], rtol=tol, atol=tol)
    np.testing.assert_allclose(d1 / dT, 0.0, atol=tol)
    np.testing.assert_allclose(d2 / dT**2, 0.0, atol=tol)


@pytest.mark.parametrize("h", [1, 2, 4, 10])
def test_spline_basis_equals_scipy_design_matrix(h):
    """The spline's basis values equal scipy's B-spline design matrix on the same knots bit for
    bit, at 2001 times over [0, h], the knots and their floating-point neighbours, and clipped
    times outside."""
    from scipy.interpolate import BSpline

    spline = HermiteSpline(h)
    t = spline.knots
    u = np.concatenate(
        [np.linspace(-0.5, h + 0.5, 2001), t, np.nextafter(t, -1), np.nextafter(t, 9)]
    )
    expected = BSpline.design_matrix(np.clip(u, 0, h), t, spline.k).toarray()
    np.testing.assert_array_equal(spline.basis_at(u), expected)


def test_spline_holds_last_prediction_after_horizon():
    """Past the window (u > h) the spline stays at the last predicted configuration (1e-12)."""
    rng = np.random.default_rng(3)
    Q = rng.normal(size=(2, 3))
    spline = HermiteSpline(2)
    coef = spline.coefficients(np.zeros(3), rng.normal(size=3), rng.normal(size=3), Q, 0.1)
    after = spline.basis_at([2.0, 2.5, 7.0]) @ coef
    np.testing.assert_allclose(after, np.repeat(Q[-1:], 3, axis=0), rtol=0, atol=1e-12)


# -- prediction window ----------------------------------------------------------------------------
class RecordingNlp:
    """Stands in for a PredictionNlp: solves with it and records (t0, dT, x_ref) of each call."""

    def __init__(self, nlp) -> None:
        self.nlp, self.t, self.calls = nlp, None, []

    def solve(self, q0, x_ref, dT, guess):
        self.calls.append((self.t, dT, np.array(x_ref)))
        return self.nlp.solve(q0, x_ref, dT, guess)


def window_run(task, settings: PredictionSettings, q0):
    """Run LSV + the predictive secondary on ``task``; return it, every update's record and
    the spline coefficients in use after each step (t, copy)."""
    sec = PredictiveSecondary(get_robot("planar3r"), [task], settings, DT)
    sec.nlp = RecordingNlp(sec.nlp)
    splines = []

    def secondary(k, t, q, qd, terms):
        sec.nlp.t = t
        out = sec(k, t, q, qd, terms)
        splines.append((t, None if sec.coef[0] is None else sec.coef[0].copy()))
        return out

    run_batch(get_robot("planar3r"), LSV(), [task], q0[None], EngineSettings(indices=False),
              secondary=secondary)  # fmt: skip
    return sec, sec.nlp.calls, splines


def test_prediction_window_shrinks_to_remaining_time():
    """By default every update predicts at t0 + i dT with dT = 0.1 s while the window fits and
    dT = (T - t0) / h after, so the last sample lands on T; the references are the task's at
    those times (1e-12 s, 1e-12 m)."""
    p = problem("planar3r")
    s = PredictionSettings()
    sec, calls, _ = window_run(p.task, s, p.initial.configuration)
    T = p.task.duration
    assert [round(c[0], 9) for c in calls] == [round(0.05 * i, 9) for i in range(20)]
    for t0, dT, x_ref in calls:
        expected = s.step if T - t0 >= s.horizon * s.step - 1e-12 else (T - t0) / s.horizon
        assert abs(dT - expected) <= 1e-12, (t0, dT, expected)
        times = t0 + dT * np.arange(1, s.horizon + 1)
        assert times[-1] <= T + 1e-12
        np.testing.assert_allclose(x_ref, p.task.reference(times).value, rtol=0, atol=1e-12)
    t0, dT, _ = calls[-1]
    assert abs(t0 + s.horizon * dT - T) <= 1e-12 and dT < s.step
    assert sec.failures == 0


def test_freeze_keeps_last_prediction_for_final_window():
    """With ``freeze`` (thesis steps 9-10) updates stop once less than h dT remains: the last is
    at t0 = T - h dT with dT = 0.1 s (no sample beyond T), and the spline is not changed after
    it (1e-12)."""
    p = problem("planar3r")
    s = PredictionSettings(freeze=True)
    sec, calls, splines = window_run(p.task, s, p.initial.configuration)
    T = p.task.duration
    last = T - s.horizon * s.step
    assert [round(c[0], 9) for c in calls] == [round(0.05 * i, 9) for i in range(17)]
    assert all(abs(dT - s.step) <= 1e-12 for _, dT, _ in calls)
    assert max(t0 + s.horizon * dT for t0, dT, _ in calls) <= T + 1e-12
    assert abs(sec.t0[0] - last) <= 1e-12 and sec.frozen[0] and sec.failures == 0
    frozen = [c for t, c in splines if t >= last - 1e-12]
    assert len(frozen) == round((T - last) / DT)
    for c in frozen[1:]:
        np.testing.assert_allclose(c, frozen[0], rtol=0, atol=1e-12)


def test_freeze_never_predicts_beyond_a_short_task():
    """With ``freeze`` on a task shorter than the window (T = 0.15 s < h dT = 0.2 s), no
    predicted sample time exceeds T (1e-12 s)."""
    p = problem("planar3r")
    line = p.task.trajectory
    task = PositionTask(Line(line.start, line.direction, SmoothProfile(0.02, 0.15)), p.task.axes)
    s = PredictionSettings(freeze=True)
    _, calls, _ = window_run(task, s, p.initial.configuration)
    assert calls, "no prediction at all"
    assert max(t0 + s.horizon * dT for t0, dT, _ in calls) <= task.duration + 1e-12


# -- prediction NLP ------------------------------------------------------------------------------
@functools.cache
def prediction_case(hard_tracking: bool):
    """The planar3r state of an LSV run at t0 = 0.3 s on the 0.40 m line, the task's references
    at t0 + dT, t0 + 2 dT, the planner's warm start onto them, and the SQP's prediction."""
    p = problem("planar3r")
    r, task = p.robot, p.task
    run = run_batch(r, LSV(), [task], p.initial.configuration[None],
                    EngineSettings(indices=False), duration=0.3)  # fmt: skip
    q0 = run.q[0, -1]
    s = PredictionSettings(hard_tracking=hard_tracking)
    x_ref = task.reference(0.3 + s.step * np.arange(1, s.horizon + 1)).value
    sec = PredictiveSecondary(r, [task], s, DT)
    guess = sec.onto_path(q0, np.repeat(q0[None], s.horizon, axis=0), x_ref)
    Q, _, ok = PredictionNlp(r, task, s).solve(q0, x_ref, s.step, guess)
    return r, s, q0, x_ref, guess, Q, ok


def eq_6_1(r, s, q0, x_ref, z, tracking=True):
    """Eq. 6-1 [J s] from Pinocchio's fk and kinetic energy with backward-difference velocities."""
    Q, prev, f = z.reshape(s.horizon, -1), q0, 0.0
    for qi, xi in zip(Q, x_ref):
        e = ee_position(r, qi) - xi
        f += s.tracking_weight * (e @ e) * tracking + r.kinetic_energy(qi, (qi - prev) / s.step)
        prev = qi
    return f * s.step


def central_gradient(f, z, step=1e-6):
    """Central-difference gradient of f at z."""
    return np.array([(f(z + d) - f(z - d)) / (2 * step) for d in step * np.eye(len(z))])


def test_prediction_matches_independent_minimisation():
    """The SQP prediction equals scipy BFGS's minimum of eq. 6-1 (Pinocchio numerics,
    central-difference gradient) from the same warm start: 1e-6 rad, cost 1e-9 relative."""
    r, s, q0, x_ref, guess, Q, ok = prediction_case(False)
    assert ok
    f = functools.partial(eq_6_1, r, s, q0, x_ref)
    res = scipy.optimize.minimize(f, guess.ravel(), jac=lambda z: central_gradient(f, z),
                                  method="BFGS", options={"gtol": 1e-10, "maxiter": 500})  # fmt: skip
    np.testing.assert_allclose(Q.ravel(), res.x, rtol=0, atol=1e-6)
    assert f(Q.ravel()) <= res.fun * (1 + 1e-9), (f(Q.ravel()), res.fun)


def test_prediction_is_a_local_minimum():
    """At the SQP prediction the central-difference gradient of eq. 6-1 (Pinocchio) vanishes
    (1e-7 J s/rad) and its finite-difference Hessian is positive definite."""
    r, s, q0, x_ref, _, Q, ok = prediction_case(False)
    assert ok
    f = functools.partial(eq_6_1, r, s, q0, x_ref)
    z = Q.ravel()
    assert np.abs(central_gradient(f, z)).max() <= 1e-7
    step = 1e-4
    H = np.array([(central_gradient(f, z + d) - central_gradient(f, z - d)) / (2 * step)
                  for d in step * np.eye(len(z))])  # fmt: skip
    assert np.linalg.eigvalsh((H + H.T) / 2).min() > 0


def test_prediction_never_costs_more_than_its_guess():
    """From 20 random guesses around the state (0.5 rad), a prediction reported successful
    never has a higher eq. 6-1 (Pinocchio) than its guess (1e-9 relative): an SQP stop at a
    saddle uphill of the guess is replaced by the guess (some are, here)."""
    r, s, q0, x_ref, _, _, _ = prediction_case(False)
    nlp = PredictionNlp(r, problem("planar3r").task, s)
    f = functools.partial(eq_6_1, r, s, q0, x_ref)
    rng = np.random.default_rng(3)
    for _ in range(20):
        guess = q0 + rng.uniform(-0.5, 0.5, (s.horizon, r.nv))
        Q, _, ok = nlp.solve(q0, x_ref, s.step, guess)
        if ok:
            assert f(Q.ravel()) <= f(guess.ravel()) * (1 + 1e-9) + 1e-12
    assert nlp.ascents > 0


def test_hard_tracking_prediction_is_on_the_path():
    """With hard_tracking, Pinocchio's fk of every predicted configuration equals the reference
    (1e-8 m), and the kinetic-energy sum equals scipy SLSQP's constrained minimum from the same
    warm start (1e-6 rad, 1e-8 relative)."""
    r, s, q0, x_ref, guess, Q, ok = prediction_case(True)
    assert ok
    for qi, xi in zip(Q, x_ref):
        np.testing.assert_allclose(ee_position(r, qi), xi, rtol=0, atol=1e-8)
    f = functools.partial(eq_6_1, r, s, q0, x_ref, tracking=False)
    cons = [{"type": "eq",
             "fun": lambda z, i=i: ee_position(r, z.reshape(s.horizon, -1)[i]) - x_ref[i]}
            for i in range(s.horizon)]  # fmt: skip
    res = scipy.optimize.minimize(f, guess.ravel(), method="SLSQP", constraints=cons,
                                  options={"ftol": 1e-14, "maxiter": 500})  # fmt: skip
    assert res.success, res.message
    np.testing.assert_allclose(Q.ravel(), res.x, rtol=0, atol=1e-6)
    assert abs(f(Q.ravel()) - res.fun) <= 1e-8 * res.fun


def whole_nlp_derivatives(nlp: PredictionNlp) -> ca.Function:
    """CasADi's derivatives of the whole prediction NLP (one graph, as sqpmethod builds them by
    default): (x, p, sigma, lam_g) -> (Hessian of sigma f + lam_g^T g, f, grad f, g, jac g)."""
    P = nlp.problem
    sigma, lam = ca.SX.sym("sigma"), ca.SX.sym("lam", P["g"].shape[0])
    H = ca.hessian(sigma * P["f"] + ca.dot(lam, P["g"]), P["x"])[0]
    outs = [H, P["f"], ca.gradient(P["f"], P["x"]), P["g"], ca.jacobian(P["g"], P["x"])]
    return ca.Function("whole", [P["x"], P["p"], sigma, lam], outs)


def derivative_cases():
    """(robot, task, settings, scene) of the sample-derivative tests: planar3r and the Panda,
    PMKE penalty and hard forms and PMCI's index cost, h = 4, and planar3r with the obstacle
    problem's scene (clearance rows)."""
    for name in ("planar3r", "panda"):
        r = get_robot(name)
        for hard, cost in ((False, "kinetic"), (True, "kinetic"), (False, "indices")):
            s = PredictionSettings(horizon=4, hard_tracking=hard, cost=cost)
            yield r, robot_task(r), s, None
    p = load_problem(PROBLEMS / "planar_obstacle.yaml")
    yield p.robot, p.task, PredictionSettings(horizon=4), p.constraint("clearance").scene


@pytest.mark.parametrize("case", range(7))
def test_sample_derivatives_equal_whole_nlp_derivatives(case):
    """The per-sample Lagrangian Hessian (sqpmethod's ``hess_lag`` of ``hessian = "samples"``)
    and the per-sample objective, gradient, constraints and Jacobian (its ``jac_fg``) equal
    CasADi's derivatives of the whole NLP at random points, multipliers and dT: same
    sparsity, 1e-13 relative to the largest entry."""
    r, task, s, scene = list(derivative_cases())[case]
    nlp = PredictionNlp(r, task, s, scene)
    whole = whole_nlp_derivatives(nlp)
    rng = np.random.default_rng(case)
    x = rng.uniform(-1.0, 1.0, nlp.problem["x"].shape[0])
    p = np.concatenate([rng.uniform(-1, 1, nlp.problem["p"].shape[0] - 1), [0.07]])
    lam = rng.uniform(-1.0, 1.0, nlp.lbg.shape[0])
    ref = whole(x, p, 1.7, lam)
    got = [nlp.sample_hessian()(x, p, 1.7, lam), *nlp.sample_jacobian()(x, p)]
    for a, b in zip(got, ref):
        a, b = np.array(ca.densify(a)), np.array(ca.densify(b))
        assert a.shape == b.shape
        if b.size:
            assert np.abs(a - b).max() <= 1e-13 * max(np.abs(b).max(), 1.0)
    assert nlp.sample_hessian().sparsity_out(0) == whole.sparsity_out(0)
    assert nlp.sample_jacobian().sparsity_out(3) == whole.sparsity_out(4)


@pytest.mark.parametrize("name", ["planar3r", "panda"])
def test_sample_hessian_solve_equals_graph_hessian_solve(name):
    """Around the prediction NLP's minimum (Ipopt on the same problem, h = 6 over the first
    0.6 s, penalty form), from 10 guesses 0.01 rad off: wherever the SQP converges with both
    the per-sample and the whole-graph Hessian and Jacobian it returns the same prediction
    (1e-7 rad: both stop at a KKT residual below 1e-9, measured 1.1e-9 rad apart on planar3r),
    and each converges from at least 8 (interpreted solves). Not the same flag on
    every guess: the un-convexified SQP amplifies round-off (measured on the Panda: one guess
    converges in 10 iterations with one and stops at max_iter with the other)."""
    p = problem(name)
    r, task, q0 = p.robot, p.task, p.initial.configuration
    nlps = [PredictionNlp(r, task, PredictionSettings(horizon=6, hessian=hs))
            for hs in ("graph", "samples")]  # fmt: skip
    x_ref = task.reference(0.1 * np.arange(1, 7)).value
    sec = PredictiveSecondary(r, [task], PredictionSettings(horizon=6), DT)
    guess = sec.onto_path(q0, np.repeat(q0[None], 6, axis=0), x_ref)
    pv = np.concatenate([q0, x_ref.reshape(-1), [0.1]])
    ipopt = ca.nlpsol("reference", "ipopt", nlps[0].problem,
                      {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}})  # fmt: skip
    sol = ipopt(x0=guess.reshape(-1), p=pv, lbx=nlps[0].lbx, ubx=nlps[0].ubx,
                lbg=nlps[0].lbg, ubg=nlps[0].ubg)  # fmt: skip
    assert ipopt.stats()["success"]
    Q_star = np.asarray(sol["x"]).reshape(6, -1)
    rng = np.random.default_rng(2)
    oks = []
    for _ in range(10):
        g = Q_star + rng.uniform(-0.01, 0.01, Q_star.shape)
        (Q_g, _, ok_g), (Q_s, _, ok_s) = (n.solve_interpreted(q0, x_ref, 0.1, g) for n in nlps)
        if ok_g and ok_s:
            np.testing.assert_allclose(Q_s, Q_g, rtol=0, atol=1e-7)
        oks.append((ok_g, ok_s))
    assert min(np.sum(oks, axis=0)) >= 8


def test_unknown_hessian_is_refused():
    """A prediction Hessian other than "graph" or "samples" is refused, naming the value."""
    r = get_robot("planar3r")
    with pytest.raises(ValueError, match="hessian = 'bfgs'"):
        PredictionNlp(r, robot_task(r), PredictionSettings(hessian="bfgs"))


# -- PMCI's index cost -----------------------------------------------------------------------------
def random_configurations(robot, count: int, seed: int) -> np.ndarray:
    """Seeded random configurations inside finite joint limits (else in [-pi, pi]) [rad]."""
    lo = np.where(np.isfinite(robot.limits.lower), robot.limits.lower, -np.pi)
    hi = np.where(np.isfinite(robot.limits.upper), robot.limits.upper, np.pi)
    return np.random.default_rng(seed).uniform(lo, hi, size=(count, robot.nq))


@functools.cache
def ki_values(name: str):
    """KI of index_cost (CasADi) at 8 random configurations, with Pinocchio's J and M there."""
    r = get_robot(name)
    q = ca.SX.sym("q", r.nq)
    ki = ca.Function("ki", [q], [index_cost(r, robot_task(r), q, *KI_COEFFICIENTS)])
    Qs = random_configurations(r, 8, seed=5)
    J = np.array([ee_jacobian(r, qi) for qi in Qs])
    M = np.array([r.mass_matrix(qi) for qi in Qs])
    return np.array([float(ki(qi)) for qi in Qs]), J, M


@pytest.mark.parametrize("name", ["planar3r", "panda"])
def test_ki_matches_numpy_svd(name):
    """KI = a w_d + b k equals a prod(svd(M J+)) + b sigma_max / sigma_min of J from numpy's
    SVD, with J+ = V S^-1 U^T (1e-9 relative)."""
    values, J, M = ki_values(name)
    a, b = KI_COEFFICIENTS
    expected = []
    for Ji, Mi in zip(J, M):
        U, sigma, Vt = np.linalg.svd(Ji, full_matrices=False)
        Jp = Vt.T @ np.diag(1 / sigma) @ U.T
        wd = np.prod(np.linalg.svd(Mi @ Jp, compute_uv=False))
        expected.append(a * wd + b * sigma[0] / sigma[-1])
    np.testing.assert_allclose(values, expected, rtol=1e-9)


@pytest.mark.parametrize("name", ["planar3r", "panda"])
def test_ki_matches_local_indices(name):
    """KI equals a * dynamic_manipulability + b * condition_number of ikopt.local.indices at the
    same configurations (1e-9 relative)."""
    values, J, M = ki_values(name)
    a, b = KI_COEFFICIENTS
    idx = kinematic_indices(J, M)
    expected = a * idx["dynamic_manipulability"] + b * idx["condition_number"]
    np.testing.assert_allclose(values, expected, rtol=1e-9)


# -- through the planner ---------------------------------------------------------------------------
def run_cli(tmp_path: Path, problem_path: Path, method: str) -> tuple[dict, dict]:
    """``ikopt run`` of a temporary local-planner config; result.json and trajectory.npz."""
    cfg = tmp_path / f"{method}.yaml"
    cfg.write_text(yaml.safe_dump({"problem": str(problem_path),
                                   "planner": {"kind": "local", "method": method}}),
                   encoding="utf-8")  # fmt: skip
    out = tmp_path / f"out_{method}"
    assert main(["run", str(cfg), "--out", str(out), "--no-figures"]) == 0
    doc = json.loads((out / "result.json").read_text(encoding="utf-8"))
    return doc, dict(np.load(out / "trajectory.npz"))


def check_run(doc: dict, traj: dict, problem_path: Path, method: str) -> None:
    """Succeeded, not singular, prediction updates made, and tracking within 1e-3 m by Pinocchio's
    fk against the task's reference."""
    p = load_problem(problem_path)
    assert doc["status"] == "success", doc["message"]
    assert doc["planner"] == f"local:{method}" and doc["details"]["singular"] is False
    assert doc["details"]["prediction_updates"]["count"] >= 19
    assert np.isclose(traj["t"][-1], p.task.duration, rtol=0, atol=1e-12)
    x = np.array([ee_position(p.robot, q) for q in traj["q"]])
    err = np.linalg.norm(x - p.task.reference(traj["t"]).value, axis=1)
    assert err.max() < 1e-3, f"tracking error {err.max():.3g} m"


@pytest.mark.parametrize("method", ["pmke", "pmci"])
def test_planar3r_run_tracks_without_singularity(tmp_path, method):
    """``ikopt run`` with PMKE/PMCI (Table 6-2 settings) on the 0.40 m line of configuration 4
    succeeds, not singular, tracking within 1e-3 m."""
    doc, traj = run_cli(tmp_path, LINE_040, method)
    check_run(doc, traj, LINE_040, method)


def test_panda_pmke_run_tracks_without_singularity(tmp_path):
    """``ikopt run`` with PMKE on the panda's 0.3 m line succeeds, not singular, tracking within
    1e-3 m."""
    path = panda_problem(tmp_path)
    doc, traj = run_cli(tmp_path, path, "pmke")
    check_run(doc, traj, path, "pmke")


def test_panda_pmci_run_tracks_without_singularity(tmp_path):
    """``ikopt run`` with PMCI on the panda's 0.3 m line succeeds, not singular, tracking within
    1e-3 m (the prediction keeps the URDF's joint position and speed limits: without them its
    non-convex index cost sent a prediction ~9 rad away and the power above 100 W)."""
    path = panda_problem(tmp_path)
    doc, traj = run_cli(tmp_path, path, "pmci")
    check_run(doc, traj, path, "pmci")


def test_pmke_lowers_kinetic_energy_integral_against_lsv():
    """On the planar3r 0.70 m line (configuration 4, direction 7/8 pi, open loop), PMKE's
    kinetic-energy integral, recomputed with Pinocchio from the trajectory, is below LSV's and
    neither run is singular (the thesis's claim, §6.3.3)."""
    p = load_problem(LINE_070)
    integral = {}
    for method in ("lsv", "pmke"):
        res = make_planner("local", LocalSettings(method=MethodKind(method))).solve(p)
        assert not res.details["singular"], res.message
        tr = res.trajectory
        E = np.array([p.robot.kinetic_energy(q, qd) for q, qd in zip(tr.q, tr.qd)])
        integral[method] = float(DT * E.sum())
        assert abs(integral[method] - res.evaluation.kinetic_energy_integral) <= 1e-9
    assert integral["pmke"] < integral["lsv"], integral


@pytest.mark.parametrize("cost, spread", [("kinetic", 0.3), ("indices", 0.05)])
def test_panda_prediction_keeps_joint_limits(cost, spread):
    """On the panda every successful prediction keeps the URDF position limits and its
    finite-difference velocities the speed limits (1e-8), from random guesses around the
    state (``spread`` [rad])."""
    r = get_robot("panda")
    s = PredictionSettings(horizon=2, cost=cost)
    nlp = PredictionNlp(r, robot_task(r), s)
    q0 = np.array([-0.3, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    x_ref = np.stack([ee_position(r, q0) + np.array([0.0, 0.01 * k, 0.0]) for k in (1, 2)])
    rng = np.random.default_rng(5)
    solved = 0
    for _ in range(10):
        guess = q0 + rng.uniform(-spread, spread, (s.horizon, r.nv))
        Q, _, ok = nlp.solve(q0, x_ref, s.step, guess)
        if not ok:
            continue
        solved += 1
        assert np.all(r.limits.lower - 1e-8 <= Q) and np.all(r.limits.upper + 1e-8 >= Q)
        qd = np.diff(np.vstack([q0, Q]), axis=0) / s.step
        assert np.all(np.abs(qd) <= r.limits.velocity + 1e-8)
    assert solved > 0
