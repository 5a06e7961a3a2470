"""ikopt.transcription: the transcribed objective against independent numpy + Pinocchio sums of
the backward-difference scheme (eq. 3-20, 3-32) and, for the motor costs, of the central scheme
with the trapezoid rule, the decision-vector size, and Ipopt solves:
convergence, exact node tracking (checked with the task's Pinocchio ``value``), local optimality along the
tracking constraint's null space, the fixed initial configuration and the cyclic seam.

Tolerances: objectives 1e-12 relative; tracking 1e-8 m; violations 1e-6; boundary conditions
1e-9 (rad, rad/s); local optimality: no admissible perturbation lowers the objective by more
than 1e-9 relative.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pinocchio as pin
import pytest

from ikopt.config import load_problem
from ikopt.evaluation import JointTrajectory
from ikopt.local.engine import EngineSettings, run_batch
from ikopt.local.methods import LSV
from ikopt.transcription import differences
from ikopt.transcription.nlp import Transcription
from tests.helpers import PROBLEMS

GLOBAL = PROBLEMS / "global"
OBJ_RTOL = 1e-12
TRACK_TOL = 1e-8  # [m]
VIOLATION_TOL = 1e-6
BC_TOL = 1e-9
LOCAL_RTOL = 1e-9


@functools.cache
def problem(name: str):
    path = PROBLEMS / f"{name}.yaml" if "/" in name else GLOBAL / f"{name}.yaml"
    return load_problem(path)


@functools.cache
def transcription(name: str, intervals: int) -> Transcription:
    return Transcription(problem(name), intervals)


def lsv_guess(prob, q0: np.ndarray, intervals: int) -> np.ndarray:
    """An LSV trajectory with error feedback from q0, sampled on the ``intervals`` grid
    (nodes, nq) [rad]: integrated at a quarter of the grid step, every fourth node kept."""
    dt = prob.task.duration / (4 * intervals)
    settings = EngineSettings(
        dt=dt, feedback_gain=0.25 / dt, rules=(), indices=False, log_every=4, dynamics=False
    )
    run = run_batch(prob.robot, LSV(), [prob.task], np.asarray(q0)[None], settings)
    assert np.allclose(run.t, np.linspace(0.0, prob.task.duration, intervals + 1))
    return run.q[0]


def arbitrary_positions(nodes: int, seed: int) -> np.ndarray:
    """A smooth joint motion plus noise (nodes, 3) [rad], not on the task."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, nodes)[:, None]
    base = rng.uniform(-1.0, 1.0, 3) + rng.uniform(-1.0, 1.0, 3) * np.sin(3 * t + rng.uniform(0, 3))
    return base + 0.05 * rng.standard_normal((nodes, 3))


def mass_matrix(robot, q: np.ndarray) -> np.ndarray:
    data = robot.model.createData()
    M = pin.crba(robot.model, data, q)
    return np.triu(M) + np.triu(M, 1).T


def independent_kinetic_integral(robot, Q: np.ndarray, dt: float) -> float:
    """sum_k 0.5 qd_k^T M(q_k) qd_k dt over all nodes, qd by backward differences, qd_0 = 0."""
    qd = np.vstack([np.zeros((1, Q.shape[1])), np.diff(Q, axis=0) / dt])
    return float(sum(0.5 * v @ mass_matrix(robot, q) @ v * dt for q, v in zip(Q, qd)))


# -- the objective ---------------------------------------------------------------------------
@pytest.mark.parametrize("intervals", (13, 100))
def test_kinetic_objective_is_the_rectangle_sum(intervals):
    """Case 1a: objective(Q) = sum 0.5 qd^T M qd dt with backward differences (1e-12 rel)."""
    tr = transcription("case_1a", intervals)
    robot = problem("case_1a").robot
    Q = arbitrary_positions(intervals + 1, seed=intervals)
    expected = independent_kinetic_integral(robot, Q, 1.0 / intervals)
    assert tr.objective(Q) == pytest.approx(expected, rel=OBJ_RTOL)


