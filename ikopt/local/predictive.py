"""Predictive local minimisation (thesis §6.2, appendix A.3): PMKE and PMCI.

Every update interval I, a small NLP predicts h future configurations q_1..q_h at
t0 + dT, ..., t0 + h dT (eq. 6-1):

    min  sum_i [ e_i^T Q e_i + G_i ] dT,   e_i = fk(q_i) - x_ref(t_i),  qd_i = (q_i - q_{i-1}) / dT

with q_0 the current configuration, G_i = 1/2 qd_i^T M(q_i) qd_i for PMKE (eq. 6-3) and
G_i = a w_d(q_i) + b k(q_i) for PMCI (eq. 5-15, configuration only); ``hard_tracking`` makes
e_i = 0 a constraint instead. The NLP is built once per robot as a parametric CasADi problem
(current configuration, references and dT are parameters) with exact derivatives and solved by
``sqpmethod`` with the ``qrqp`` QP solver, warm-started from the previous update; for PMKE the
solve and its checks run as one compiled function when a C compiler is found
(:mod:`ikopt.local.prediction_solver`: the same predictions as the interpreted solver).
``pmke_global`` (``hessian = "samples"``) gives the SQP the same exact Hessian and Jacobian
assembled from one mapped per-sample function instead of CasADi's derivatives of the whole
NLP: the Panda's update at h = 20 1.9x faster compiled (BENCHMARKS.md), the same predictions to
round-off (not to the bit).

A cubic spline (order 4, MATLAB's spapi with repeated sites, step 6) then runs from the current
q, qd, qdd through the predicted configurations, with zero velocity and acceleration at the
last; between updates its value q_pred(t) gives LSV's null-space task
qd_secondary = (q_pred(t_i) - q_{i-1}) / dt (eq. 6-2, into eq. 3-12).

Near the end the window shrinks: the last samples are placed at t0 + i dT' with
dT' = (T - t0) / h, so the prediction ends at T (the default). ``freeze`` keeps the thesis's
steps 9-10 instead: no update once the remaining time is below h dT, the last spline is used
(a task shorter than h dT still gets its first prediction, shrunk to end at T).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.local.prediction_solver import CompiledSolve
from ikopt.model.robot import Robot
from ikopt.task.base import Task, common_task
from ikopt.task.projection import gauss_newton

#: Eq. 5-15's coefficients (dynamic manipulability, condition number).
KI_COEFFICIENTS = (31.0116, 0.1234)


def _bspline():
    """scipy's BSpline, imported on use (start-up stays short)."""
    from scipy.interpolate import BSpline

    return BSpline


@dataclass(frozen=True)
class PredictionSettings:
    """horizon h; step dT [s]; update interval I [s]; tracking weight Q [J/m^2] (penalty form);
    hard_tracking: tracking as a constraint; freeze: the thesis's end behaviour; cost: "kinetic"
    (PMKE) or "indices" (PMCI, with ``ki`` = (a, b)); max_iter of the SQP per update; hessian:
    how the SQP's exact Lagrangian Hessian is evaluated, "graph" (CasADi's Hessian of the whole
    NLP) or "samples" (the same Hessian summed from per-sample blocks,
    :meth:`PredictionNlp.sample_hessian`)."""

    horizon: int = 2
    step: float = 0.1
    interval: float = 0.05
    tracking_weight: float = 1e4
    hard_tracking: bool = False
    freeze: bool = False
    cost: str = "kinetic"
    ki: tuple[float, float] = KI_COEFFICIENTS
    max_iter: int = 20
    min_step: float = 0.002
    hessian: str = "graph"


def index_cost(robot: Robot, task: Task, q, a: float, b: float):
    """KI(q) = a w_d(q) + b k(q) (eq. 5-15): thesis dynamic manipulability and condition number
    of the task Jacobian."""
    J, M = task.functions(robot).jacobian(q), robot.symbolic.mass_matrix(q)
    return configuration_index(J, M, a, b)


