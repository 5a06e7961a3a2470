"""pmke_global (ikopt.local.predictive_variants, issue 18) against independent sources: its
prediction NLP against the same NLP written from scratch (planar 3R kinematics and kinetic
energy by hand, casadi.Opti + Ipopt), checked itself against Pinocchio; its runs on planar3r and
on the Panda's pose task tracked within 1e-3 m / rad by Pinocchio; its settings' validation
(Python and YAML)."""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from ikopt.cli import main
from ikopt.config.loader import load_problem
from ikopt.local.predictive_variants import GlobalPredictiveSecondary, GlobalStartSettings
from ikopt.planners import make_planner
from ikopt.planners.local import LocalSettings, MethodKind
from ikopt.settings import SettingsError

from .helpers import PROBLEMS, node_errors

LINE = PROBLEMS / "chapter6" / "c4_line_7_8pi_070.yaml"  # its optimum is in another class
PANDA_LINE = PROBLEMS / "spatial" / "panda_pose_line_fixed.yaml"
DT = 0.001  # [s]


# -- the prediction NLP written from scratch -------------------------------------------------------
def planar_links(robot):
    """(joint offsets [m], link masses [kg], centre-of-mass levers [m], inertias about the
    centre of mass [kg m^2], tool offset [m]) of a planar 3R arm whose links lie along x, read
    from the Pinocchio model."""
    m = robot.model
    offsets = [float(m.jointPlacements[i].translation[0]) for i in range(1, m.njoints)]
    masses = [float(m.inertias[i].mass) for i in range(1, m.njoints)]
    levers = [float(m.inertias[i].lever[0]) for i in range(1, m.njoints)]
    inertias = [float(m.inertias[i].inertia[2, 2]) for i in range(1, m.njoints)]
    tool = float(m.frames[robot.ee_id].placement.translation[0])
    return offsets, masses, levers, inertias, tool


def planar_model(robot):
    """The end-effector position (2) and the kinetic energy 1/2 sum m |v_c|^2 + I w^2 [J] of
    the planar 3R arm, by hand in CasADi: absolute angles phi_i = q_1 + ... + q_i."""
    offsets, masses, levers, inertias, tool = planar_links(robot)
    q, qd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3)
    phi = ca.cumsum(q)
    u = [ca.vertcat(ca.cos(phi[i]), ca.sin(phi[i])) for i in range(3)]
    origin, ke = ca.SX.zeros(2), 0
    for i in range(3):
        origin = origin + (offsets[i] * u[i - 1] if i else 0)
        com = origin + levers[i] * u[i]
        v = ca.jacobian(com, q) @ qd
        ke += 0.5 * masses[i] * ca.dot(v, v) + 0.5 * inertias[i] * ca.sum1(qd[: i + 1]) ** 2
    ee = origin + tool * u[2]
    return ca.Function("ee", [q], [ee]), ca.Function("ke", [q, qd], [ke])


def scratch_objective(robot, weight: float, h: int):
    """Eq. 6-1 from scratch as a CasADi function f(Q (3 h), q0, x_ref (2, h), dT) [J s]:
    sum_i [weight |fk(q_i) - x_i|^2 + KE(q_i, (q_i - q_{i-1}) / dT)] dT."""
    ee, ke = planar_model(robot)
    Q, q0, X, dT = ca.SX.sym("Q", 3 * h), ca.SX.sym("q0", 3), ca.SX.sym("X", 2, h), ca.SX.sym("dT")
    total, prev = 0, q0
    for i in range(h):
        qi = Q[3 * i : 3 * i + 3]
        e = ee(qi) - X[:, i]
        total += (weight * ca.dot(e, e) + ke(qi, (qi - prev) / dT)) * dT
        prev = qi
    return ca.Function("scratch", [Q, q0, X, dT], [total])


def scratch_solve(robot, weight, q0, x_ref, dT, guess):
    """The prediction NLP (soft tracking, no joint limits: planar3r has none) by casadi.Opti and
    Ipopt from ``guess`` (h, 3): the minimiser (h, 3) [rad] and its objective [J s]."""
    f = scratch_objective(robot, weight, len(x_ref))
    opti = ca.Opti()
    Q = opti.variable(guess.size)
    opti.minimize(f(Q, q0, x_ref.T, dT))
    opti.set_initial(Q, guess.reshape(-1))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-12})
    sol = opti.solve()
    return np.asarray(sol.value(Q)).reshape(guess.shape), float(sol.value(opti.f))