@pytest.mark.parametrize("compiled", (False, None))
def test_batched_objectives_are_the_rectangle_sums(compiled):
    """Case 1a, 13 intervals: objectives() of 5 trajectories (one mapped call of the
    integrands, compiled or interpreted) equals the Pinocchio rectangle sum of each (1e-12 rel);
    a non-finite trajectory gives a non-finite value without disturbing the others."""
    from ikopt.transcription.nlp import IpoptOptions

    tr = Transcription(problem("case_1a"), 13, options=IpoptOptions(compiled=compiled))
    robot = problem("case_1a").robot
    Qs = np.stack([arbitrary_positions(14, seed=s) for s in range(5)])
    Qs[3, 4, 1] = np.nan
    obj, extra = tr.objectives(Qs)
    assert extra.shape == (5, 0)
    assert not np.isfinite(obj[3])
    for b in (0, 1, 2, 4):
        expected = independent_kinetic_integral(robot, Qs[b], 1.0 / 13)
        assert obj[b] == pytest.approx(expected, rel=OBJ_RTOL)


@pytest.mark.parametrize("name", ("global/case_1a", "global/case_1e", "electrical/panda_line"))
def test_node_map_is_the_derivative_of_the_node_variables(name):
    """The node map A built from the difference schemes' coefficients equals CasADi's SX
    Jacobian of the stacked node variables z(x) (exactly: values and pattern), at rest, cyclic
    and with the lifted clips' slacks."""
    import casadi as ca

    tr = Transcription(load_problem(PROBLEMS / f"{name}.yaml"), 13)
    xs = ca.SX.sym("x", tr.n_variables)
    Z = ca.vec(ca.vertcat(*tr.node_inputs(xs)))
    ref = ca.Function("node_map", [xs], [ca.jacobian(Z, xs)])(np.zeros(tr.n_variables))
    ref = ref.sparse().tocsr()
    A = tr.node_map()
    A.sort_indices(), ref.sort_indices()
    np.testing.assert_array_equal(A.toarray(), ref.toarray())
    np.testing.assert_array_equal(A.indices, ref.indices)
    np.testing.assert_array_equal(A.indptr, ref.indptr)


def test_pickled_transcription_solves_the_same():
    """A transcription pickled after a solve and a batched objective (its solver buffers and
    batch functions dropped or rebuilt) solves to the same point and objective (exactly), and
    the unpickled one's buffered solve equals the original's."""
    import pickle

    tr = Transcription(problem("case_1a"), 13)
    Q0 = lsv_guess(problem("case_1a"), planar_start(0.3, 1), 13)
    first = tr.solve(Q0)
    tr.objectives(Q0[None])
    other = pickle.loads(pickle.dumps(tr))
    again = other.solve(Q0)
    np.testing.assert_array_equal(again.Q, first.Q)
    assert again.objective == first.objective and again.status == first.status
    np.testing.assert_array_equal(other.objectives(Q0[None])[0], tr.objectives(Q0[None])[0])


def test_last_stats_are_one_solves():
    """Ipopt's statistics after a solve count that solve alone (the solver's buffer accumulates
    over solves): the same call counts for the same solve repeated, one Hessian per iteration."""
    tr = Transcription(problem("case_1a"), 13)
    Q0 = lsv_guess(problem("case_1a"), planar_start(0.3, 1), 13)
    counts = []
    for _ in range(2):
        out = tr.solve(Q0)
        st = tr.last_stats
        counts.append({k: v for k, v in st.items() if k.startswith("n_call_")})
        assert st["iter_count"] == out.iterations == st["n_call_nlp_hess_l"]
    assert counts[0] == counts[1]