def configuration_index(J, M, a: float, b: float):
    """KI = a w_d + b k (eq. 5-15) of a task Jacobian J (m x n) weighted by the inertia M
    (n x n) [kg m^2], on CasADi SX: the thesis's dynamic manipulability and condition number."""
    m = J.shape[0]
    JJt = J @ J.T
    Jp = J.T @ ca.inv(JJt) if m <= 3 else J.T @ ca.solve(JJt, ca.SX.eye(m))
    MJp = M @ Jp
    wd = ca.sqrt(ca.fmax(ca.det(MJp.T @ MJp), 0))
    return a * wd + b * condition_number(JJt)


def condition_number(JJt):
    """The condition number of J from its Gram matrix J J^T (m x m): sqrt(lambda_max /
    lambda_min) for m <= 4 (CasADi's symbolic eigenvalues stop at quartics); for larger tasks
    (6-D poses) the Frobenius-norm one divided by m, sqrt(tr(J J^T) tr((J J^T)^-1)) / m, which
    is also 1 for an isotropic J, bounds the 2-norm one from above and is smooth."""
    m = JJt.shape[0]
    if m == 1:
        return ca.SX(1.0) + 0 * JJt[0, 0]
    if m <= 4:
        lam = ca.eig_symbolic(JJt)
        return ca.sqrt(ca.mmax(lam) / ca.fmax(ca.mmin(lam), 1e-300))
    return ca.sqrt(ca.trace(JJt) * ca.trace(ca.solve(JJt, ca.SX.eye(m)))) / m