@functools.cache
def first_prediction_case():
    """pmke_global's first prediction (its defaults: h = 20 over the whole 1 s path) on the
    0.70 m line of configuration 4: the secondary, q0, the references, dT and the prediction."""
    p = load_problem(LINE)
    s = LocalSettings(method=MethodKind.PMKE_GLOBAL)
    sec = GlobalPredictiveSecondary(p.robot, [p.task], s.prediction(), DT, s.global_start())
    h = sec.s.horizon
    dT = p.task.duration / h
    q0 = p.initial.configuration
    x_ref = p.task.reference(dT * np.arange(1, h + 1)).value
    return p, sec, q0, x_ref, dT, sec.first_prediction(0, q0, x_ref, dT)


def test_scratch_model_matches_pinocchio():
    """The from-scratch planar model equals Pinocchio's forward kinematics and kinetic energy
    at seeded random states (1e-12 m, 1e-12 J)."""
    p = load_problem(LINE)
    r = p.robot
    ee, ke = planar_model(r)
    data = r.model.createData()
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qd = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3)
        x = r.frame_placement(q).translation[:2]
        np.testing.assert_allclose(np.asarray(ee(q)).ravel(), x, rtol=0, atol=1e-12)
        energy = pin.computeKineticEnergy(r.model, data, q, qd)
        assert float(ke(q, qd)) == pytest.approx(energy, rel=0, abs=1e-12)


def test_first_prediction_equals_independent_multistart():
    """The multi-start first prediction equals the from-scratch NLP solved by Opti/Ipopt from
    the same candidate guesses, scored by the from-scratch objective, the best ``solves`` of
    them, the lowest objective kept: 1e-6 rad, objective 1e-9 relative."""
    p, sec, q0, x_ref, dT, Q = first_prediction_case()
    f = scratch_objective(p.robot, sec.s.tracking_weight, len(x_ref))
    guesses = sec.guesses(0, q0, x_ref, dT)
    finite = np.all(np.isfinite(guesses), axis=(1, 2))
    scores = np.full(len(guesses), np.inf)
    G = guesses[finite]
    scores[finite] = np.asarray(f.map(len(G))(G.reshape(len(G), -1).T, q0, x_ref.T, dT)).ravel()
    best = min((scratch_solve(p.robot, sec.s.tracking_weight, q0, x_ref, dT, guesses[i])
                for i in np.argsort(scores)[: sec.start.solves]), key=lambda r: r[1])  # fmt: skip
    np.testing.assert_allclose(Q, best[0], rtol=0, atol=1e-6)
    assert float(f(Q.reshape(-1), q0, x_ref.T, dT)) == pytest.approx(best[1], rel=1e-9)


def test_update_equals_independent_solve():
    """An update's SQP (the shrinking window at t = 0.05 s, warm-started from the first
    prediction's spline, as the secondary does) equals the from-scratch NLP solved by
    Opti/Ipopt from the same warm start: 1e-6 rad."""
    p, sec, q0, _, dT, Q = first_prediction_case()
    h, t = sec.s.horizon, 0.05
    coef = sec.spline.coefficients(q0, 0 * q0, 0 * q0, Q, dT)
    dT2 = (p.task.duration - t) / h
    times = t + dT2 * np.arange(1, h + 1)
    x2 = p.task.reference(times).value
    q1 = sec.spline.basis_at([t / dT])[0] @ coef  # the arm on the plan at t
    guess = sec.onto_path(q1, sec.spline.basis_at(times / dT) @ coef, x2)
    Q2, _, ok = sec.nlp.solve(q1, x2, dT2, guess)
    assert ok
    ref, _ = scratch_solve(p.robot, sec.s.tracking_weight, q1, x2, dT2, guess)
    np.testing.assert_allclose(Q2, ref, rtol=0, atol=1e-6)


def test_first_prediction_beats_pmke_first_guess():
    """On this line the multi-start reaches an objective (the from-scratch one) more than 10 %
    below the minimum from PMKE's own first guess alone (a pseudoinverse rollout; the
    from-scratch NLP by Opti): the optimum is in another homotopy class."""
    p, sec, q0, x_ref, dT, Q = first_prediction_case()
    own = sec.guesses(0, q0, x_ref, dT)[0]
    _, f_own = scratch_solve(p.robot, sec.s.tracking_weight, q0, x_ref, dT, own)
    f = scratch_objective(p.robot, sec.s.tracking_weight, len(x_ref))
    assert float(f(Q.reshape(-1), q0, x_ref.T, dT)) < 0.9 * f_own