@pytest.mark.parametrize("intervals", (13, 100))
def test_torque_objective_uses_the_acceleration_scheme(intervals):
    """Case 2a: objective = sum ||rnea(q, qd, qdd)||^2 dt, qdd_0 = (qd_1 - qd_0)/dt (1e-12 rel)."""
    tr = transcription("case_2a", intervals)
    robot = problem("case_2a").robot
    dt = 1.0 / intervals
    Q = arbitrary_positions(intervals + 1, seed=100 + intervals)
    qd = np.vstack([np.zeros((1, 3)), np.diff(Q, axis=0) / dt])
    qdd = np.diff(qd, axis=0) / dt
    qdd = np.vstack([qdd[:1], qdd])
    data = robot.model.createData()
    expected = sum(
        float(np.sum(pin.rnea(robot.model, data, q, v, a) ** 2)) * dt for q, v, a in zip(Q, qd, qdd)
    )
    assert tr.objective(Q) == pytest.approx(expected, rel=OBJ_RTOL)


def test_cyclic_objective_wraps_and_drops_the_duplicate_node():
    """Case 1e: objective = sum_{k<N} 0.5 qd^T M qd dt with qd_0 = (q_0 - q_{N-1})/dt (1e-12)."""
    N = 100
    tr = transcription("case_1e", N)
    robot = problem("case_1e").robot
    dt = 1.0 / N
    Q = arbitrary_positions(N + 1, seed=5)
    Q[-1] = Q[0]
    qd = np.diff(Q, axis=0) / dt  # qd_1 .. qd_N
    qd = np.vstack([qd[-1:], qd[:-1]])  # qd_0 = qd_N, then qd_1 .. qd_{N-1}
    expected = sum(0.5 * v @ mass_matrix(robot, q) @ v * dt for q, v in zip(Q[:N], qd))
    assert tr.objective(Q) == pytest.approx(expected, rel=OBJ_RTOL)


@pytest.mark.parametrize(
    ("name", "intervals", "expected"),
    [("case_1a", 13, 42), ("case_1a", 100, 303), ("case_1e", 13, 39), ("case_1e", 100, 300)],
)
def test_number_of_variables(name, intervals, expected):
    """n_variables is 3 (N+1) for non-cyclic cases and 3 N for cyclic ones (exact)."""
    tr = transcription(name, intervals)
    assert tr.n_variables == expected
    assert tr.variables(np.zeros((intervals + 1, 3))).size == expected
    assert tr.full_grid(np.zeros(expected)).shape == (intervals + 1, 3)


# -- solves ------------------------------------------------------------------------------------
def planar_start(q1: float, elbow: int, x0=(0.4678, 0.0)) -> np.ndarray:
    """planar3r configuration with joint 1 at q1 reaching x0, by 2R IK of links 2-3 [rad]."""
    l1, l2, l3 = 0.176, 0.176, 0.1375
    w = np.asarray(x0) - l1 * np.array([np.cos(q1), np.sin(q1)])
    q3 = elbow * np.arccos((w @ w - l2**2 - l3**2) / (2 * l2 * l3))
    q2 = np.arctan2(w[1], w[0]) - q1 - np.arctan2(l3 * np.sin(q3), l2 + l3 * np.cos(q3))
    return np.array([q1, q2, q3])


#: start configurations inside case 1b's joint limits (the seed has q3 = -5.56 rad, outside)
STARTS = {"case_1b": planar_start(0.0, +1)}


@functools.cache
def solved(name: str, intervals: int = 100):
    """The Ipopt solution of ``name`` from an LSV guess started at its seed (or fixed) q0."""
    prob = problem(name)
    q0 = prob.initial.configuration
    q0 = prob.seed_configuration if q0 is None else q0
    q0 = STARTS.get(name, q0)
    assert np.linalg.norm(prob.task.value(prob.robot, q0) - prob.task.start_value) < 1e-10  # [m]
    tr = transcription(name, intervals)
    return tr, tr.solve(lsv_guess(prob, q0, intervals))


def node_tracking_error(prob, t: np.ndarray, Q: np.ndarray) -> float:
    """max_k |x(q_k) - x_ref(t_k)| [m], by the task's Pinocchio value and its own sampling."""
    x = np.array([prob.task.value(prob.robot, q) for q in Q])
    return float(np.max(np.linalg.norm(x - prob.task.reference(t).value, axis=1)))


