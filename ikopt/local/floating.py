"""Local methods on a free-floating arm with a conserved momentum (thesis §5.5): a batched runner with the
same logs, integrals and stop rules as :func:`ikopt.local.engine.run_batch`.

Methods (:data:`FLOATING_METHODS`), all holding the base attitude (target attitude rate zero):

* ``lsv_attitude``: LSV on the attitude-constrained Jacobian [J*; W] over the arm joints
  (eq. 5-16; square for a planar 3-joint arm, so qd = A^-1 [v; 0]); the reaction wheel is locked;
* ``lse_attitude``: LSE (eq. 5-4) at acceleration level on the same Jacobian, minimising the
  arm's joint-torque norm ||H* qdd + n*|| subject to A qdd = [a; 0] - dA/dt qd (with a square A
  there is no freedom left and it follows the same motion as LSV, §5.5.3); wheel locked;
* ``lmke_wheel``: LMKE (eq. 5-1) on the reaction-wheel-augmented Jacobian (eq. 5-17), weighted by
  the generalised inertia H* of the actuated joints, so it minimises the whole system's kinetic
  energy 1/2 qd_m^T H* qd_m at each step.

Stepping (Euler, eq. 3-19, explicit): node k holds the configuration q_k (all nq coordinates,
base included) and the actuated joint velocities u_k; its full velocity is
qd_k = [G(q_k) u_k + b(q_k); u_k] (the base velocity of eq. 3-25 with the conserved momentum h_0
on its right-hand side, evaluated at q_k, so the system's linear and angular momentum is h_0 at
every node; b = 0 for zero momentum) and q_{k+1} = q_k (+) dt qd_k. The momentum's drift
c = [J_b b; Jw_b b] is taken out of the task and attitude rates the joints must give.
Velocity-level methods resolve u_k at q_k from the reference chord
(x_ref(t_{k+1}) - x_ref(t_k)) / dt + K e_k - c and attitude rate K e_att - c (zero open loop), so the
attitude row holds exactly on every step and the base attitude does not move; their node
accelerations are backward differences of u (node 0: the forward one). Acceleration-level LSE
resolves qdd_k at (q_k, u_k) with the exact drift term d/dt([J*; W] u + c) (CasADi), then
u_{k+1} = u_k + dt qdd_k; its attitude is held to second order in dt per step.

Logs: q, qd, qdd (full nq / nv, base included; the base accelerations are backward differences
of the base velocities, zero at node 0), tau (nv; zero on the base), series kinetic_energy (whole
system, 1/2 u^T H* u: with a nonzero momentum the motion's own, less the constant-free part
1/2 b^T H_b b the momentum carries) [J], power_total [W], tracking_error [m], torque_norm2 [N^2 m^2] (actuated joints,
reaction wheel included), total_energy (eq. 5-5 up to each node) [J], and the five indices of the
generalised Jacobian J* (eq. 3-26) over the joints the method drives, weighted by H* over them;
``extra`` holds constrained_manipulability (sqrt det(A A^T) of the method's Jacobian, eq. 5-16 /
5-17) and attitude_error [rad] per logged node, the method's name and its joints (velocity
indices). The joint-speed rule checks the arm joints; the reaction wheel's speed is logged, not
limited (ERRATA.md's 2 rad/s is a joint limit; reaction wheels spin far faster).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from ikopt.errors import ConfigError
from ikopt.local.engine import (
    BatchRun,
    EngineSettings,
    NodeMetrics,
    RuleKind,
    StopRecord,
    empty_logs,
    log_series,
    node_metrics,
    reference_samples,
)
from ikopt.local.indices import kinematic_indices
from ikopt.local.methods import LMKE, LSE, LSV, Level, LocalMethod
from ikopt.local.terms import Terms
from ikopt.model.floating import FloatingFunctions, build_floating_functions, conserved_momentum
from ikopt.model.robot import Robot
from ikopt.task.base import Task, common_task


@dataclass(frozen=True)
class FloatingMethod:
    """A local method on a floating arm: ``solver`` on [J*; W] over the arm joints, plus the
    reaction wheels when ``wheel``; without ``attitude`` on J* alone (the base attitude free)."""

    name: str
    solver: LocalMethod
    wheel: bool
    description: str
    attitude: bool = True


FLOATING_METHODS: dict[str, FloatingMethod] = {
    m.name: m
    for m in (
        FloatingMethod("lsv_attitude", LSV(), False, "LSV, attitude-constrained (eq. 5-16)"),
        FloatingMethod("lse_attitude", LSE(), False, "LSE, attitude-constrained (eq. 5-16)"),
        FloatingMethod("lmke_wheel", LMKE(), True, "LMKE with the reaction wheel (eq. 5-17)"),
    )
}


def floating_method(name: str) -> FloatingMethod:
    """The floating method called ``name`` (ConfigError naming the known ones otherwise)."""
    if name not in FLOATING_METHODS:
        known = ", ".join(FLOATING_METHODS)
        raise ConfigError("run_floating_batch", "method", name, f"unknown (known: {known})")
    return FLOATING_METHODS[name]


class _Mapped:
    """A CasADi function mapped over L rows, evaluated from and into C-ordered numpy arrays."""

    def __init__(self, fn: ca.Function, rows: int, threads: int) -> None:
        mapped = fn if rows == 1 else fn.map(rows, "thread" if threads > 1 else "serial", threads)
        self.shapes = [fn.size_out(i) for i in range(fn.n_out())]
        self.buffer, self.eval = mapped.buffer()
        self.rows = rows

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        L = self.rows
        args = [np.ascontiguousarray(a, dtype=float) for a in args]
        outs = [np.empty((L, r * c)) for r, c in self.shapes]
        for i, a in enumerate(args):
            self.buffer.set_arg(i, memoryview(a))
        for i, o in enumerate(outs):
            self.buffer.set_res(i, memoryview(o))
        self.eval()
        return [
            np.ascontiguousarray(o.reshape(L, c, r).transpose(0, 2, 1)) if c > 1 else o
            for o, (r, c) in zip(outs, self.shapes)
        ]


class _Evaluator:
    """Geometry and dynamics of the live rows; re-mapped when rows drop out."""

    def __init__(self, fns: FloatingFunctions, threads: int) -> None:
        self.fns, self.threads, self.rows = fns, threads, -1

    def _ensure(self, L: int) -> None:
        if self.rows != L:
            self.geometry = _Mapped(self.fns.geometry, L, self.threads)
            self.dynamics = _Mapped(self.fns.dynamics, L, self.threads)
            self.momentum = _Mapped(self.fns.momentum, L, self.threads)
            self.rows = L

    def geom(self, q):
        self._ensure(q.shape[0])
        return self.geometry(q)

    def drift(self, q):
        """b (L, nb) and c (L, m + r): the momentum's base velocity and its task rates."""
        self._ensure(q.shape[0])
        return self.momentum(q)

    def dyn(self, q, u):
        self._ensure(q.shape[0])
        return self.dynamics(q, u)


