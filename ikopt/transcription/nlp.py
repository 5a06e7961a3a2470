"""Direct transcription of a planning problem (eqs. 3-30/3-32) into an Ipopt NLP with exact
derivatives.

Decision variables are the joint positions at the nodes of a uniform grid of ``intervals`` steps
(for cyclic problems the last node is the first one, so it is not a variable). Velocities and
accelerations follow from :mod:`ikopt.transcription.differences` (the backward scheme of eq. 3-20
with the rectangle rule, and for the motor costs the central scheme with the trapezoid rule:
each cost term says which by its ``scheme``); the per-node quantities are SX functions mapped
over the nodes, and Ipopt's derivatives are assembled from their per-node derivatives (:mod:`ikopt.transcription.structured`, cached and compiled by
:mod:`ikopt.model.cache`). Constraints: exact tracking, the task error e(q_k, ref(t_k)) = 0
at every node (eq. 4-8 at k = 0), the problem's path constraints, joint position limits as
bounds (eq. 4-11),
and optional integral constraints (the epsilon-constraint method) with bounds given per solve.

Clipped parts of an integrand (w max(p, 0), w >= 0: the braking clip of the electrical energy,
the positive work; :class:`~ikopt.costs.Lifted`) are lifted, written w p + w max(-p, 0) with a
slack for the second part: per node and clipped entry a variable s >= 0 [J] with the path row
s + p dt >= 0, and w p + w s / dt in the integrand. The NLP stays smooth without a smoothing
width, and at a solution s = max(-p, 0) dt (a larger s only costs more), so the transcribed
integral is the exact clipped one. Measured on the Panda pose line (REPRODUCTION.md,
the formulation study): the smoothed clip sqrt(P^2 + eps^2) ran into Ipopt's iteration limit
(eps = 0.01 W, and 0.1 W with regeneration); lifting max(p, 0) as it stands converged but
slower (70 and 199 iterations against 62 and 53), and during development, from a coarser
guess and with s in watts, it ended at the iteration limit or on invalid numbers: without the
w p term the objective has no gradient in the positions when the part outside the clip is zero
(no regeneration). s in joules per step (not watts) keeps the objective's gradient in s O(w)
against the barrier. The slacks follow the positions in the decision
vector; guesses start them at max(-p, 0) dt.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ikopt.constraints import Constraint
from ikopt.costs import Cost, Lifted, WeightedSum
from ikopt.errors import ModelError
from ikopt.model import cache
from ikopt.model.batch import BatchFunction
from ikopt.model.central import Scheme
from ikopt.problem.problem import InitialKind, Problem
from ikopt.transcription import differences, structured

#: Solver statistics that count over a function buffer's solves (:meth:`Transcription.last_stats`
#: reports one solve's share).
_COUNTERS = ("n_call_", "t_wall_", "t_proc_")

#: Ipopt return statuses counted as converged.
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class IpoptOptions:
    """Ipopt settings: tol (dual and complementarity), constr_viol_tol [constraint units],
    max_iter, and whether to expand the MX graph to SX: faster iterations, slower build; ``None``
    expands when the expanded graph stays small (nodes x per-node instructions below
    ``expand_limit``), which measured best on planar3r (expand) and the Panda (do not).
    ``derivatives``: "structured" (default) assembles Ipopt's gradient, Jacobian and Hessian of the
    Lagrangian from per-node SX derivatives (:mod:`ikopt.transcription.structured`; ``expand``
    does not apply); "casadi" lets CasADi differentiate the whole mapped graph. ``compiled``:
    the per-node functions compiled to C (None: when a compiler and the cache are available,
    :mod:`ikopt.model.cache`; False: interpreted). ``compiled_values``: with compiled per-node
    functions, Ipopt's objective and constraint callbacks evaluate the compiled per-node values
    too (False: the interpreted SX values; the same numbers, measured in BENCHMARKS.md)."""

    tol: float = 1e-10
    constr_viol_tol: float = 1e-10
    acceptable_tol: float = 1e-7
    max_iter: int = 500
    expand: bool | None = None
    expand_limit: int = 50_000
    linear_solver: str = "mumps"
    derivatives: str = "structured"
    compiled: bool | None = None
    compiled_values: bool = True


@dataclass(frozen=True)
class SolveOutcome:
    """One NLP solve: Q (nodes, nq) [rad] on the full grid, the objective, Ipopt's status,
    iterations, the largest constraint violation (bounds included) and wall time [s]."""

    Q: np.ndarray
    objective: float
    status: str
    iterations: int
    violation: float
    tracking_error: float
    time: float
    extra_values: tuple[float, ...] = ()
    lam_g: np.ndarray | None = None
    #: The path parameter s_k at the nodes (nodes,) of a free-timing solve, else None.
    timing: np.ndarray | None = None
    #: The optimised duration T [s] of a free-duration solve (:mod:`ikopt.problem.timing`),
    #: else None (the task's).
    duration: float | None = None

    @property
    def converged(self) -> bool:
        return self.status in CONVERGED


def _central(term) -> bool:
    """Whether a cost or constraint term is on the central difference scheme."""
    return Scheme.of(term) is Scheme.CENTRAL


def split_integrand(cost: Cost, robot, q, qd, qdd, qdc, qddc) -> list:
    """[backward part, central part] of a cost's integrand (SX): each term on the difference
    scheme it names (``scheme``: the motor costs integrate on central differences)."""
    terms = cost.terms if isinstance(cost, WeightedSum) else ((1.0, cost),)
    back = [w * c.integrand(robot, q, qd, qdd) for w, c in terms if not _central(c)]
    cent = [w * c.integrand(robot, q, qdc, qddc) for w, c in terms if _central(c)]
    return [sum(back) if back else ca.SX(0), sum(cent) if cent else ca.SX(0)]


def lifted_integrand(cost: Cost, robot, q, qd, qdd, qdc, qddc) -> list[Lifted]:
    """[backward part, central part] of a cost's integrand as the NLP transcribes it
    (:meth:`Cost.lifted`: smooth part, clipped entries with their weights), each term on the
    difference scheme it names."""
    terms = cost.terms if isinstance(cost, WeightedSum) else ((1.0, cost),)
    out = []
    for central in (False, True):
        vel, acc = (qdc, qddc) if central else (qd, qdd)
        parts = [(w, c.lifted(robot, q, vel, acc)) for w, c in terms
                 if _central(c) == central]  # fmt: skip
        for w, part in parts:
            if part.size and w < 0.0:
                raise ModelError(f"{cost.name}: weight = {w}: a cost with clipped parts needs a "
                                 "non-negative weight (its clip is lifted)")  # fmt: skip
        out.append(Lifted(
            sum((w * part.smooth for w, part in parts), ca.SX(0)),
            np.concatenate([np.zeros(0), *(w * part.weights for w, part in parts)]),
            ca.vertcat(ca.SX(0, 1), *(part.clipped for _, part in parts)),
        ))  # fmt: skip
    return out


class Transcription:
    """The NLP of ``problem`` on ``intervals`` uniform steps; build once, solve many times."""

    def __init__(
        self,
        problem: Problem,
        intervals: int,
        cost: Cost | None = None,
        extra: Sequence[Cost] = (),
        options: IpoptOptions = IpoptOptions(),
    ) -> None:
        robot = problem.robot
        self.problem, self.intervals, self.options = problem, intervals, options
        self.cyclic = problem.initial.kind is InitialKind.CYCLIC
        self.dt = problem.task.duration / intervals
        self.nodes = intervals + 1
        self.free_nodes = intervals if self.cyclic else intervals + 1
        self.cost = cost if cost is not None else problem.objective
        self.extra = tuple(extra)
        self.constraints: list[Constraint] = problem.path_constraints()
        task = problem.task
        nq, nv, m, p = robot.nq, robot.nv, task.dim, task.value_size
        self.t = np.linspace(0.0, problem.task.duration, self.nodes)
        self.weights = differences.integral_weights(self.nodes, self.dt, self.cyclic)

        self.trapezoid = differences.trapezoid_weights(self.nodes, self.dt, self.cyclic)

        # per-node SX function: tracking residual, integrands (each cost split by the difference
        # scheme its terms integrate on), path constraints
        q, qd, qdd = ca.SX.sym("q", nq), ca.SX.sym("qd", nv), ca.SX.sym("qdd", nv)
        qdc, qddc = ca.SX.sym("qd_central", nv), ca.SX.sym("qdd_central", nv)
        xr = ca.SX.sym("x_ref", p)
        timing_in = self._node_timing_symbols()  # none on the task's own law

        # each cost's (backward, central) parts; their clipped entries get the slacks s
        pieces = [part for c in (self.cost, *self.extra)
                  for part in lifted_integrand(c, robot, q, qd, qdd, qdc, qddc)]  # fmt: skip
        self.n_slack = sum(part.size for part in pieces)
        s = ca.SX.sym("s", self.n_slack)
        integrands, start = [], 0
        for part in pieces:
            chunk = s[start : start + part.size]
            if part.size:  # w max(p, 0) = w p + w max(-p, 0), the second part lifted
                w = ca.DM(part.weights)
                integrands.append(
                    part.smooth + ca.dot(w, part.clipped) + ca.dot(w, chunk) / self.dt
                )
            else:
                integrands.append(part.smooth)
            start += part.size
        clipped = ca.vertcat(ca.SX(0, 1), *(part.clipped for part in pieces))
        ref = self._node_reference(xr, timing_in)
        outs = [task.functions(robot).error(q, ref), *integrands]
        path = [c.expression(robot, q, *((qdc, qddc) if _central(c) else (qd, qdd)))
                for c in self.constraints]  # fmt: skip
        if self.n_slack:
            path.append(s + self.dt * clipped)  # the lifted clips: s >= -p dt [J]
        path += self._node_timing_rows(timing_in, (qd, qdd, qdc, qddc))
        outs.append(ca.vertcat(*path) if path else ca.SX(0, 1))
        extra_names = [f"extra{i}_{part}" for i in range(len(self.extra)) for part in "bc"]
        slack_in = [s] if self.n_slack else []  # problems without clips keep their node function
        self.node_fn = ca.Function(
            "node", [q, qd, qdd, qdc, qddc, *slack_in, *timing_in, xr], outs,
            ["q", "qd", "qdd", "qd_central", "qdd_central", *(["s"] if self.n_slack else []),
             *(v.name() for v in timing_in), "x_ref"],
            ["track", "G", "G_central", *extra_names, "path"],
        )  # fmt: skip
        self.node_fn = self._node_function(self.node_fn)
        if self.n_slack:
            self._clipped_fn = ca.Function("clipped", [q, qd, qdd, qdc, qddc], [clipped])
        timing_lo, timing_hi = self._node_timing_bounds()
        lo = [c.bounds()[0] for c in self.constraints] + [np.zeros(self.n_slack), timing_lo]
        hi = [c.bounds()[1] for c in self.constraints] + [np.full(self.n_slack, np.inf),
                                                          timing_hi]  # fmt: skip
        self.path_lo = np.concatenate(lo) if lo else np.zeros(0)
        self.path_hi = np.concatenate(hi) if hi else np.zeros(0)

        X = ca.MX.sym("x", self.n_variables)
        P = ca.MX.sym("X_ref", p, self.nodes)
        # how many nodes (the first ones) have their tracking error as a constraint: every free
        # node but a fixed end's, whose configuration is given (on the path's end within the
        # problem's check; a row there would ask Ipopt to meet the given configuration's own
        # error of up to 1e-6, and overconstrain the NLP when the redundancy is low)
        self.tracked_nodes = self.free_nodes - 1 if problem.fixed_end else self.free_nodes
        self.n_track = m * self.tracked_nodes
        self.n_path = len(self.path_lo) * self.nodes
        self.n_extra = len(self.extra)
        if options.derivatives == "structured":
            f, g, derivative_opts = self._structured(X, P)
            self.expanded = False
        else:
            f, g = self._mapped(X, P)
            self.derivatives_source = "casadi"
            expand = options.expand
            if expand is None:
                expand = self.node_fn.n_instructions() * self.nodes < options.expand_limit
            self.expanded = bool(expand)
            derivative_opts = {"expand": self.expanded}
        opts = {
            **derivative_opts,
            "print_time": False,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "tol": options.tol,
                "constr_viol_tol": options.constr_viol_tol,
                "acceptable_tol": options.acceptable_tol,
                "max_iter": options.max_iter,
                "linear_solver": options.linear_solver,
                "mu_strategy": "adaptive",
            },
        }
        f_solver, g_solver = self.__dict__.pop("_solver_fg", None) or (f, g)
        self.solver = ca.nlpsol(
            "ibgkp_level", "ipopt", {"x": X, "p": ca.vec(P), "f": f_solver, "g": g_solver}, opts
        )
        self.evaluate_fn = ca.Function("evaluate", [X, ca.vec(P)], [f, g], ["x", "p"], ["f", "g"])
        self.x_ref = task.reference(self.t).value.T
        self._bounds()

    # -- the timing hooks: none on the task's own law (:mod:`ikopt.transcription.timed`) --------
    def _node_timing_symbols(self) -> list:
        """Per-node timing inputs of the node function (SX scalars), after the slacks."""
        return []

    def _node_reference(self, xr, timing_in):
        """The reference the node's tracking row meets: the given x_ref."""
        return xr

    def _node_timing_rows(self, timing_in, joints) -> list:
        """Per-node path rows of the timing (after the lifted clips' rows); ``joints`` the
        node's (qd, qdd, qd_central, qdd_central) symbols."""
        return []

    def _node_function(self, fn: ca.Function) -> ca.Function:
        """The node function the NLP maps (a free duration rescales it): ``fn`` itself."""
        return fn

    def _node_timing_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of :meth:`_node_timing_rows`."""
        return np.zeros(0), np.zeros(0)

    def _node_timing_maps(self) -> list[np.ndarray]:
        """Per timing input, its (nodes x timing variables) linear map of the timing variables
        (they follow the positions and the slacks in the decision vector)."""
        return []

    def _node_timing_inputs(self, x) -> list:
        """The timing inputs over the grid (rows of nodes) from the decision vector x."""
        return []

    def _unpack(self, x):
        """(positions (nq, free nodes), slacks (n_slack, nodes)) of a decision vector x."""
        nq, n = self.problem.robot.nq, self.n_positions
        X = ca.reshape(x[:n], nq, self.free_nodes)
        return X, ca.reshape(x[n : n + self.n_slack * self.nodes], self.n_slack, self.nodes)

    def node_inputs(self, x) -> list:
        """The node function's inputs but x_ref, over the grid (each nodes as columns), from
        the decision vector x: positions [rad], backward and central velocities [rad/s] and
        accelerations [rad/s^2], the slacks and the timing inputs."""
        X, S = self._unpack(x)
        Qfull, QD, QDD, QDC, QDDC = self.node_differences(X)
        return [Qfull, QD.T, QDD.T, QDC.T, QDDC.T, *([S] if self.n_slack else []),
                *self._node_timing_inputs(x)]  # fmt: skip

    def node_differences(self, X):
        """(Qfull, QD, QDD, QDC, QDDC) of the decision variables X (nq, free nodes) [rad]: the
        positions on the full grid [rad], the backward and central velocities [rad/s] and
        accelerations [rad/s^2] (nodes, nv), by the transcription's difference schemes (symbolic
        or numeric X alike)."""
        zero = self.problem.initial.zero_velocity
        Qfull = ca.horzcat(X, X[:, 0]) if self.cyclic else X
        QD = differences.velocities(Qfull.T, self.dt, zero, self.cyclic)
        QDD = differences.accelerations(QD, self.dt, self.cyclic)
        QDC, QDDC = differences.central(Qfull.T, self.dt, zero and not self.cyclic, self.cyclic)
        return Qfull, QD, QDD, QDC, QDDC

    def _mapped(self, X: ca.MX, P: ca.MX) -> tuple[ca.MX, ca.MX]:
        """Objective and constraints as the node function mapped over the grid (CasADi
        differentiates the whole graph)."""
        res = self.node_fn.map(self.nodes)(*self.node_inputs(X), P)
        w, wc = ca.DM(self.weights).T, ca.DM(self.trapezoid).T

        def integral(back, cent):
            return ca.mtimes(w, back.T) + ca.mtimes(wc, cent.T)

        f = integral(res[1], res[2])
        extras = [integral(res[3 + 2 * i], res[4 + 2 * i]) for i in range(len(self.extra))]
        # cyclic: the last node is the first, and so is its tracking constraint (not repeated)
        g_parts = [ca.vec(res[0][:, : self.tracked_nodes])]
        if len(self.path_lo):
            g_parts.append(ca.vec(res[-1]))
        g_parts += extras
        return f, ca.vertcat(*g_parts)

    def node_map(self) -> sp.csr_matrix:
        """A ((nq + 4 nv + n_slack) nodes x n_variables): the node variables z_k = (q_k, qd_k,
        qdd_k, qd_central_k, qdd_central_k, s_k), stacked node after node, as a linear map of
        the decision vector. The difference schemes act on each joint alike, so their
        coefficients are those of :meth:`node_differences` applied to unit impulses at the free
        nodes (numeric, the same arithmetic as the SX graph's derivative; 7x faster to build)."""
        nq, N, F = self.problem.robot.nq, self.nodes, self.free_nodes
        blocks = [np.asarray(D, dtype=float) for D in self.node_differences(ca.DM.eye(F))]
        blocks[0] = blocks[0].T  # Qfull (F x N) -> (N x F) like the others
        timing = self._node_timing_maps()
        nz = 5 * nq + self.n_slack + len(timing)
        rows, cols, vals = [], [], []
        joint = np.arange(nq)
        for b, D in enumerate(blocks):  # D[k, j]: the coefficient of free node j at node k
            k, j = np.nonzero(D)
            rows.append((k[:, None] * nz + b * nq + joint).ravel())
            cols.append((j[:, None] * nq + joint).ravel())
            vals.append(np.repeat(D[k, j], nq))
        if self.n_slack:
            k, slot = np.divmod(np.arange(N * self.n_slack), self.n_slack)
            rows.append(k * nz + 5 * nq + slot)
            cols.append(self.n_positions + np.arange(N * self.n_slack))
            vals.append(np.ones(N * self.n_slack))
        for b, D in enumerate(timing):  # D[k, j]: the coefficient of timing variable j at node k
            k, j = np.nonzero(D)
            rows.append(k * nz + 5 * nq + self.n_slack + b)
            cols.append(self.n_positions + self.n_slack * N + j)
            vals.append(D[k, j])
        A = sp.coo_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(nz * N, self.n_variables),
        )
        return A.tocsr()

    def combination(self, R: int) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """K_f (1 x R nodes) and K_g (n_g x R nodes): the objective and the constraints as
        linear combinations of the stacked node outputs c_k = (track, G, G_central, extras as
        (backward, central) pairs, path): backward parts with the rectangle weights, central
        parts with the trapezoid weights."""
        m = self.problem.task.dim
        ne, npath, N = self.n_extra, len(self.path_lo), self.nodes
        k = np.arange(N)
        kf = sp.csr_matrix(
            (np.concatenate([self.weights, self.trapezoid]),
             (np.zeros(2 * N, int), np.concatenate([k * R + m, k * R + m + 1]))),
            shape=(1, R * N),
        )  # fmt: skip
        rows, cols, vals = [], [], []
        kt = np.repeat(np.arange(self.tracked_nodes), m)
        it = np.tile(np.arange(m), self.tracked_nodes)
        rows.append(kt * m + it), cols.append(kt * R + it), vals.append(np.ones(kt.size))
        kp, jp = np.repeat(k, npath), np.tile(np.arange(npath), N)
        rows.append(self.n_track + kp * npath + jp)
        cols.append(kp * R + m + 2 + 2 * ne + jp)
        vals.append(np.ones(kp.size))
        for e in range(ne):
            for part, weights in ((0, self.weights), (1, self.trapezoid)):
                rows.append(np.full(N, self.n_track + self.n_path + e))
                cols.append(k * R + m + 2 + 2 * e + part)
                vals.append(weights)
        n_g = self.n_track + self.n_path + ne
        kg = sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(n_g, R * N),
        )
        return kf, kg

    def _structured(self, X: ca.MX, P: ca.MX) -> tuple[ca.MX, ca.MX, dict]:
        """Objective, constraints and Ipopt's derivative functions assembled from per-node
        derivatives (:mod:`ikopt.transcription.structured`)."""
        N = self.nodes
        m = self.problem.task.dim

        def build() -> list[ca.Function]:
            nd = structured.node_derivatives(self.node_fn, (m, m + 1))
            return [nd.value, nd.jacobian, nd.hessian, nd.objective_gradient]

        fns, native, self.derivatives_source = cache.node_functions(
            self.node_fn, structured.NODE_FUNCTIONS, build, self.options.compiled,
            finite_differences=("node_value",),
        )  # fmt: skip
        self.compiled = native is not None
        # CasADi differentiates the NLP's f and g once more (its multipliers): SX values there
        # (in the evaluation function; Ipopt's callbacks take the compiled ones, compiled_values)
        value = fns[0]
        nd = structured.NodeDerivatives(*(native or fns), objective_rows=(m, m + 1))
        self.node_derivatives = nd
        R = nd.value.size1_out(0)
        A = self.node_map()
        kf, kg = self.combination(R)
        x, p = X, ca.vec(P)
        Z = ca.reshape(ca.mtimes(structured.casadi_sparse(A), x), A.shape[0] // N, N)
        Pm = ca.reshape(p, P.shape[0], N)
        KF, KG = structured.casadi_sparse(kf), structured.casadi_sparse(kg)
        c = ca.vec(nd.value.map(N)(Z, Pm))
        f, g = ca.mtimes(KF, c), ca.mtimes(KG, c)
        c_sx = c if value is nd.value else ca.vec(value.map(N)(Z, Pm))
        derivs = []
        k = np.arange(N)[:, None] * R
        objective_cols = (k + np.array(nd.objective_rows)[None, :]).ravel()  # node by node
        for left, fn in ((kf[:, objective_cols], nd.objective_gradient), (kg, nd.jacobian)):
            jnz = ca.vec(fn.map(N)(Z, Pm).nz[:])
            T, r, cc, shape = structured.assembly(fn.sparsity_out(0), N, A, left, False)
            vals = ca.mtimes(structured.casadi_sparse(T), jnz)
            derivs.append(structured.place(vals, r, cc, shape))
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", kg.shape[0])
        K = sp.vstack([kf, kg]).T.tocsr()
        mu = ca.reshape(ca.mtimes(structured.casadi_sparse(K), ca.vertcat(lam_f, lam_g)), R, N)
        hess = nd.hessian.map(N)(Z, Pm, mu)
        T, r, cc, shape = structured.assembly(nd.hessian.sparsity_out(0), N, A, None, True)
        H = structured.place(
            ca.mtimes(structured.casadi_sparse(T), ca.vec(hess.nz[:])), r, cc, shape
        )
        opts = {
            # dense: Ipopt's gradient buffer is dense, and CasADi leaves the entries of a sparse
            # gradient's structural zeros (the slacks of an integral constraint's lifted clip,
            # absent from the objective) unwritten: the solves came out nondeterministic
            "grad_f": ca.Function(
                "nlp_grad_f", [x, p], [f, ca.densify(derivs[0].T)], ["x", "p"], ["f", "grad"]
            ),
            "jac_g": ca.Function("nlp_jac_g", [x, p], [g, derivs[1]], ["x", "p"], ["g", "jac"]),
            "hess_lag": ca.Function(
                "nlp_hess_l", [x, p, lam_f, lam_g], [H], ["x", "p", "lam_f", "lam_g"], ["hess"]
            ),
        }
        if self.options.compiled_values and value is not nd.value:
            # Ipopt's f and g callbacks on the compiled values. nlpsol still builds (never calls,
            # with calc_lam_x/p off: Ipopt's own bound multipliers are returned) a gradient of
            # f and g, hence the compiled value's declared finite differences; the evaluation
            # function (differentiated by reduced_hessian_eigenvalues) keeps the SX values
            self._solver_fg = (f, g)
            opts.update(calc_lam_x=False, calc_lam_p=False)
        return ca.mtimes(KF, c_sx), ca.mtimes(KG, c_sx), opts

    def _bounds(self) -> None:
        """Variable and constraint bounds: the joint position box at every node; a fixed start
        (end) configuration [rad] bounds the first (last) node's positions to it; the slacks
        >= 0; tracking rows = 0; path rows within their limits; integral rows free (their
        bounds come per solve)."""
        problem = self.problem
        nq = problem.robot.nq
        box = problem.position_bounds()
        lower, upper = box if box is not None else (np.full(nq, -np.inf), np.full(nq, np.inf))
        slack = self.n_slack * self.nodes
        self.lbx = np.concatenate([np.tile(lower, self.free_nodes), np.zeros(slack)])
        self.ubx = np.concatenate([np.tile(upper, self.free_nodes), np.full(slack, np.inf)])
        if problem.initial.kind is InitialKind.FIXED:
            self.lbx[:nq] = self.ubx[:nq] = problem.initial.configuration
        if problem.fixed_end:  # the last node (never a cyclic one: the problem refuses that)
            last = self.n_positions - nq
            self.lbx[last : self.n_positions] = problem.final.configuration
            self.ubx[last : self.n_positions] = problem.final.configuration
        self.lbg = np.concatenate(
            [
                np.zeros(self.n_track),
                np.tile(self.path_lo, self.nodes),
                np.full(self.n_extra, -np.inf),
            ]
        )
        self.ubg = np.concatenate(
            [
                np.zeros(self.n_track),
                np.tile(self.path_hi, self.nodes),
                np.full(self.n_extra, np.inf),
            ]
        )

    @property
    def n_positions(self) -> int:
        """The joint positions among the decision variables."""
        return self.problem.robot.nq * self.free_nodes

    @property
    def n_variables(self) -> int:
        """Positions and the lifted clips' slacks."""
        return self.n_positions + self.n_slack * self.nodes

    def variables(self, Q: np.ndarray, timing: np.ndarray | None = None) -> np.ndarray:
        """Decision vector from positions on the full grid (nodes, nq) [rad]; the slacks at
        max(p, 0) of those positions (the lifted clips tight). ``timing`` (a free-timing
        transcription's path parameters) has no place here: it must be None."""
        if timing is not None:
            raise ValueError("a fixed-law transcription has no timing variables")
        xq = np.asarray(Q[: self.free_nodes], dtype=float).reshape(-1)
        if not self.n_slack:
            return xq
        if not hasattr(self, "_slack_start"):
            xs = ca.MX.sym("xq", self.n_positions)
            X = ca.reshape(xs, self.problem.robot.nq, self.free_nodes)
            Qfull, QD, QDD, QDC, QDDC = self.node_differences(X)
            p = self._clipped_fn.map(self.nodes)(Qfull, QD.T, QDD.T, QDC.T, QDDC.T)
            self._slack_start = ca.Function("slack_start", [xs], [self.dt * ca.fmax(-p, 0)])
        S = np.asarray(self._slack_start(xq))
        return np.concatenate([xq, S.reshape(-1, order="F")])

    def full_grid(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)[: self.n_positions]
        Q = x.reshape(self.free_nodes, -1)
        return np.vstack([Q, Q[:1]]) if self.cyclic else Q

    def objective(self, Q: np.ndarray) -> float:
        """The transcribed objective at positions Q (nodes, nq)."""
        f, _ = self.evaluate_fn(self.variables(Q), self.x_ref.reshape(-1, order="F"))
        return float(f)

    def objectives(self, Qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The objective (C,) and the integral-constraint values (C, n_extra) of many
        trajectories Qs (C, nodes, nq), in one mapped call of the integrands alone (no
        tracking or path constraints; compiled as one C loop over the trajectories unless
        ``options.compiled`` is False, :class:`ikopt.model.batch.BatchFunction`)."""
        C = Qs.shape[0]
        X = np.ascontiguousarray(Qs[:, : self.free_nodes]).reshape(C, -1)
        fn = self.integrals_function()
        if C not in self._integrals_batch:
            compiled = self.options.compiled is not False
            self._integrals_batch[C] = BatchFunction(fn, C, compiled=compiled)
        out = self._integrals_batch[C](X)[0]
        return out[:, 0], out[:, 1:]

    def integrals_function(self) -> ca.Function:
        """The named function ``integrals``: x (the free nodes' positions, column-stacked [rad])
        -> [f; extra integrals] (the cost's and the extra integrals' units, e.g. [J s]), from the
        integrands alone (built on first use; :meth:`objectives` evaluates it in batches)."""
        if not hasattr(self, "_integrals"):
            robot = self.problem.robot
            q, qd = ca.SX.sym("q", robot.nq), ca.SX.sym("qd", robot.nv)
            qdd = ca.SX.sym("qdd", robot.nv)
            qdc, qddc = ca.SX.sym("qd_central", robot.nv), ca.SX.sym("qdd_central", robot.nv)
            parts = [split_integrand(c, robot, q, qd, qdd, qdc, qddc)
                     for c in (self.cost, *self.extra)]  # fmt: skip
            node = ca.Function(
                "node_integrands", [q, qd, qdd, qdc, qddc],
                [ca.vertcat(*[p[0] for p in parts]), ca.vertcat(*[p[1] for p in parts])],
                ["q", "qd", "qdd", "qd_central", "qdd_central"], ["G", "G_central"],
                {"cse": True},
            )  # fmt: skip
            X = ca.MX.sym("Q", robot.nq, self.free_nodes)
            Qfull, QD, QDD, QDC, QDDC = self.node_differences(X)
            Gb, Gc = node.map(self.nodes)(Qfull, QD.T, QDD.T, QDC.T, QDDC.T)
            values = ca.mtimes(Gb, ca.DM(self.weights)) + ca.mtimes(Gc, ca.DM(self.trapezoid))
            self._integrals = ca.Function("integrals", [ca.vec(X)], [values], ["x"], ["values"])
            self._integrals_batch: dict[int, BatchFunction] = {}
        return self._integrals

    def clear_integrals(self) -> None:
        """Drop the ``integrals`` function and its batch evaluators built on first use: the
        next :meth:`objectives` builds them again under the options then (e.g. after
        ``options.compiled`` changed)."""
        self.__dict__.pop("_integrals", None)
        self.__dict__.pop("_integrals_batch", None)

    def violation(self, x: np.ndarray, g: np.ndarray) -> tuple[float, float]:
        """Largest violation of bounds and constraints, and the largest node tracking error (the
        task's tracking norm, [m] for positions)."""
        g = np.asarray(g).ravel()
        v = max(
            np.max(self.lbx - x, initial=0.0),
            np.max(x - self.ubx, initial=0.0),
            np.max(self.lbg - g, initial=0.0),
            np.max(g - self.ubg, initial=0.0),
        )
        track = g[: self.n_track].reshape(self.tracked_nodes, -1)
        return float(v), float(np.max(self.problem.task.tracking_norm(track)))

    def trust_bounds(self, Q0: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds (lbx, ubx) with every joint position within ``radius`` [rad] of the
        guess Q0 (nodes, nq) [rad], inside the joint box (the slacks' bounds kept)."""
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        n = self.n_positions
        xq = np.clip(np.asarray(Q0[: self.free_nodes], dtype=float).reshape(-1), lbx[:n], ubx[:n])
        lbx[:n] = np.maximum(lbx[:n], xq - radius)
        ubx[:n] = np.minimum(ubx[:n], xq + radius)
        return lbx, ubx

    def solve(
        self,
        Q0: np.ndarray,
        extra_upper: Sequence[float] | None = None,
        bounds: tuple[np.ndarray, np.ndarray] | None = None,
        timing: np.ndarray | None = None,
    ) -> SolveOutcome:
        """Solve from the initial guess Q0 (nodes, nq) [rad]; ``extra_upper`` bounds the integral
        constraints (epsilon levels); ``bounds`` replaces the variable bounds (lbx, ubx) for this
        solve (:meth:`trust_bounds`); ``timing``: the path parameters' guess of a free-timing
        transcription (:mod:`ikopt.transcription.timed`; None: the task's own law)."""
        start = time.perf_counter()
        ubg = self.ubg.copy()
        if extra_upper is not None and self.n_extra:
            ubg[len(ubg) - self.n_extra :] = extra_upper
        lbx, ubx = (self.lbx, self.ubx) if bounds is None else bounds
        x0 = np.clip(self.variables(Q0, timing), lbx, ubx)
        p = self.x_ref.reshape(-1, order="F")
        sol, stats = self._call_solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=self.lbg,
                                       ubg=ubg)  # fmt: skip
        x, g = sol["x"], sol["g"]
        saved, self.ubg = self.ubg, ubg
        viol, track = self.violation(x, g)
        self.ubg = saved
        extra = tuple(float(v) for v in g[len(g) - self.n_extra :]) if self.n_extra else ()
        return SolveOutcome(
            Q=self.full_grid(x),
            objective=float(sol["f"][0]),
            status=str(stats.get("return_status", "unknown")),
            iterations=int(stats.get("iter_count", -1)),
            violation=viol,
            tracking_error=track,
            time=time.perf_counter() - start,
            extra_values=extra,
            lam_g=sol["lam_g"],
            timing=self.path_parameters(x),
            duration=self.solved_duration(x),
        )

    def solve_near(
        self, Q0: np.ndarray, radius: float, rounds: int = 50, extra_upper=None
    ) -> tuple[SolveOutcome, int]:
        """The local optimum nearest the guess Q0 (nodes, nq) [rad] by a moving trust region:
        each solve keeps every joint position within ``radius`` [rad] of the previous solution
        (the guess first); while a solution touches that box (not the joint box) the next solve
        starts there, at most ``rounds`` solves. From a smooth guess Ipopt alone may land on a
        point whose nodes track the task on different branches of the self-motion manifold (a
        jump between two nodes: ikopt.evaluation.Continuity); the box walks it to the real
        optimum nearby instead. Returns the last outcome (iterations and time summed over the
        rounds) and the number of solves."""
        import dataclasses

        Q = np.asarray(Q0, dtype=float)
        iterations, elapsed, solves = 0, 0.0, 0
        while solves < rounds:
            solves += 1
            lbx, ubx = self.trust_bounds(Q, radius)
            out = self.solve(Q, extra_upper, (lbx, ubx))
            iterations += out.iterations
            elapsed += out.time
            x = np.asarray(out.Q[: self.free_nodes]).reshape(-1)
            n = self.n_positions
            tight_lo = lbx[:n] > self.lbx[:n] + 1e-12
            tight_hi = ubx[:n] < self.ubx[:n] - 1e-12
            gap = 1e-6 * max(radius, 1e-12)
            on_box = np.any(tight_lo & (x - lbx[:n] < gap)) or np.any(
                tight_hi & (ubx[:n] - x < gap)
            )
            Q = out.Q
            if out.converged and not on_box:
                break
        return dataclasses.replace(out, iterations=iterations, time=elapsed), solves

    def path_parameters(self, x: np.ndarray) -> np.ndarray | None:
        """The path parameters s_k (nodes,) in a decision vector: none on the task's own law."""
        return None

    def solved_duration(self, x: np.ndarray) -> float | None:
        """The duration T [s] in a decision vector: none when it is the task's."""
        return None

    def times(self, duration: float | None = None) -> np.ndarray:
        """The node times [s] over ``duration`` (None: the task's, :attr:`t`)."""
        return self.t if duration is None else np.linspace(0.0, duration, self.nodes)

    def _call_solver(self, **inputs: np.ndarray) -> tuple[dict[str, np.ndarray], dict]:
        """One Ipopt call through a function buffer of the solver (one per thread): numpy in,
        numpy out, no DM conversions (0.3 of 1.8 ms per solve on case 1a's first level).
        Returns copies of the outputs by name and the solve's statistics (also kept as
        ``last_stats``). Inputs not given are zero (the solver's defaults)."""
        local = self.__dict__.get("_buffers")
        if local is None:
            local = self._buffers = threading.local()
        S = self.solver
        if not hasattr(local, "buffer"):
            local.buffer, local.eval = S.buffer()
            local.out = [np.empty(S.numel_out(i)) for i in range(S.n_out())]
            for i, out in enumerate(local.out):
                local.buffer.set_res(i, memoryview(out))
        args = [np.ascontiguousarray(inputs.get(name, np.zeros(S.numel_in(i))), dtype=float)
                for i, name in enumerate(S.name_in())]  # fmt: skip
        for i, a in enumerate(args):
            local.buffer.set_arg(i, memoryview(a))
        local.eval()
        # the buffer's memory counts calls and times over all its solves: this solve's share
        totals, before = local.buffer.stats(), getattr(local, "totals", {})
        local.stats = {k: v - before.get(k, 0) if k.startswith(_COUNTERS) else v
                       for k, v in totals.items()}  # fmt: skip
        local.totals = totals
        return {name: out.copy() for name, out in zip(S.name_out(), local.out, strict=True)}, (
            local.stats
        )

    @property
    def last_stats(self) -> dict:
        """Ipopt's statistics of this thread's last :meth:`solve` (timings per callback)."""
        return self._buffers.stats

    def __getstate__(self) -> dict:
        """Pickled without the solver's per-thread buffers (rebuilt on the next solve)."""
        state = dict(self.__dict__)
        state.pop("_buffers", None)
        return state

    def reduced_hessian_eigenvalues(
        self, Q: np.ndarray, lam_g: np.ndarray | None = None, active_tol: float = 1e-7
    ) -> np.ndarray:
        """Eigenvalues of the Lagrangian's Hessian on the tangent space of the active constraints
        (equalities, and inequalities within ``active_tol`` of a bound) at positions Q (nodes, nq):
        all positive at a strict local minimum. Without ``lam_g`` (Ipopt's multipliers) the
        multipliers are the least-squares fit of the stationarity condition at Q, so that points
        that are stationary only up to discretisation (a continuous solution sampled on the grid)
        can be classified too."""
        import scipy.linalg

        if not hasattr(self, "_second_order"):
            x = ca.MX.sym("x", self.n_variables)
            p = ca.MX.sym("p", self.x_ref.size)
            lam = ca.MX.sym("lam", self.lbg.size)
            f, g = self.evaluate_fn(x, p)
            self._second_order = ca.Function(
                "second_order", [x, p, lam],
                [g, ca.gradient(f, x), ca.jacobian(g, x), ca.hessian(f + ca.dot(lam, g), x)[0]],
            )  # fmt: skip
        x = self.variables(Q)
        p = self.x_ref.reshape(-1, order="F")
        zero = np.zeros(self.lbg.size)
        g, grad, A, _ = (np.asarray(v) for v in self._second_order(x, p, zero))
        g = g.ravel()
        active = (np.abs(g - self.lbg) < active_tol) | (np.abs(g - self.ubg) < active_tol)
        rows = [A[active]]
        bounds = (np.abs(x - self.lbx) < active_tol) | (np.abs(x - self.ubx) < active_tol)
        if bounds.any():
            rows.append(np.eye(len(x))[bounds])
        C = np.vstack(rows)
        if lam_g is None:
            lam_g = np.zeros(self.lbg.size)
            lam_g[active] = np.linalg.lstsq(A[active].T, -grad.ravel(), rcond=None)[0]
        H = np.asarray(self._second_order(x, p, lam_g)[3])
        Z = scipy.linalg.null_space(C)
        return np.linalg.eigvalsh(Z.T @ H @ Z)