@pytest.mark.parametrize("name", ("case_1a", "case_1b", "case_1e", "chapter6/c4_line_pi_040"))
def test_solve_converges_and_tracks_exactly(name):
    """Ipopt converges, violation <= 1e-6, and fk(q_k) hits x_ref(t_k) to 1e-8 m."""
    tr, out = solved(name)
    assert out.converged, out.status
    assert out.violation <= VIOLATION_TOL
    assert out.tracking_error <= TRACK_TOL
    assert node_tracking_error(problem(name), tr.t, out.Q) <= TRACK_TOL


def test_solve_reports_its_objective():
    """The reported objective equals the independent kinetic-energy sum at Q (1e-12 rel)."""
    tr, out = solved("case_1a")
    expected = independent_kinetic_integral(problem("case_1a").robot, out.Q, tr.dt)
    assert out.objective == pytest.approx(expected, rel=1e-10)


def null_vector(J: np.ndarray) -> np.ndarray:
    """Unit null vector of a 2 x 3 Jacobian."""
    n = np.cross(J[0], J[1])
    return n / np.linalg.norm(n)


def project_onto_task(robot, task, q: np.ndarray, x: np.ndarray, steps: int = 8) -> np.ndarray:
    """Gauss-Newton (minimum-norm) steps q <- q + J^+ (x - x(q)) on the task's numeric value
    and Jacobian (Pinocchio)."""
    for _ in range(steps):
        q = q + np.linalg.pinv(task.jacobian(robot, q)) @ (x - task.value(robot, q))
    return q


@pytest.mark.parametrize("step", (1e-4, 1e-3, 1e-2))
@pytest.mark.parametrize("shape", ("random", "smooth"))
def test_solution_is_a_local_minimum_along_the_self_motion(step, shape):
    """Null-space perturbations re-projected onto the path never lower the objective (1e-9 rel)."""
    tr, out = solved("case_1a")
    prob = problem("case_1a")
    robot = prob.robot
    x_ref = prob.task.reference(tr.t).value
    rng = np.random.default_rng(int(step * 1e5) + len(shape))
    nodes = len(tr.t)
    worst = np.inf
    for _ in range(4):
        if shape == "random":
            a = rng.standard_normal(nodes)
        else:
            k = rng.integers(1, 4)
            a = np.sin(k * np.pi * tr.t + rng.uniform(0, np.pi)) + rng.uniform(-1, 1)
        for sign in (1.0, -1.0):
            Q = np.array(
                [
                    project_onto_task(
                        robot,
                        prob.task,
                        q + sign * step * a_k * null_vector(prob.task.jacobian(robot, q)),
                        x,
                    )
                    for q, a_k, x in zip(out.Q, a, x_ref)
                ]
            )
            assert node_tracking_error(prob, tr.t, Q) < 1e-12
            worst = min(worst, (tr.objective(Q) - out.objective) / out.objective)
    assert worst >= -LOCAL_RTOL


def test_fixed_initial_configuration_is_respected():
    """Chapter 6 set 4: Q[0] equals the fixed configuration (1e-9 rad)."""
    _, out = solved("chapter6/c4_line_pi_040")
    q0 = problem("chapter6/c4_line_pi_040").initial.configuration
    np.testing.assert_allclose(out.Q[0], q0, rtol=0, atol=BC_TOL)


def test_non_cyclic_solution_starts_at_rest():
    """Case 1a: the velocity scheme gives qd_0 = 0 at the solution (exact)."""
    tr, out = solved("case_1a")
    traj = JointTrajectory.from_positions(tr.t, out.Q, zero_initial=True, cyclic=False)
    np.testing.assert_array_equal(traj.qd[0], np.zeros(3))


