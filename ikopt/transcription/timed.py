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

A free duration (``FreeTiming(duration="free")``) adds one variable, T [s], after the s_k: the
parent's grid over the task's duration T0 is the normalised one (steps dt0 = T0 / N), and the
node function is rescaled by lambda = T / T0 (:meth:`TimedTranscription._node_function`): the
joint velocities it receives (backward differences of the positions over dt0) are divided by
lambda, the accelerations by lambda^2, so the costs and every limit see the motion at the step
T / N; the integrands are multiplied by lambda (the integral over T); the lifted clips' slacks
are read in units of the normalised step (s / lambda: the row s + dt0 p >= 0 and the w s / dt0
term stay exact). The objective is then lambda times the cost integrand ("cost"), T / W0 per node
with W0 the sum of the rectangle weights ("time": sum w_k T / W0 = T), or their sum with the
time weight ("cost_plus_time"); a bounded duration is the bound T <= max_duration. The path
speed and acceleration rows become r / lambda and a / lambda^2 with the same bounds, and the
joint-jerk rows (``max_jerk``) (qdd_central_k - qdd_k) / dt: the third difference
(q_{k+1} - 3 q_k + 3 q_{k-1} - q_{k-2}) / dt^3 at the interior nodes (the central scheme's
one-sided forms at the ends), within +-max_jerk. T >= 1e-3 T0 keeps lambda away from zero.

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
from ikopt.problem.timing import MAX_DURATION, FreeTiming, path_rates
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
        self.free_duration = timing.free_duration
        #: The normalised grid's duration T0 [s] (the task's): the free duration's first guess.
        self.nominal_duration = float(problem.task.duration)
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
        return self.n_base + self.nodes + int(self.free_duration)

    def duration_guess(self) -> float:
        """The first guess of a free duration [s]: the task's, within the bounds."""
        return float(np.clip(self.nominal_duration, *self.duration_bounds()))

    def duration_bounds(self) -> tuple[float, float]:
        """A free duration's bounds [s]: [1e-3 T0, max_duration (or a day)]."""
        hi = self.timing.max_duration or MAX_DURATION
        return min(1e-3 * self.nominal_duration, hi), hi

    def fixed_law(self) -> np.ndarray:
        """The task's own law on the grid, s(t_k) (nodes,), made feasible for the bounds: s_N = L,
        and s_{N-1} = L at a rest end (the smooth profile's is L - O(dt^4) there)."""
        s = self.path.fixed_law(self.t)[0].copy()
        s[0], s[-1] = 0.0, self.path.length
        if self.rest:
            s[-2] = self.path.length
        return s

    def variables(
        self, Q: np.ndarray, timing: np.ndarray | None = None, duration: float | None = None
    ) -> np.ndarray:
        """Decision vector from positions Q (nodes, nq) [rad], path parameters ``timing``
        (nodes,) (None: the task's own law, :meth:`fixed_law`) and, with a free duration, T
        [s] (None: :meth:`duration_guess`; the positions are read on the same nodes, so a
        guess at another T keeps its positions and only its speeds scale)."""
        s = self.fixed_law() if timing is None else np.asarray(timing, dtype=float).reshape(-1)
        if s.shape != (self.nodes,):
            raise ValueError(f"timing: expected {self.nodes} path parameters, got {s.shape}")
        if duration is None:
            duration = self._duration_guess
        T = [self.duration_guess() if duration is None else float(duration)]
        return np.concatenate([super().variables(Q), s, T if self.free_duration else []])

    def path_parameters(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, dtype=float).reshape(-1)[self.n_base : self.n_base + self.nodes].copy()

    def solved_duration(self, x: np.ndarray) -> float | None:
        return float(np.asarray(x).reshape(-1)[-1]) if self.free_duration else None

    def solve(self, Q0, extra_upper=None, bounds=None, timing=None, duration=None):
        """The parent's solve, with the guess of a free duration ``duration`` [s] (None:
        :meth:`duration_guess`)."""
        self._duration_guess = duration
        try:
            return super().solve(Q0, extra_upper, bounds, timing)
        finally:
            self._duration_guess = None

    _duration_guess: float | None = None

    # -- the NLP: the parent's node hooks ----------------------------------------------------------
    def _node_timing_symbols(self) -> list:
        names = ["path_s", "path_rate", "path_acceleration"]
        return [ca.SX.sym(n) for n in names + (["duration"] if self.free_duration else [])]

    def _node_reference(self, xr, timing_in):
        return self.path.function(timing_in[0])  # p(s_k): the given x_ref is not used

    def _scale(self, timing_in):
        """lambda = T / T0 of a free duration (1 with T fixed)."""
        return timing_in[3] / self.nominal_duration if self.free_duration else 1

    def _node_timing_rows(self, timing_in, joints) -> list:
        lam = self._scale(timing_in)
        rows = [timing_in[1] / lam]
        if self.timing.max_acceleration is not None:
            rows.append(timing_in[2] / lam**2)
        if self.timing.max_jerk is not None:
            _, qdd, _, qddc = joints  # already at the step T / N (:meth:`_node_function`)
            rows.append((qddc - qdd) / (lam * self.dt))
        return rows

    def _node_timing_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        speed, acc, jerk = self.timing.max_speed, self.timing.max_acceleration, self.timing.max_jerk
        lo, hi = [0.0], [np.inf if speed is None else speed]
        if acc is not None:
            lo.append(-acc)
            hi.append(acc)
        if jerk is not None:
            nv = self.problem.robot.nv
            lo += [-jerk] * nv
            hi += [jerk] * nv
        return np.array(lo), np.array(hi)

    def _node_function(self, fn: ca.Function) -> ca.Function:
        """With a free duration, ``fn`` at the step T / N and the objective of the timing's
        ``objective`` (module docstring); else ``fn``."""
        if not self.free_duration:
            return fn
        ins = [ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
        names = fn.name_in()
        lam = ins[names.index("duration")] / self.nominal_duration
        scaled = list(ins)
        for name, power in (("qd", 1), ("qdd", 2), ("qd_central", 1), ("qdd_central", 2)):
            i = names.index(name)
            scaled[i] = ins[i] / lam**power
        outs = fn(*scaled)
        objective = self.timing.objective
        keep = 0.0 if objective == "time" else 1.0
        weight = {"cost": 0.0, "time": 1.0}.get(objective, self.timing.time_weight)
        total = float(np.sum(self.weights))  # sum_k w_k T / total = T
        out_names = fn.name_out()
        new = []
        for name, out in zip(out_names, outs, strict=True):
            if name == "G":
                out = keep * lam * out + weight * ins[names.index("duration")] / total
            elif name == "G_central":
                out = keep * lam * out
            elif name.startswith("extra"):
                out = lam * out
            new.append(out)
        return ca.Function(fn.name(), ins, new, names, out_names)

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
        maps = [S, R, A]
        if self.free_duration:  # T: the last timing variable, the same at every node
            maps = [np.hstack([M, np.zeros((N, 1))]) for M in maps]
            maps.append(np.hstack([np.zeros((N, N)), np.ones((N, 1))]))
        return maps

    def _node_timing_inputs(self, x) -> list:
        s = x[self.n_base : self.n_variables]
        return [ca.mtimes(ca.DM(sp.csr_matrix(M)), s).T for M in self._node_timing_maps()]

    def rates(self, s, dt: float | None = None):
        """Path speed r (nodes,) of path parameters s (numpy or CasADi column) on steps ``dt``
        [s] (None: the normalised grid's) (:func:`~ikopt.problem.timing.path_rates`; at rest at
        the start when the timing or the problem's qd(0) = 0 says so)."""
        rest_start = self.rest or self.problem.initial.zero_velocity
        return path_rates(s, self.dt if dt is None else dt, self.cyclic, rest_start)

    def _bounds(self) -> None:
        super()._bounds()
        L, N = self.path.length, self.nodes
        lo, hi = np.zeros(N), np.full(N, L)
        hi[0] = 0.0
        lo[-1] = L
        if self.rest:
            lo[-2] = L
        if self.free_duration:
            T_lo, T_hi = self.duration_bounds()
            lo, hi = np.append(lo, T_lo), np.append(hi, T_hi)
        self.lbx = np.concatenate([self.lbx, lo])
        self.ubx = np.concatenate([self.ubx, hi])

    def objective(self, Q: np.ndarray, timing: np.ndarray | None = None) -> float:
        """The transcribed objective at positions Q (nodes, nq) (it does not depend on the
        timing, which only moves the reference)."""
        f, _ = self.evaluate_fn(self.variables(Q, timing), self.x_ref.reshape(-1, order="F"))
        return float(f)

    def describe_timing(self, s: np.ndarray, duration: float | None = None) -> dict:
        """The timing of a solution's path parameters s (nodes,) over ``duration`` [s] (None:
        the task's): node times [s], s, its rate and acceleration (backward differences), the
        duration T [s], the parameter's unit, the duration mode and objective."""
        s = np.asarray(s, dtype=float)
        t = self.times(duration)
        dt = float(t[1] - t[0])
        r = self.rates(s, dt)
        acc = np.concatenate([[(r[1] - r[0]) / dt], np.diff(r) / dt])
        return {
            "kind": "free",
            "duration_s": float(t[-1]),
            "mode": self.timing.mode,
            "objective": self.timing.objective,
            "max_duration_s": self.timing.max_duration,
            "max_jerk": self.timing.max_jerk,
            "path_length": self.path.length,
            "parameter_unit": self.path.unit,
            "t_s": t.tolist(),
            "s": s.tolist(),
            "rate": r.tolist(),
            "acceleration": acc.tolist(),
            "rest": self.rest,
            "max_speed": self.timing.max_speed,
            "max_acceleration": self.timing.max_acceleration,
        }