class PredictionNlp:
    """The parametric prediction NLP of one robot, built once. The predicted configurations
    keep the robot's joint position limits and, through their finite-difference velocities,
    its joint speed limits (where the model has finite ones: URDF arms such as the panda).
    With a ``scene`` (:class:`ikopt.scene.Scene`), every predicted configuration also keeps
    the scene's margin [m]: its distance rows (the clearance constraint's, exact CasADi
    derivatives) are inequality rows d(q_i) >= margin."""

    def __init__(self, robot: Robot, task: Task, s: PredictionSettings, scene=None) -> None:
        n, h = robot.nv, s.horizon
        self.robot, self.task, self.s, self.n, self.h = robot, task, s, n, h
        Qv = ca.SX.sym("Q", n, h)
        q0 = ca.SX.sym("q0", n)
        X = ca.SX.sym("x_ref", task.value_size, h)
        dT = ca.SX.sym("dT")
        self._vmax = np.asarray(robot.limits.velocity, dtype=float)
        self._clear = None if scene is None else scene.function(robot)
        self.scene = scene
        f, g, lbg, ubg = 0, [], [], []
        prev = q0
        for i in range(h):
            term, rows, lo, up = self._sample(prev, Qv[:, i], X[:, i], dT)
            f += term
            g += rows
            lbg += lo
            ubg += up
            prev = Qv[:, i]
        p = ca.vertcat(q0, ca.vec(X), dT)
        nlp = {"x": ca.vec(Qv), "p": p, "f": f, "g": ca.vertcat(*g) if g else ca.SX(0, 1)}
        self.problem = nlp  # the NLP (x, p, f, g) itself, for other solvers of the same problem
        # predicted configurations keep the robot's joint position limits (where finite)
        self.lbx = np.tile(np.asarray(robot.limits.lower, dtype=float), h)
        self.ubx = np.tile(np.asarray(robot.limits.upper, dtype=float), h)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self.limited = bool(
            np.isfinite(self._vmax).any() or np.isfinite(self.lbx).any()
            or np.isfinite(self.ubx).any()
        )  # fmt: skip
        self._build_keeps()
        opts = self.sqp_options()
        if s.hessian == "samples":
            opts["hess_lag"], opts["jac_fg"] = self.sample_hessian(), self.sample_jacobian()
        elif s.hessian != "graph":
            raise ValueError(f"hessian = {s.hessian!r}: not 'graph' or 'samples'")
        self.solver = ca.nlpsol("prediction", "sqpmethod", nlp, opts)
        self.objective = ca.Function("prediction_cost", [nlp["x"], p], [f], ["Q", "p"], ["f"])
        self.ascents = 0  # solutions costlier than their guess, replaced by it
        # the solve and its checks as one compiled function (None: no compiler, interpreted)
        self.compiled = CompiledSolve.build(self)

    #: the SQP's tol_pr and tol_du
    tolerance = 1e-9

    def _build_keeps(self) -> None:
        """The compiled-once limit check :meth:`_keeps_limits` evaluates."""
        n, h = self.n, self.h
        q0s, zs, dTs = ca.MX.sym("q0", n), ca.MX.sym("z", n * h), ca.MX.sym("dT")
        self._keeps = ca.Function("prediction_keeps_limits", [q0s, zs, dTs],
                                  [self.keeps_limits_graph(q0s, zs, dTs)])  # fmt: skip

    def sqp_options(self) -> dict:
        """sqpmethod's options: qrqp, exact Hessian, ``max_iter``, tolerance, quiet."""
        return {
            "qpsol": "qrqp",
            "qpsol_options": {"print_iter": False, "print_header": False, "error_on_fail": False},
            "print_header": False,
            "print_iteration": False,
            "print_status": False,
            "print_time": False,
            "max_iter": self.s.max_iter,
            "tol_pr": self.tolerance,
            "tol_du": self.tolerance,
            "hessian_approximation": "exact",
            "error_on_fail": False,
            "calc_lam_p": False,  # not used (and not generated into the compiled solve)
        }

    def _sample(self, prev, qi, x_i, dT):
        """Sample i's objective term [J s] and constraint rows (with their bounds) of the
        configurations prev (q_{i-1}) and qi (q_i) [rad], reference x_i and step dT [s]."""
        s, S = self.s, self.robot.symbolic
        e = self.task.functions(self.robot).error(qi, x_i)
        qd = (qi - prev) / dT
        G = S.kinetic_energy(qi, qd) if s.cost == "kinetic" else index_cost(
            self.robot, self.task, qi, *s.ki)  # fmt: skip
        g, lbg, ubg = [], [], []
        if s.hard_tracking:
            g.append(e)
            lbg += [0.0] * self.task.dim
            ubg += [0.0] * self.task.dim
            term = G * dT
        else:
            term = (s.tracking_weight * ca.dot(e, e) + G) * dT
        speed_rows = np.flatnonzero(np.isfinite(self._vmax))  # the robot's joint speed limits
        if len(speed_rows):
            g.append(qd[speed_rows.tolist()])
            lbg += (-self._vmax[speed_rows]).tolist()
            ubg += self._vmax[speed_rows].tolist()
        if self._clear is not None:
            d = self._clear(qi)
            g.append(d)
            lbg += [self.scene.margin] * d.shape[0]
            ubg += [np.inf] * d.shape[0]
        return term, g, lbg, ubg

    def _sample_symbols(self):
        """Sample symbols (q_{i-1}, q_i, x_i, dT) and the sample's objective term and
        constraint rows (:meth:`_sample`) as SX."""
        n, m = self.n, self.task.value_size
        a, b = ca.SX.sym("a", n), ca.SX.sym("b", n)
        x_i, dT = ca.SX.sym("x_i", m), ca.SX.sym("dT")
        term, rows, _, _ = self._sample(a, b, x_i, dT)
        return a, b, x_i, dT, term, ca.vertcat(*rows) if rows else ca.SX(0, 1)

    def _mapped(self, sample: ca.Function, x, p, *per_sample):
        """``sample`` (of q_{i-1}, q_i, x_i, dT and then ``per_sample`` columns) evaluated at
        the h samples of x and p by one map: its outputs side by side, sample i in block i."""
        n, h, m = self.n, self.h, self.task.value_size
        Q = ca.reshape(x, n, h)
        X = ca.reshape(p[n : n + m * h], m, h)
        return sample.map(h)(ca.horzcat(p[:n], Q[:, :-1]), Q, X, ca.repmat(p[-1], 1, h),
                             *per_sample)  # fmt: skip

    def _scatter(self, blocks, sp: ca.Sparsity, shape, row_step, col_step):
        """The sum of the h blocks of sparsity ``sp`` (side by side in ``blocks``) in a matrix
        of ``shape``. A step of None: the block's rows (columns) are (q_{i-1}, q_i), placed at
        (i - 1) n, and block 0's first n (those of q_0, a parameter) are dropped; an integer:
        block i's are placed at i times it."""
        n = self.n
        r, c = (np.asarray(v) for v in sp.get_triplet())
        rows, cols, src = [], [], []
        for i in range(self.h):
            keep = np.ones(len(r), dtype=bool)
            at = []
            for idx, step in ((r, row_step), (c, col_step)):
                if step is None:
                    keep &= idx >= (n if i == 0 else 0)
                    at.append((i - 1) * n + idx)
                else:
                    at.append(i * step + idx)
            rows += at[0][keep].tolist()
            cols += at[1][keep].tolist()
            src += (i * sp.nnz() + np.flatnonzero(keep)).tolist()
        out = ca.Sparsity.triplet(*shape, rows, cols)
        where = ca.DM(out, np.arange(out.nnz(), dtype=float))
        dest = [int(where[i, j]) for i, j in zip(rows, cols)]
        S = ca.DM.triplet(dest, src, np.ones(len(src)), out.nnz(), self.h * sp.nnz())
        return ca.MX(out, ca.mtimes(S, blocks.nz[:]))  # each entry: the sum of its blocks'

    def sample_hessian(self) -> ca.Function:
        """The exact Hessian of the NLP's Lagrangian sigma f + lam_g^T g in x, (x, p, lam_f,
        lam_g) -> H (n h x n h, symmetric, block tridiagonal), as sqpmethod's ``hess_lag``.

        f and g are sums and stacks of per-sample terms of (q_{i-1}, q_i) (:meth:`_sample`), so
        H is the sum of the per-sample Lagrangians' Hessians in (q_{i-1}, q_i), each 2n x 2n,
        placed on the diagonal (sample 0's q_0 is a parameter: only its (q_1, q_1) block). One
        SX function gives a sample's block and a map evaluates it h times (a loop over one
        small function in generated code); CasADi's Hessian of the whole NLP is one straight
        graph of h times the instructions (Panda, h = 20: 270,151), 3.3x slower per call compiled
        (BENCHMARKS.md). The same Hessian to round-off: the per-sample terms are
        the NLP's own (tests/test_predictive.py)."""
        n, h = self.n, self.h
        a, b, x_i, dT, term, g = self._sample_symbols()
        sigma, lam = ca.SX.sym("sigma"), ca.SX.sym("lam", g.shape[0])
        lagrangian = sigma * term + (ca.dot(lam, g) if g.shape[0] else 0)
        block = ca.hessian(lagrangian, ca.vertcat(a, b))[0]
        sample = ca.Function("prediction_hessian_sample", [a, b, x_i, dT, sigma, lam], [block])
        x, p = ca.MX.sym("x", n * h), ca.MX.sym("p", self.problem["p"].shape[0])
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self.lbg.shape[0])
        blocks = self._mapped(sample, x, p, ca.repmat(lam_f, 1, h),
                              ca.reshape(lam_g, g.shape[0], h))  # fmt: skip
        H = self._scatter(blocks, block.sparsity(), (n * h, n * h), None, None)
        return ca.Function("prediction_hessian", [x, p, lam_f, lam_g], [H],
                           ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])  # fmt: skip

    def sample_jacobian(self) -> ca.Function:
        """The objective, its gradient, the constraints and their Jacobian, (x, p) -> (f,
        grad_f, g, jac_g), as sqpmethod's ``jac_fg``, from per-sample terms as
        :meth:`sample_hessian` (one mapped SX function of (q_{i-1}, q_i); f summed in sample
        order as the NLP's)."""
        n, h = self.n, self.h
        a, b, x_i, dT, term, g = self._sample_symbols()
        ab = ca.vertcat(a, b)
        grad, jac = ca.gradient(term, ab), ca.jacobian(g, ab)
        sample = ca.Function("prediction_jacobian_sample", [a, b, x_i, dT],
                             [term, grad, g, jac])  # fmt: skip
        x, p = ca.MX.sym("x", n * h), ca.MX.sym("p", self.problem["p"].shape[0])
        terms, grads, gs, jacs = self._mapped(sample, x, p)
        f = terms[0]
        for i in range(1, h):
            f += terms[i]
        grad_f = self._scatter(grads, grad.sparsity(), (n * h, 1), None, 0)
        k = g.shape[0]
        jac_g = self._scatter(jacs, jac.sparsity(), (k * h, n * h), k, None)
        return ca.Function("prediction_jac_fg", [x, p], [f, ca.densify(grad_f), ca.vec(gs), jac_g],
                           ["x", "p"], ["f", "grad_f_x", "g", "jac_g_x"])  # fmt: skip

    def _keeps_limits(self, q0: np.ndarray, Q: np.ndarray, dT: float) -> bool:
        """Whether predicted configurations Q (h, n) keep the position and speed limits and
        the scene's margin [m] (:meth:`keeps_limits_graph`, the compiled solve's check)."""
        return bool(float(self._keeps(q0, Q.reshape(-1), dT)) > 0.5)

    def keeps_limits_graph(self, q0, z, dT):
        """The limit check as a CasADi expression of q0 (n), the stacked configurations z (n h)
        and dT [s]: 1 when all limits and the scene's margin hold, else 0."""
        ok = []
        if self._clear is not None:
            d = self._clear.map(self.h)(ca.reshape(z, self.n, self.h))
            ok.append(ca.vec(d) >= self.scene.margin)
        if self.limited:
            ok += [z >= self.lbx, z <= self.ubx]
            Q = ca.horzcat(q0, ca.reshape(z, self.n, self.h))
            qd = (Q[:, 1:] - Q[:, :-1]) / dT
            rows = np.flatnonzero(np.isfinite(self._vmax)).tolist()
            if rows:
                ok.append(ca.vec(ca.fabs(qd[rows, :])) <= np.tile(self._vmax[rows], self.h))
        return ca.mmin(ca.vertcat(*ok)) if ok else ca.MX(1)

    def guards_ascent(self) -> bool:
        """Whether a solution costlier than its guess is replaced by it: PMKE's penalty form
        only. On PMCI's index cost the same guard was measured to make more chapter 6 lines
        singular (22 % -> 33 % of the rectilinear set), so PMCI keeps the SQP's point."""
        return not self.s.hard_tracking and self.s.cost == "kinetic"

    def better(self, Q: np.ndarray, f: float, guess: np.ndarray, f_guess: float) -> np.ndarray:
        """The solution Q, or the guess when it costs less (counted in ``ascents``)."""
        if f > f_guess + 1e-9 * max(abs(f_guess), 1.0):
            self.ascents += 1
            return np.array(guess, dtype=float)  # the guess is the better prediction
        return Q

    def solve(self, q0: np.ndarray, x_ref: np.ndarray, dT: float, guess: np.ndarray):
        """Predicted configurations (h, n) [rad], SQP iterations and success.

        In PMKE's penalty form a solution costlier than its guess is replaced by the guess
        (counted in ``ascents``): without convexification the SQP can stop at a saddle point of the
        non-convex cost and report success (seen on 0.70 m lines, far off the path). Compiled
        code (:mod:`ikopt.local.prediction_solver`) when available, else :meth:`solve_interpreted`:
        the same prediction; only the iteration count is not reported (-1) by compiled code."""
        if self.compiled is not None:
            return self.compiled.solve(q0, x_ref, dT, guess)
        return self.solve_interpreted(q0, x_ref, dT, guess)

    def solve_interpreted(self, q0: np.ndarray, x_ref: np.ndarray, dT: float, guess: np.ndarray):
        """:meth:`solve` by the interpreted CasADi solver (the fallback without a compiler)."""
        p = np.concatenate([q0, x_ref.reshape(-1), [dT]])  # x_ref (h, m): vec of (m, h)
        bounds = {"lbx": self.lbx, "ubx": self.ubx} if self.limited else {}
        sol = self.solver(x0=guess.reshape(-1), p=p, lbg=self.lbg, ubg=self.ubg, **bounds)
        stats = self.solver.stats()
        Q = np.asarray(sol["x"]).reshape(self.h, self.n)
        ok = bool(stats.get("success", False))
        if ok and self.guards_ascent() and self._keeps_limits(q0, guess, dT):
            f_guess = float(self.objective(guess.reshape(-1), p))
            Q = self.better(Q, float(sol["f"]), guess, f_guess)
        return Q, int(stats.get("iter_count", -1)), ok