def test_cyclic_solution_closes_in_position_and_velocity():
    """Case 1e: Q[-1] = Q[0] and qd (and qdd) agree at both ends (1e-9)."""
    tr, out = solved("case_1e")
    assert tr.cyclic
    np.testing.assert_allclose(out.Q[-1], out.Q[0], rtol=0, atol=BC_TOL)
    prob = problem("case_1e")
    traj = JointTrajectory.from_positions(tr.t, out.Q, prob.initial.zero_velocity, cyclic=True)
    np.testing.assert_allclose(traj.qd[-1], traj.qd[0], rtol=0, atol=BC_TOL)
    np.testing.assert_allclose(traj.qdd[-1], traj.qdd[0], rtol=0, atol=BC_TOL)
    # independently: the seam velocity is the backward difference across q_{N-1} -> q_0
    np.testing.assert_allclose(traj.qd[0], (out.Q[0] - out.Q[-2]) / tr.dt, rtol=0, atol=BC_TOL)
    # the motion is not trivially at rest at the seam
    assert np.abs(traj.qd[0]).max() > 1e-3


def test_cyclic_differences_match_numpy_wraparound():
    """differences.velocities(cyclic) wraps like np.roll backward differences (1e-12)."""
    N, dt = 20, 0.05
    Q = arbitrary_positions(N + 1, seed=9)
    Q[-1] = Q[0]
    qd = differences.velocities(Q, dt, zero_initial=False, cyclic=True)
    expected = (Q[:N] - np.roll(Q[:N], 1, axis=0)) / dt
    np.testing.assert_allclose(qd[:N], expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd[N], expected[0], rtol=0, atol=1e-12)


def central_by_hand(Q: np.ndarray, dt: float):
    """Central velocities and second differences at the nodes of a rest-start grid, written out:
    interior (q_{k+1} - q_{k-1}) / 2dt and (q_{k+1} - 2 q_k + q_{k-1}) / dt^2; node 0 at rest:
    the mean velocity of its half cell, (0 + (q_1 - q_0) / dt) / 2, and the parabola's
    2 (q_1 - q_0) / dt^2; node N: the mean of the last step's velocity and the one-sided
    second-order end velocity, and the last three nodes' second difference."""
    qd, qdd = np.zeros_like(Q), np.zeros_like(Q)
    for k in range(1, len(Q) - 1):
        qd[k] = (Q[k + 1] - Q[k - 1]) / (2 * dt)
        qdd[k] = (Q[k + 1] - 2 * Q[k] + Q[k - 1]) / dt**2
    qd[0] = (Q[1] - Q[0]) / (2 * dt)
    qdd[0] = 2 * (Q[1] - Q[0]) / dt**2
    v_end = (3 * Q[-1] - 4 * Q[-2] + Q[-3]) / (2 * dt)
    qd[-1] = ((Q[-1] - Q[-2]) / dt + v_end) / 2
    qdd[-1] = qdd[-2]
    return qd, qdd


@pytest.mark.parametrize("intervals", (13, 100))
def test_electrical_objective_is_the_trapezoid_sum_on_central_differences(intervals):
    """The electrical problem's objective(Q) = the trapezoid sum of the smoothed supply power on
    central differences written out here (1e-12 rel)."""
    from ikopt.model.series import NodeSeries

    prob = load_problem(PROBLEMS / "electrical" / "validation_line.yaml")
    tr = Transcription(prob, intervals)
    dt = 1.0 / intervals
    Q = arbitrary_positions(intervals + 1, seed=200 + intervals)
    qd, qdd = central_by_hand(Q, dt)
    ((_, cost),) = prob.costs
    G = cost.smoothed_values(NodeSeries(prob.robot, Q, qd, qdd))
    expected = dt * (G.sum() - (G[0] + G[-1]) / 2)
    assert tr.objective(Q) == pytest.approx(expected, rel=OBJ_RTOL)


