"""The free-timing transcription: the duration fixed, the path parameter free at every node.

:class:`TimedTranscription` is the :class:`~ikopt.transcription.nlp.Transcription` of a problem
with one more decision variable per node, the path parameter s_k (the problem's
:class:`~ikopt.problem.timing.FreeTiming`). The task's reference at node k is no longer the
given x_ref(t_k) but the path's value p(s_k) (:class:`~ikopt.task.path.GeometricPath`, a CasADi
function of s with exact derivatives), composed into the tracking rows e(q_k, p(s_k)) = 0.
Costs and path constraints do not see s (they depend on the joints alone), so the per-node
function is the fixed law's; the objective is minimised over the redundancy and the timing
together.

Variables: positions, the lifted clips' slacks (as in the parent), then s_0..s_N. Bounds:
0 <= s_k <= L, s_0 = 0 and s_N = L (the path's ends), s_{N-1} = L for a rest at the end.
Every timing quantity is a node variable of the parent's node function, linear in s like the
joints' differences: s_k, the path speed r_k = (s_k - s_{k-1}) / dt and the path acceleration
(r_k - r_{k-1}) / dt (:meth:`TimedTranscription._node_timing_maps`; r_0 = 0 at a rest start,
r_N for a cyclic problem, else r_1). Its path rows: r_k >= 0 (monotone; <= max_speed when
given) and, with max_acceleration, |(r_k - r_{k-1}) / dt| <= max_acceleration, k = 1..N (node
0's rows are constant zeros).

Derivatives: both of the parent's modes apply, since everything stays per node. With the
"structured" default, one solve on the Panda pose line (40 intervals) took 0.21-0.27 s against
2.3 s with "casadi" (the same optimum to 1e-15 relative; the first build compiles the node
function, 8.8 s, then it comes from the cache in 0.4 s).
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ikopt.costs import Cost
from ikopt.errors import ProblemError
from ikopt.problem.problem import InitialKind, Problem
from ikopt.problem.timing import FreeTiming, path_rates
from ikopt.task.path import GeometricPath
from ikopt.transcription.nlp import IpoptOptions, Transcription


class TimedTranscription(Transcription):
    """The NLP of ``problem`` with free timing (module docstring); ``timing`` overrides the
    problem's own (a :class:`FreeTiming`)."""

    def __init__(
        self,
        problem: Problem,
        intervals: int,
        cost: Cost | None = None,
        extra: Sequence[Cost] = (),
        options: IpoptOptions | None = None,
        timing: FreeTiming | None = None,
    ) -> None:
        timing = problem.timing if timing is None else timing
        if not isinstance(timing, FreeTiming):
            raise ProblemError(problem.where, "timing", timing, "a timed transcription needs "
                               "FreeTiming(...)")  # fmt: skip
        self.timing = timing
        self.path = GeometricPath(problem.task)
        cyclic = problem.initial.kind is InitialKind.CYCLIC
        self.rest = timing.at_rest(cyclic)
        if cyclic and self.rest:
            raise ProblemError(problem.where, "timing.rest", True,
                               "a cyclic problem has no ends to rest at")  # fmt: skip
        super().__init__(problem, intervals, cost=cost, extra=extra,
                         options=options or IpoptOptions())  # fmt: skip
        self.fixed_timing = self.fixed_law()

    # -- the decision vector ---------------------------------------------------------------------
    @property
    def n_base(self) -> int:
        """Positions and slacks: the parent's decision variables."""
        return super().n_variables

    @property
    def n_variables(self) -> int:
        return self.n_base + self.nodes

    def fixed_law(self) -> np.ndarray:
        """The task's own law on the grid, s(t_k) (nodes,), made feasible for the bounds: s_N = L,
        and s_{N-1} = L at a rest end (the smooth profile's is L - O(dt^4) there)."""
        s = self.path.fixed_law(self.t)[0].copy()
        s[0], s[-1] = 0.0, self.path.length
        if self.rest:
            s[-2] = self.path.length
        return s

    def variables(self, Q: np.ndarray, timing: np.ndarray | None = None) -> np.ndarray:
        """Decision vector from positions Q (nodes, nq) [rad] and path parameters ``timing``
        (nodes,) (None: the task's own law, :meth:`fixed_law`)."""
        s = self.fixed_law() if timing is None else np.asarray(timing, dtype=float).reshape(-1)
        if s.shape != (self.nodes,):
            raise ValueError(f"timing: expected {self.nodes} path parameters, got {s.shape}")
        return np.concatenate([super().variables(Q), s])

    def path_parameters(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, dtype=float).reshape(-1)[self.n_base : self.n_base + self.nodes].copy()

    # -- the NLP: the parent's node hooks ----------------------------------------------------------
    def _node_timing_symbols(self) -> list:
        return [ca.SX.sym("path_s"), ca.SX.sym("path_rate"), ca.SX.sym("path_acceleration")]

    def _node_reference(self, xr, timing_in):
        return self.path.function(timing_in[0])  # p(s_k): the given x_ref is not used

    def _node_timing_rows(self, timing_in) -> list:
        rows = [timing_in[1]]
        if self.timing.max_acceleration is not None:
            rows.append(timing_in[2])
        return rows

    def _node_timing_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        speed, acc = self.timing.max_speed, self.timing.max_acceleration
        lo, hi = [0.0], [np.inf if speed is None else speed]
        if acc is not None:
            lo.append(-acc)
            hi.append(acc)
        return np.array(lo), np.array(hi)

    def _node_timing_maps(self) -> list[np.ndarray]:
        """s_k, the rate r_k and the acceleration (r_k - r_{k-1}) / dt per node as linear maps
        of s (nodes x nodes); node 0's rate and acceleration rows are zero (its rate is r_1's,
        r_N's or 0, constrained at that node already)."""
        N = self.nodes
        S = np.eye(N)
        R = np.column_stack([self.rates(S[:, j]) for j in range(N)])
        A = np.zeros((N, N))
        A[1:] = (R[1:] - R[:-1]) / self.dt
        R[0] = 0.0
        return [S, R, A]

    def _node_timing_inputs(self, x) -> list:
        s = x[self.n_base : self.n_base + self.nodes]
        return [ca.mtimes(ca.DM(sp.csr_matrix(M)), s).T for M in self._node_timing_maps()]

    def rates(self, s):
        """Path speed r (nodes,) of path parameters s (numpy or CasADi column)
        (:func:`~ikopt.problem.timing.path_rates`; at rest at the start when the timing or the
        problem's qd(0) = 0 says so)."""
        rest_start = self.rest or self.problem.initial.zero_velocity
        return path_rates(s, self.dt, self.cyclic, rest_start)

    def _bounds(self) -> None:
        super()._bounds()
        L, N = self.path.length, self.nodes
        lo, hi = np.zeros(N), np.full(N, L)
        hi[0] = 0.0
        lo[-1] = L
        if self.rest:
            lo[-2] = L
        self.lbx = np.concatenate([self.lbx, lo])
        self.ubx = np.concatenate([self.ubx, hi])

    def objective(self, Q: np.ndarray, timing: np.ndarray | None = None) -> float:
        """The transcribed objective at positions Q (nodes, nq) (it does not depend on the
        timing, which only moves the reference)."""
        f, _ = self.evaluate_fn(self.variables(Q, timing), self.x_ref.reshape(-1, order="F"))
        return float(f)

    def describe_timing(self, s: np.ndarray) -> dict:
        """The timing of a solution's path parameters s (nodes,): node times [s], s, its rate and
        acceleration (backward differences), the duration T [s], the parameter's unit."""
        s = np.asarray(s, dtype=float)
        r = self.rates(s)
        acc = np.concatenate([[(r[1] - r[0]) / self.dt], np.diff(r) / self.dt])
        return {
            "kind": "free",
            "duration_s": float(self.problem.task.duration),
            "path_length": self.path.length,
            "parameter_unit": self.path.unit,
            "t_s": self.t.tolist(),
            "s": s.tolist(),
            "rate": r.tolist(),
            "acceleration": acc.tolist(),
            "rest": self.rest,
            "max_speed": self.timing.max_speed,
            "max_acceleration": self.timing.max_acceleration,
        }