def _attitude_error(R0: np.ndarray, R: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """World-axis rotation error [rad] from R to R0 (small-angle: vee of skew(R0 R^T))."""
    E = R0 @ np.swapaxes(R, 1, 2)
    vee = 0.5 * np.stack(
        [E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], 1
    )
    return vee[:, rows]


@dataclass
class _Node:
    """One node of the live rows: q (L, nq), u (L, na), geometry outputs and the derived A."""

    q: np.ndarray
    u: np.ndarray
    x: np.ndarray
    A: np.ndarray  # (L, m + r, na) [J*; W]
    G: np.ndarray
    H: np.ndarray
    R: np.ndarray
    Jstar: np.ndarray
    b: np.ndarray  # (L, nb) the base velocity the momentum carries [m/s, rad/s]
    c: np.ndarray  # (L, m + r) its task velocity and attitude rate [m/s, rad/s]

    def qd_full(self, base, actuated, nv) -> np.ndarray:
        v = np.zeros((self.q.shape[0], nv))
        v[:, actuated] = self.u
        v[:, base] = (self.G @ self.u[..., None])[..., 0] + self.b
        return v

    def take(self, keep: np.ndarray) -> _Node:
        return _Node(*(getattr(self, f)[keep] for f in self.__dataclass_fields__))


def _checked_start(robot, method: FloatingMethod, tasks, q0, settings: EngineSettings):
    """The batch's start configurations q0 (B, nq) [m, rad] and step count N (of dt [s]), after
    checking the batch sizes, the dynamics the method and the rules need and the duration."""
    q0 = np.atleast_2d(np.asarray(q0, dtype=float))
    B, nq = q0.shape
    if nq != robot.nq:
        raise ValueError(f"q0 has {nq} columns, robot {robot.name} has nq = {robot.nq}")
    if len(tasks) != B:
        raise ValueError(f"{len(tasks)} tasks for {B} initial configurations")
    if not settings.dynamics and (
        method.solver.level is Level.ACCELERATION
        or any(r.kind is RuleKind.POWER for r in settings.rules)
    ):
        raise ValueError("acceleration-level methods and power rules need dynamics=True")
    T = max(task.duration for task in tasks)
    N = round(T / settings.dt)
    if N < 1:
        raise ValueError(f"duration {T} s is shorter than one step of {settings.dt} s")
    return q0, N


class _Scheme:
    """The stepping of one floating batch: ``method`` on [J*; W] over its joints ``cols``
    (indices into the actuated joints), the base attitude held at R0 (that of q0), the task
    references fetched ``chunk`` nodes at a time, step dt [s] and feedback gain K [1/s]."""

    chunk = 500

    def __init__(self, robot, method, space, fns, tasks, settings, N: int,
                 prediction=None) -> None:  # fmt: skip
        """The scheme for ``tasks`` in task space ``space`` over N steps, from ``fns``; with
        ``prediction`` (a :class:`~ikopt.local.predictive.PredictionSettings`), LSV with
        PMKE's or PMCI's predicted null-space task over the method's joints
        (:mod:`ikopt.local.floating_predictive`)."""
        split = fns.split
        self.method, self.level, self.split = method, method.solver.level, split
        self.space, self.tasks, self.settings, self.N = space, tasks, settings, N
        self.dt, self.gain = settings.dt, settings.feedback_gain
        self.nv, self.na = robot.nv, split.actuated.size
        self.base, self.actuated = split.base, split.actuated
        self.cols = np.arange(self.na) if method.wheel else split.arm
        self.r_all = split.attitude_rows.size
        # the attitude rows the method holds (none when the attitude is free)
        self.att_rows = split.attitude_rows if method.attitude else split.attitude_rows[:0]
        self.r_att = self.att_rows.size
        self.manifold = robot.nq != robot.nv
        self.model = robot.model
        self.friction = robot.friction[split.actuated] if settings.friction else np.zeros(self.na)
        self.ev = _Evaluator(fns, settings.threads)
        self.drifting = bool(np.any(conserved_momentum(robot)))  # else b = c = 0
        self.ref, self.ref_start = None, 0
        self.secondary = None
        if prediction is not None:
            from ikopt.local.floating_predictive import FloatingPredictiveSecondary

            self.secondary = FloatingPredictiveSecondary(robot, tasks, prediction, self.dt, fns,
                                                         self.cols, method.attitude)  # fmt: skip

    def integrate(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """q (+) dt qd on every row [m, rad]: q + dt qd, or Pinocchio's integration on the
        configuration manifold (a free-flyer base: its attitude on SO(3))."""
        if not self.manifold:
            return q + self.dt * qd
        return np.array([pin.integrate(self.model, a, self.dt * b) for a, b in zip(q, qd)])

    def hold_attitude(self, q0: np.ndarray) -> None:
        """Record R0, the base orientation of q0 that the methods hold."""
        self.R0 = self.ev.geom(q0)[5]

    def reference(self, k: int):
        """The reference window (value, velocity, acceleration, each (nodes, B, size)) holding
        node k, and k's index j in it; refetched when k leaves it."""
        chunk, N, dt = self.chunk, self.N, self.dt
        if self.ref is None or not (self.ref_start <= k < self.ref_start + chunk + 1):
            hi = min(k + chunk + 2, N + 2)
            self.ref = reference_samples(self.tasks, np.arange(k, hi) * dt)
            self.ref_start = k
        return self.ref, k - self.ref_start

    def node(self, k: int, q: np.ndarray, u: np.ndarray | None, rows: np.ndarray,
             u_prev: np.ndarray | None = None) -> _Node:  # fmt: skip
        """Node k of the batch trajectories ``rows`` at configurations q [m, rad]: geometry,
        A = [J*; W] and, unless given, the actuated velocities u [rad/s] resolved at q (from
        u_prev [rad/s], the velocities that reached q, zero at the start, with a secondary
        task)."""
        x, Jstar, W, G, H, R = self.ev.geom(q)
        W = W.reshape(len(q), self.r_all, self.na)[:, : self.r_att]
        A = np.concatenate([Jstar, W], axis=1)
        if self.drifting:  # the task rows and the attitude rows the method holds
            b, c = self.ev.drift(q)
            c = c[:, : A.shape[1]]
        else:
            b, c = np.zeros((len(q), self.base.size)), np.zeros((len(q), A.shape[1]))
        G = G.reshape(len(q), self.base.size, self.na)
        if u is None:  # velocity level (or the LSE start): resolve u at q_k
            u = self._resolve_velocity(k, q, x, A, H, R, rows, c, u_prev)
        return _Node(q=q, u=u, x=x, A=A, G=G, H=H, R=R, Jstar=Jstar, b=b, c=c)

    def _resolve_velocity(self, k, q, x, A, H, R, rows, c, u_prev=None) -> np.ndarray:
        """Velocity level: u_k [rad/s] from the reference chord (x_ref(t_k+1) (-) x_ref(t_k)) /
        dt + K e (the reference velocity at the last node, and at LSE's start, where the
        minimum-norm solution is taken) and attitude rate K e_att [rad/s], less the momentum's
        drift c [m/s, rad/s]; plus the secondary task's null-space velocities, if any."""
        diff, dt, gain, level = self.space.difference, self.dt, self.gain, self.level
        (X, Xd, _), j = self.reference(k)
        x_ref = X[j][rows]
        v = diff(x_ref, X[j + 1][rows]) / dt if k < self.N else Xd[j][rows]
        if level is Level.ACCELERATION:
            v = Xd[j][rows]  # LSE starts on the task's initial velocity, minimum norm
        e_att = _attitude_error(self.R0[rows], R, self.att_rows)
        w = np.concatenate([v + gain * diff(x, x_ref), gain * e_att], axis=1) - c
        cols = self.cols
        sub = Terms(x=x, J=A[:, :, cols], Jdqd=None, M=H[:, cols][:, :, cols], n=None)
        solver = self.method.solver if level is Level.VELOCITY else LSV()
        qd0 = None
        if self.secondary is not None and level is Level.VELOCITY:
            u_prev = np.zeros((len(q), self.na)) if u_prev is None else u_prev
            qd0 = self.secondary.velocities(k, k * dt, q, u_prev, rows)
        u = np.zeros((len(q), self.na))
        u[:, cols] = solver.joint_velocity(sub, w, qd0)
        return u

    def advance(self, k, cur: _Node, qd_full, dyn, rows, u_prev, ref, j):
        """Node k's actuated accelerations qdd_m [rad/s^2] and node k+1 (None at k = N), from
        node k's full velocity qd_full [m/s, rad/s] and the reference window ``ref`` (index j)."""
        if self.level is Level.VELOCITY:
            return self._velocity_advance(k, cur, qd_full, rows, u_prev)
        return self._acceleration_advance(k, cur, qd_full, dyn, rows, ref, j)

    def _velocity_advance(self, k, cur: _Node, qd_full, rows, u_prev):
        """Velocity level: node k+1 at q_k + dt qd_k with its u resolved there; qdd_m is the
        backward difference of u [rad/s^2] (node 0: the forward one; zero for one node)."""
        dt = self.dt
        nxt = None
        if k < self.N:
            nxt = self.node(k + 1, self.integrate(cur.q, qd_full), None, rows, u_prev=cur.u)
        if k > 0:
            qdd_m = (cur.u - u_prev) / dt
        elif nxt is not None:
            qdd_m = (nxt.u - cur.u) / dt
        else:
            qdd_m = np.zeros((len(rows), self.na))
        return qdd_m, nxt

    def _acceleration_advance(self, k, cur: _Node, qd_full, dyn, rows, ref, j):
        """Acceleration level (LSE): resolve a = xdd_ref + 2K (xd_ref - A u) + K^2 [e; e_att]
        - d/dt(A) u (attitude rows: rate and acceleration zero) into qdd_m [rad/s^2]; node k+1
        at q_k + dt qd_k with u_k+1 = u_k + dt qdd_m."""
        (X, Xd, Xdd), gain, cols, L = ref, self.gain, self.cols, len(rows)
        nstar, drift = dyn
        drift = drift[:, : cur.A.shape[1]]  # the rows of the attitude the method holds
        e = self.space.difference(cur.x, X[j][rows])
        e_att = _attitude_error(self.R0[rows], cur.R, self.att_rows)
        vel = np.concatenate([Xd[j][rows], np.zeros((L, self.r_att))], axis=1)
        acc = np.concatenate([Xdd[j][rows], np.zeros((L, self.r_att))], axis=1)
        Au = (cur.A @ cur.u[..., None])[..., 0] + cur.c  # the task and attitude rates
        a = acc + 2 * gain * (vel - Au) + gain**2 * np.concatenate([e, e_att], 1) - drift
        sub = Terms(x=cur.x, J=cur.A[:, :, cols], Jdqd=drift, M=cur.H[:, cols][:, :, cols],
                    n=nstar[:, cols])  # fmt: skip
        qdd_m = np.zeros((L, self.na))
        qdd_m[:, cols] = self.method.solver.joint_acceleration(sub, cur.u[:, cols], a)
        nxt = None
        if k < self.N:
            nxt = self.node(k + 1, self.integrate(cur.q, qd_full), cur.u + self.dt * qdd_m, rows)
        return qdd_m, nxt

    def full_acceleration(self, k, qdd_m, qd_full, qd_prev, rows) -> np.ndarray:
        """Node k's full accelerations (L, nv) [m/s^2, rad/s^2]: qdd_m on the actuated joints,
        backward differences of the base velocities (zero at node 0); stores qd_full into
        ``qd_prev`` for the next node."""
        base = self.base
        qdd_full = np.zeros((len(rows), self.nv))
        qdd_full[:, self.actuated] = qdd_m
        if k > 0:
            qdd_full[:, base] = (qd_full[:, base] - qd_prev[rows][:, base]) / self.dt
        qd_prev[rows] = qd_full
        return qdd_full

    def log_geometry(self, series, extra_series, jj, cur: _Node, ok, rows) -> None:
        """Log column jj's geometry for the finite live rows ``ok``: the five indices of J* over
        ``cols`` weighted by H* (with ``settings.indices``), the constrained manipulability
        sqrt det(A A^T) and the attitude error [rad]."""
        if not ok.any():
            return
        lo, cols = rows[ok], self.cols
        if self.settings.indices:
            idx = kinematic_indices(cur.Jstar[ok][:, :, cols], cur.H[ok][:, cols][:, :, cols])
            for name, value in idx.items():
                series[name][lo, jj] = value
        Ac = cur.A[ok][:, :, cols]
        gram = Ac @ np.swapaxes(Ac, 1, 2)
        extra_series["constrained_manipulability"][lo, jj] = np.sqrt(
            np.clip(np.linalg.det(gram), 0.0, None)
        )
        extra_series["attitude_error"][lo, jj] = np.linalg.norm(
            _attitude_error(self.R0[lo], cur.R[ok], self.split.attitude_rows), axis=1
        )


def _integrate(integrals, live, rows, dt: float, m: NodeMetrics, E_prev, k: int) -> None:
    """Add node k's rectangle dt [s] to the integrals of the ``live`` rows (trajectories
    ``rows``): kinetic energy [J s], squared torque norm [N^2 m^2 s], time [s] and, after node 0,
    the total energy |E_k - E_k-1| [J]; stores this node's energies into ``E_prev``."""
    lr, E = rows[live], m.energy
    integrals["kinetic_energy_integral"][lr] += dt * E[live]
    integrals["torque_integral"][lr] += dt * np.sum(m.tau[live] ** 2, axis=1)
    integrals["time"][lr] += dt
    if k > 0:
        integrals["total_energy"][lr] += np.abs(E[live] - E_prev[lr])
    E_prev[rows] = E


def _log_node(logs, series, integrals, jj, live, rows, cur, qd_full, qdd_full, m, actuated):
    """Log column jj for the ``live`` rows (trajectories ``rows``): q [m, rad], qd, qdd (base
    included), tau (nv, zero on the base) [N m], the SERIES and the running total energy [J]."""
    q_log, qd_log, qdd_log, tau_log = logs
    lr = rows[live]
    q_log[lr, jj], qd_log[lr, jj] = cur.q[live], qd_full[live]
    tau = np.zeros(qd_full.shape)
    tau[:, actuated] = m.tau
    qdd_log[lr, jj], tau_log[lr, jj] = qdd_full[live], tau[live]
    log_series(series, lr, jj, m.energy[live], m.power.sum(axis=1)[live], m.error[live],
               np.sum(m.tau**2, axis=1)[live], integrals["total_energy"][lr])  # fmt: skip


def _march(s: _Scheme, q0, logs, series, extra_series, integrals, record: StopRecord, progress):
    """The time loop over nodes k = 0..N at t_k = k dt [s] on the live rows: accelerations of
    node k and node k+1, node metrics, stop rules, integrals and logs of node k; stopped rows
    drop out (the evaluator is re-mapped on the rows left)."""
    settings, N, dt, every = s.settings, s.N, s.dt, max(1, s.settings.log_every)
    t_all = np.arange(N + 1) * dt
    B = len(q0)
    ends = np.array([round(task.duration / dt) for task in s.tasks])
    E_prev, qd_prev = np.full(B, np.nan), np.full((B, s.nv), np.nan)
    rows = np.arange(B)  # the live rows, into the batch
    s.hold_attitude(q0)
    cur, u_prev = s.node(0, q0.copy(), None, rows), None
    for k in range(N + 1):
        ref, j = s.reference(k)
        qd_full = cur.qd_full(s.base, s.actuated, s.nv)
        dyn = s.ev.dyn(cur.q, cur.u) if settings.dynamics else None
        qdd_m, nxt = s.advance(k, cur, qd_full, dyn, rows, u_prev, ref, j)
        m = node_metrics(s.space, cur.x, ref[0][j][rows], cur.H, None if dyn is None else dyn[0],
                         s.friction, cur.u, qdd_m, settings.dynamics)  # fmt: skip
        finite = m.finite(cur.q, cur.u, settings.dynamics)
        live = np.ones(len(rows), dtype=bool)
        record.apply_rules(settings.rules, m.rule_values(cur.u[:, s.split.arm]), finite, live,
                           rows, k, float(t_all[k]))  # fmt: skip
        _integrate(integrals, live, rows, dt, m, E_prev, k)
        qdd_full = s.full_acceleration(k, qdd_m, qd_full, qd_prev, rows)
        if k % every == 0 and live.any():
            _log_node(logs, series, integrals, k // every, live, rows, cur, qd_full, qdd_full, m,
                      s.actuated)  # fmt: skip
            s.log_geometry(series, extra_series, k // every, cur, live & finite, rows)
        record.end_tasks(live, rows, ends, k)
        if progress is not None and (k % s.chunk == 0 or k == N):
            progress(k, N)
        if not live.any() or k == N:
            break
        u_prev = cur.u[live]
        rows = rows[live]
        cur = nxt.take(live)


def run_floating_batch(
    robot: Robot,
    method_name: str | None,
    tasks: list[Task],
    q0: np.ndarray,
    settings: EngineSettings | None = None,
    progress=None,
    method: FloatingMethod | None = None,
    prediction=None,
) -> BatchRun:
    """Run the floating method ``method_name`` (or ``method``, one not in the registry) on every
    task from the matching row of ``q0`` (B, nq) [m, rad] at the robot's momentum, holding the base
    attitude of q0 (unless the method leaves it free). ``progress(done, total)`` is called every
    500 nodes. With ``prediction`` (:class:`~ikopt.local.predictive.PredictionSettings`, an
    LSV method), PMKE or PMCI: the prediction's null-space task (its secondary in
    ``extra["secondary"]``). See the module docstring for the scheme and the logs."""
    method = method or floating_method(method_name)
    settings = settings or EngineSettings()
    space = common_task(tasks)
    fns = build_floating_functions(robot, space)  # ModelError for a fixed base
    q0, N = _checked_start(robot, method, tasks, q0, settings)
    B, nq = q0.shape
    if prediction is not None and not isinstance(method.solver, LSV):
        raise ValueError(f"a prediction needs LSV's null space, not {method.solver.name}")
    scheme = _Scheme(robot, method, space, fns, tasks, settings, N, prediction)
    logged = np.arange(0, N + 1, max(1, settings.log_every))
    logs, series, integrals = empty_logs(B, len(logged), nq, robot.nv, settings.indices)
    extra_series = {s: np.full((B, len(logged)), np.nan) for s in ("constrained_manipulability",
                                                                   "attitude_error")}  # fmt: skip
    record = StopRecord.start(B, N)
    _march(scheme, q0, logs, series, extra_series, integrals, record, progress)
    if progress is not None:
        progress(N, N)
    q_log, qd_log, qdd_log, tau_log = logs
    extra = {**extra_series, "method": method.name, "joints": scheme.actuated[scheme.cols]}
    if scheme.secondary is not None:
        extra["secondary"] = scheme.secondary
    return BatchRun(
        t=(np.arange(N + 1) * settings.dt)[logged], q=q_log, qd=qd_log, qdd=qdd_log,
        tau=tau_log, series=series, integrals=integrals, fired=record.fired,
        singular=record.singular, nodes=record.nodes, dt=settings.dt, extra=extra,
    )  # fmt: skip