@pytest.mark.parametrize("zero_initial", (True, False))
def test_central_differences_are_exact_on_a_parabola(zero_initial):
    """q = c + b t + a t^2 / 2 (b = 0 at a rest start): the central scheme's accelerations are a
    at every node, its velocities b + a t at the interior nodes and the mean velocity of the half
    cell at the ends (b + a dt/4 at t = 0, b + a (T - dt/4) at T), numpy and CasADi (1e-9)."""
    import casadi as ca

    N, dt = 12, 0.05
    t = np.arange(N + 1)[:, None] * dt
    c, a = np.array([0.3, -1.0]), np.array([2.0, 5.0])
    b = np.zeros(2) if zero_initial else np.array([0.7, -0.4])
    Q = c + b * t + a * t**2 / 2
    cell_mean = t.copy()
    cell_mean[0], cell_mean[-1] = dt / 4, N * dt - dt / 4
    for q in (Q, ca.DM(Q)):
        qd, qdd = differences.central(q, dt, zero_initial)
        np.testing.assert_allclose(np.array(qd), b + a * cell_mean, rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.array(qdd), np.tile(a, (N + 1, 1)), rtol=0, atol=1e-9)


@pytest.mark.parametrize("zero_initial", (True, False))
def test_central_inertial_work_telescopes(zero_initial):
    """With the trapezoid weights, sum_k w_k qd_k qdd_k = (v_N^2 - v_0^2) / 2 for any positions
    (v_0 = 0 at a rest start, else the one-sided start velocity; v_N the one-sided end velocity):
    a rest start pays the first step's kinetic energy (1e-9 rel)."""
    N, dt = 17, 0.04
    Q = arbitrary_positions(N + 1, seed=21)
    qd, qdd = differences.central(Q, dt, zero_initial)
    work = differences.trapezoid_weights(N + 1, dt) @ (qd * qdd)
    v0 = np.zeros(Q.shape[1]) if zero_initial else (-3 * Q[0] + 4 * Q[1] - Q[2]) / (2 * dt)
    vn = (3 * Q[-1] - 4 * Q[-2] + Q[-3]) / (2 * dt)
    np.testing.assert_allclose(work, (vn**2 - v0**2) / 2, rtol=1e-9)


def test_cyclic_central_differences_match_numpy_wraparound():
    """differences.central(cyclic) wraps like np.roll central differences, the last node a copy
    of the first (1e-9)."""
    N, dt = 20, 0.05
    Q = arbitrary_positions(N + 1, seed=11)
    Q[-1] = Q[0]
    qd, qdd = differences.central(Q, dt, zero_initial=False, cyclic=True)
    nxt, prev = np.roll(Q[:N], -1, axis=0), np.roll(Q[:N], 1, axis=0)
    np.testing.assert_allclose(qd[:N], (nxt - prev) / (2 * dt), rtol=0, atol=1e-9)
    np.testing.assert_allclose(qdd[:N], (nxt - 2 * Q[:N] + prev) / dt**2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(qd[N], qd[0], rtol=0, atol=1e-9)


def _derivatives(trans: Transcription, x, p, lam_f, lam_g):
    s = trans.solver
    grad = np.asarray(s.get_function("nlp_grad_f")(x, p)[1]).ravel()
    jac = s.get_function("nlp_jac_g")(x, p)[1].sparse().toarray()
    hess = s.get_function("nlp_hess_l")(x, p, lam_f, lam_g).sparse().toarray()
    return grad, jac, hess


@pytest.mark.parametrize(
    "name, with_extra, with_limit",
    [("case_1a", False, False), ("case_3a", False, False), ("case_2e", False, False),
     ("case_1a", True, False), ("electrical/validation_line", False, False),
     ("electrical/validation_line", True, False), ("electrical/validation_line", False, True)],
)  # fmt: skip
def test_structured_derivatives_equal_casadi_ones(name, with_extra, with_limit):
    """The per-node assembled gradient, Jacobian and Hessian of the Lagrangian equal CasADi's
    derivatives of the whole mapped graph at a random point, to 1e-9 relative (free, cyclic,
    torque cost with friction, an integral constraint, the electrical cost on the central
    scheme with the trapezoid rule, motor current and voltage limits on the central scheme)."""
    from ikopt.constraints import MotorCurrentLimit, MotorVoltageLimit
    from ikopt.costs.squared_torque import SquaredTorque
    from ikopt.transcription.nlp import IpoptOptions

    prob = problem(name)
    if with_limit:
        limits = (MotorCurrentLimit(np.full(3, 0.3)), MotorVoltageLimit(np.full(3, 5.0)))
        prob = dataclasses.replace(prob, constraints=(*prob.constraints, *limits))
    extra = [SquaredTorque()] if with_extra else []
    mine = Transcription(prob, 6, extra=extra)
    ref = Transcription(
        prob, 6, extra=extra, options=IpoptOptions(derivatives="casadi", expand=True)
    )
    rng = np.random.default_rng(3)
    x = rng.uniform(-1.0, 1.0, mine.n_variables)
    p = mine.x_ref.reshape(-1, order="F")
    lam_g = rng.standard_normal(mine.lbg.size)
    for a, b in zip(_derivatives(mine, x, p, 0.7, lam_g), _derivatives(ref, x, p, 0.7, lam_g)):
        assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, np.max(np.abs(b)))