# -- runs ---------------------------------------------------------------------------------------------
def test_planar3r_run_tracks_without_singularity():
    """pmke_global on the planar3r 0.70 m line (configuration 4, open loop) succeeds, is not
    singular, and tracks within 1e-3 m by Pinocchio's forward kinematics."""
    p = load_problem(LINE)
    res = make_planner("local", LocalSettings(method=MethodKind.PMKE_GLOBAL)).solve(p)
    assert res.status.value == "success" and not res.details["singular"], res.message
    traj = res.trajectory
    x = np.array([p.robot.frame_placement(q).translation[:2] for q in traj.q])  # Pinocchio fk
    error = np.linalg.norm(x - p.task.reference(traj.t).value, axis=1).max()
    assert error <= 1e-3, error


def test_panda_pose_run_tracks_without_singularity():
    """pmke_global on the Panda's 0.3 m pose line from its fixed start (feedback 50 1/s as the
    spatial campaign) succeeds, is not singular, and tracks within 1e-3 m and 1e-3 rad by
    Pinocchio (position and log3 of the orientation error)."""
    p = load_problem(PANDA_LINE)
    s = LocalSettings(method=MethodKind.PMKE_GLOBAL, feedback_gain=50.0, start_candidates=64)
    res = make_planner("local", s).solve(p)
    assert res.status.value == "success" and not res.details["singular"], res.message
    position, angle = node_errors(p, res.trajectory)
    assert position <= 1e-3 and angle <= 1e-3, (position, angle)


# -- settings -----------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"method": "pmke", "start_candidates": 64}, "start_candidates"),
        ({"method": "lsv", "start_solves": 2}, "start_solves"),
        ({"method": "pmci", "warm_start_projection": 1}, "warm_start_projection"),
        ({"method": "lmke", "prediction_iterations": 3}, "prediction_iterations"),
        ({"method": "pmke_global", "start_candidates": 0}, "start_candidates"),
        ({"method": "pmke_global", "warm_start_projection": -1}, "warm_start_projection"),
        ({"method": "pmke_global", "min_prediction_step": 0.0}, "min_prediction_step"),
    ],
)
def test_bad_settings_name_the_key(changes, key):
    """A pmke_global setting on another method, or out of range, is refused naming the key."""
    with pytest.raises(SettingsError) as err:
        LocalSettings(**changes)
    assert err.value.key == key


def test_start_settings_refuse_nonpositive_counts():
    """GlobalStartSettings refuses zero candidates and zero solves (Python API)."""
    for key in ("candidates", "solves", "substeps"):
        with pytest.raises(SettingsError) as err:
            GlobalStartSettings(**{key: 0})
        assert err.value.key == key


def test_defaults_are_the_chosen_variant():
    """LocalSettings(method=pmke_global) gives the ablation's choice: h = 20 over the whole
    remaining path, soft tracking, 0.005 s smallest step, no warm-start projection, 1024
    candidates and 8 solves, the per-sample Hessian; plain PMKE keeps Table 6-2's h = 2,
    dT = 0.1 s and CasADi's Hessian of the whole NLP."""
    s = LocalSettings(method=MethodKind.PMKE_GLOBAL)
    pred, start = s.prediction(), s.global_start()
    assert (pred.horizon, pred.step, pred.hard_tracking, pred.min_step) == (20, np.inf, False,
                                                                            0.005)  # fmt: skip
    assert (start.projection, start.candidates, start.solves) == (0, 1024, 8)
    plain = LocalSettings(method=MethodKind.PMKE).prediction()
    assert (plain.horizon, plain.step, plain.min_step, plain.max_iter) == (2, 0.1, 0.002, 20)
    assert (pred.hessian, plain.hessian) == ("samples", "graph")
    assert LocalSettings(method=MethodKind.PMKE).global_start() is None


def test_yaml_refuses_pmke_global_key_on_pmke(tmp_path, capsys):
    """``ikopt run`` with start_candidates on pmke exits 2 with one line naming the file, the
    key and the value."""
    cfg = tmp_path / "run.yaml"
    cfg.write_text(f"problem: {LINE}\nplanner:\n  kind: local\n  method: pmke\n"
                   "  start_candidates: 64\n", encoding="utf-8")  # fmt: skip
    assert main(["run", str(cfg), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(cfg) in err and "start_candidates = 64" in err, err