class HermiteSpline:
    """Order-4 (cubic) B-spline through q(0), qd(0), qdd(0), the predicted q(u_i) and
    q(h) = q_h, qd(h) = qdd(h) = 0, on the normalised time u = (t - t0) / dT; the collocation
    matrix is factored once per horizon."""

    def __init__(self, h: int) -> None:
        sites = np.array([0.0, 0.0, 0.0, *range(1, h), h, h, h], dtype=float)
        order = [0, 1, 2, *([0] * (h - 1)), 0, 1, 2]
        k = 3
        n = len(sites)
        # knots as MATLAB's aptknt: averages of k consecutive interior sites, end knots repeated
        inner = [np.mean(sites[j + 1 : j + k + 1]) for j in range(n - k - 1)]
        self.knots = np.concatenate([[0.0] * (k + 1), inner, [float(h)] * (k + 1)])
        self.k, self.n, self.h = k, n, h
        A = np.zeros((n, n))
        for j in range(n):
            c = np.zeros(n)
            c[j] = 1.0
            basis = _bspline()(self.knots, c, k)
            for r, (u, d) in enumerate(zip(sites, order)):
                A[r, j] = basis.derivative(d)(u) if d else basis(u)
        self.A_inv = np.linalg.inv(A)
        self._knots = self.knots.tolist()  # for the scalar de Boor recursion

    def coefficients(self, q0, qd0, qdd0, Q, dT: float) -> np.ndarray:
        """Coefficients (n_coef, n_joints) from physical derivatives at t0 [rad/s, rad/s^2]."""
        rows = [q0, qd0 * dT, qdd0 * dT**2, *Q[:-1], Q[-1], 0 * q0, 0 * q0]
        return self.A_inv @ np.array(rows)

    def basis_at(self, u: np.ndarray) -> np.ndarray:
        """Basis values (len(u), n_coef) at normalised times u (clipped to [0, h]): scipy's
        ``BSpline.design_matrix`` (the same knot span and de Boor recursion, operation for
        operation, so the same values bit for bit) without building a sparse matrix per call."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, self.h)
        t, k = self._knots, self.k
        last = len(t) - k - 2  # the last knot span, closed at u = h
        out = np.zeros((len(u), self.n))
        for r, x in enumerate(u.tolist()):
            ell = min(bisect.bisect_right(t, x) - 1, last)  # t[ell] <= x < t[ell + 1]
            out[r, ell - k : ell + 1] = _de_boor(t, x, k, ell)
        return out


def _de_boor(t: list[float], x: float, k: int, ell: int) -> list[float]:
    """The k + 1 non-zero B-spline basis values of degree k at x in knot span ell (the
    recursion of scipy's ``_deBoor_D``, in its order of operations)."""
    h = [1.0] + [0.0] * k
    for j in range(1, k + 1):
        hh = h[:j]
        h[0] = 0.0
        for n in range(1, j + 1):
            xb, xa = t[ell + n], t[ell + n - j]
            if xb == xa:
                h[n] = 0.0
                continue
            w = hh[n - 1] / (xb - xa)
            h[n - 1] += w * (xb - x)
            h[n] = w * (x - xa)
    return h


class PredictiveSecondary:
    """The secondary task of PMKE/PMCI for a batch run by :func:`ikopt.local.engine.run_batch`
    with LSV. Records every update's wall time [s] and SQP iterations."""

    def __init__(
        self, robot: Robot, tasks, settings: PredictionSettings, dt: float, scene=None
    ) -> None:
        """``scene``: the obstacles whose margin the predictions keep (None: no obstacles)."""
        import time

        self._clock = time.perf_counter
        self.robot, self.tasks, self.s, self.dt = robot, list(tasks), settings, dt
        space = common_task(self.tasks)
        self.space = space
        self.nlp = self.prediction_nlp(robot, space, settings, scene)
        self.spline = HermiteSpline(settings.horizon)
        self.interval_steps = max(1, round(settings.interval / dt))
        B, n = len(self.tasks), self.nlp.n
        self.coef = [None] * B
        self.t0 = np.zeros(B)
        self.dT = np.full(B, settings.step)
        self.guess: list[np.ndarray | None] = [None] * B
        self.qd_prev = None
        self.update_times: list[float] = []
        self.iterations: list[int] = []
        self.failures = 0
        self.frozen = np.zeros(B, dtype=bool)
        self.n = n

    def prediction_nlp(self, robot, space, settings, scene) -> PredictionNlp:
        """The prediction NLP the updates solve (built once)."""
        return PredictionNlp(robot, space, settings, scene)

    def __call__(self, k, t, q, qd, terms):
        B = q.shape[0]
        qdd = np.zeros_like(qd) if self.qd_prev is None else (qd - self.qd_prev) / self.dt
        self.qd_prev = qd.copy()
        if k % self.interval_steps == 0:
            for b in range(B):
                self.replan(b, t, q[b], qd[b], qdd[b])
        out = np.zeros_like(q)
        for b in range(B):
            if self.coef[b] is None:
                continue
            u = (t + self.dt - self.t0[b]) / self.dT[b]  # the spline at the step's end time
            q_pred = self.spline.basis_at([u])[0] @ self.coef[b]
            out[b] = (q_pred - q[b]) / self.dt
        return out

    def onto_path(self, q, seed, x_ref, iterations: int = 3) -> np.ndarray:
        """The seed configurations (h, n) [rad] moved onto the reference samples x_ref (h, m)
        from the current configuration q (n,) [rad] by ``iterations`` minimum-norm
        Gauss-Newton steps, each sample starting from the previous one's null-space offset: a
        pseudoinverse rollout that keeps the seed's self-motion (SQP needs a guess near the
        path: from far away it can converge to spinning-joint solutions)."""
        out = np.empty_like(seed)
        prev_seed, prev = q, q
        for i, (target, qs) in enumerate(zip(x_ref, seed)):
            qi = prev + (qs - prev_seed)  # carry the seed's increment from the last sample
            qi = gauss_newton(self.robot, self.space, qi, target, iterations, regularization=1e-12)
            out[i] = qi
            prev_seed, prev = qs, qi
        return out

    def replan(self, b, t, q, qd, qdd) -> None:
        """Problem b's prediction made again at time t [s] from its configuration q [rad],
        velocity qd [rad/s] and acceleration qdd [rad/s^2] (a subclass may record or replace
        it); none when too little time is left, and none with ``freeze`` once the window
        would shrink."""
        s, T = self.s, self.tasks[b].duration
        remaining = T - t
        if remaining <= s.min_step * s.horizon:
            return  # too little time left for a prediction: keep the last spline
        dT = s.step
        if remaining < s.horizon * s.step * (1 - 1e-9):  # T - t0 = h dT (round-off) still fits
            if s.freeze and (self.frozen[b] or self.coef[b] is not None):
                self.frozen[b] = True  # steps 9-10: the last prediction runs to the end
                return
            # the shrinking window ends at T (also a freeze run's first prediction when the
            # task is shorter than the window: there is nothing to freeze yet)
            dT = remaining / s.horizon
        times = t + dT * np.arange(1, s.horizon + 1)
        x_ref = self.tasks[b].reference(times).value
        start = self._clock()
        if self.coef[b] is None:
            guess = self.first_guess(q, x_ref, dT)
        else:  # warm start: the previous prediction's spline at the new sample times
            seed = self.spline.basis_at((times - self.t0[b]) / self.dT[b]) @ self.coef[b]
            guess = self.onto_path(q, seed, x_ref)
        Q, iters, ok = self.nlp.solve(q, x_ref, dT, guess)
        self.update_times.append(self._clock() - start)
        self.iterations.append(iters)
        self._adopt(b, t, self.own(q), qd, qdd, Q if ok and np.all(np.isfinite(Q)) else None,
                    dT)  # fmt: skip

    def first_guess(self, q, x_ref, dT: float) -> np.ndarray:
        """The first prediction's guess (h, n) [rad]: a pseudoinverse rollout from q [rad] onto
        the reference samples x_ref (h, m) (:meth:`onto_path` of q held)."""
        return self.onto_path(q, np.repeat(q[None], self.s.horizon, axis=0), x_ref)

    def own(self, q: np.ndarray) -> np.ndarray:
        """The predicted coordinates (n) [rad] of the configuration q the updates get (all of
        them for a fixed base)."""
        return q

    def _adopt(self, b, t, q, qd, qdd, Q, dT) -> None:
        """Trajectory b's new prediction Q (h, n) [rad] made at t [s] with step dT [s]: its
        spline from the current q, qd, qdd; None, a failed prediction: counted, and the
        previous spline is kept."""
        if Q is None:
            self.failures += 1
            return
        self.guess[b] = Q
        self.coef[b] = self.spline.coefficients(q, qd, qdd, Q, dT)
        self.t0[b], self.dT[b] = t, dT