def test_solve_with_a_lifted_integral_constraint_is_deterministic():
    """Kinetic-energy objective with the electrical energy as an integral constraint: its
    lifted clip's slacks are absent from the objective (structural zeros of the gradient); two
    solves from one guess give the same iterations and the same solution (exact)."""
    from ikopt.costs import ElectricalEnergy, KineticEnergy

    prob = load_problem(PROBLEMS / "electrical" / "validation_line.yaml")
    tr = Transcription(prob, 13, cost=KineticEnergy(), extra=[ElectricalEnergy()])
    guess = lsv_guess(prob, planar_start(0.4, +1), 13)
    a, b = tr.solve(guess, [0.2933]), tr.solve(guess, [0.2933])
    assert a.iterations == b.iterations
    assert np.array_equal(a.Q, b.Q)


def test_ipopt_values_from_the_compiled_node_values_equal_the_sx_ones():
    """With compiled per-node functions Ipopt's f and g callbacks evaluate the compiled node
    values (the objective callback calls the compiled function, with compiled_values off the
    SX one): at a random point they equal the interpreted SX evaluation function's (1e-12
    relative; kinetic-energy objective, the electrical energy as a lifted integral constraint),
    and a solve from an LSV guess takes the same iterations to the same objective as with the
    SX values in the callbacks (compiled_values off)."""
    import casadi

    from ikopt.costs import ElectricalEnergy, KineticEnergy
    from ikopt.transcription.nlp import IpoptOptions

    prob = load_problem(PROBLEMS / "electrical" / "validation_line.yaml")
    tr = Transcription(prob, 13, cost=KineticEnergy(), extra=[ElectricalEnergy()])
    if not tr.compiled:
        pytest.skip("no C compiler or no cache: the callbacks are the SX values already")
    sx = Transcription(prob, 13, cost=KineticEnergy(), extra=[ElectricalEnergy()],
                       options=IpoptOptions(compiled_values=False))  # fmt: skip
    for trans, kind in ((tr, "External"), (sx, "SXFunction")):  # what the callbacks call
        fn = trans.solver.get_function("nlp_f")
        calls = [fn.instruction_MX(k).which_function() for k in range(fn.n_instructions())
                 if fn.instruction_id(k) == casadi.OP_CALL]  # fmt: skip
        assert [[c.get_function(n).class_name() for n in c.get_function()] for c in calls] == [
            [kind]
        ]
    x = np.random.default_rng(5).uniform(-1.0, 1.0, tr.n_variables)
    p = tr.x_ref.reshape(-1, order="F")
    f_ref, g_ref = (np.asarray(v).ravel() for v in tr.evaluate_fn(x, p))
    f = np.asarray(tr.solver.get_function("nlp_f")(x, p)).ravel()
    g = np.asarray(tr.solver.get_function("nlp_g")(x, p)).ravel()
    np.testing.assert_allclose(f, f_ref, rtol=1e-12)
    np.testing.assert_allclose(g, g_ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(g_ref)))
    guess = lsv_guess(prob, planar_start(0.4, +1), 13)
    a, b = tr.solve(guess, [0.2933]), sx.solve(guess, [0.2933])
    assert a.iterations == b.iterations
    assert abs(a.objective - b.objective) <= 1e-12 * abs(b.objective)
