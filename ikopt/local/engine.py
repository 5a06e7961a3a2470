"""The batched stepping engine: B task trajectories, one local method, Euler integration
(eq. 3-19) at a fixed step, optional closed-loop error feedback, per-node metrics, integrals and
stop rules. Running B trajectories together gives the same numbers as running them one by one.

Step k (k = 1..N) goes from node k-1 to node k. With the task's tangent-space difference
``(-)`` (:mod:`ikopt.task`; a plain subtraction for positions) and e = x_ref(t_{k-1}) (-) x(q_{k-1}),
the way back to the reference:

* velocity-level methods resolve v = (x_ref(t_k) (-) x_ref(t_{k-1})) / dt + K e into qd_k, then
  q_k = q_{k-1} + dt qd_k (open loop for K = 0; the reference chord makes the scheme exact on
  straight segments to first order);
* the initial velocity qd_0 realises the task's initial velocity (the method's own solution, or
  the minimum-norm one for acceleration-level methods), zero on rest-to-rest tasks;
* acceleration-level methods resolve a = xdd_ref + 2K (xd_ref - J qd) + K^2 e - Jdot qd (all at
  t_{k-1}) into qdd_k, then qd_k = qd_{k-1} + dt qdd_k and q_k = q_{k-1} + dt qd_k.

With ``settings.avoidance`` and a scene, a velocity-level step adds the null-space push away from
the nearest obstacle (:mod:`ikopt.local.avoidance`) to qd_k; the rule ``collision`` compares the
penetration depth -min_k d_k(q) [m] of the scene's rows at each node with its threshold (0: a
negative row fires it; the rows are conservative within the scene's tolerance for ball chains).

Node velocities are thus the backward differences of the positions and node accelerations those
of the velocities (with qdd_0 = qdd_1), as in :mod:`ikopt.transcription.differences`; integrals
are rectangle sums over the nodes a trajectory completed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ikopt.errors import ModelError
from ikopt.local.indices import INDEX_NAMES, kinematic_indices
from ikopt.local.methods import LSV, Level, LocalMethod, WeightedPseudoinverse
from ikopt.local.terms import BatchTerms
from ikopt.model.robot import Robot
from ikopt.task.base import Task, common_task


class RuleKind(Enum):
    POWER = "power"  # max_i |tau_i qd_i| above threshold [W]
    JOINT_SPEED = "joint_speed"  # max_i |qd_i| above threshold [rad/s]
    TRACKING_ERROR = "tracking_error"  # the task's tracking norm above threshold [m]
    SOLVER = "solver"  # a non-finite state or a singular linear system (always on)
    COLLISION = "collision"  # penetration depth -min(d) above threshold [m] (d: scene rows)


@dataclass(frozen=True)
class StopRule:
    """When ``kind``'s quantity exceeds ``threshold``, the trajectory is classified singular
    (if ``singular``) and, if ``stop``, ends at that node."""

    kind: RuleKind
    threshold: float
    stop: bool = True
    singular: bool = True


#: Thesis §6.3.3: a trajectory is singular when any instant's power exceeds 100 W.
SINGULARITY_RULES = (StopRule(RuleKind.POWER, 100.0),)
#: ERRATA.md, chapter 5: a workspace line ends at joint speed > 2 rad/s or error > 0.03 m.
WORKSPACE_RULES = (
    StopRule(RuleKind.JOINT_SPEED, 2.0, singular=False),
    StopRule(RuleKind.TRACKING_ERROR, 0.03, singular=False),
)

_MIN_NORM = LSV()

SERIES = ("kinetic_energy", "power_total", "tracking_error", "torque_norm2")


@dataclass(frozen=True)
class EngineSettings:
    """dt [s]; feedback_gain K [1/s]; log_every: keep every k-th node in the logs; indices:
    compute the five kinematic indices per node; friction: add the robot's viscous friction to
    the torques; threads: CasADi map threads; dynamics: compute M, n and Jdot qd (without them,
    for kinematic velocity-level methods such as the weighted pseudoinverse, energies and torques
    are not logged); avoidance: the null-space obstacle avoidance of velocity-level methods
    (:class:`ikopt.local.avoidance.AvoidanceSettings`: gain [1/s], activation distance [m];
    needs a scene); compiled: the per-configuration terms compiled to C through the cache
    (:func:`ikopt.model.cache.compiled`, interpreted when that is not possible);
    compiled_march: the whole time loop compiled, 500 steps per call
    (:mod:`ikopt.local.compiled_march`; the same numbers within 1e-12; batches it cannot run,
    e.g. with a secondary task or a scene, step as before)."""

    dt: float = 0.001
    feedback_gain: float = 0.0
    rules: tuple[StopRule, ...] = SINGULARITY_RULES
    log_every: int = 1
    indices: bool = True
    friction: bool = False
    threads: int = 1
    dynamics: bool = True
    avoidance: object = None  # AvoidanceSettings (ikopt.local.avoidance) or None: off
    compiled: bool = False
    compiled_march: bool = False


@dataclass
class BatchRun:
    """Logs (B, K) or (B, K, n) at times ``t`` (K,), integrals (B,), and per trajectory the rule
    that fired first (or None), when [s], and how many nodes completed (``nodes``). ``series``
    holds SERIES, the running total energy ``total_energy`` (eq. 5-5 up to each node) [J] and,
    with ``indices``, the five kinematic indices."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    series: dict[str, np.ndarray]
    integrals: dict[str, np.ndarray]
    fired: list[tuple[RuleKind, float] | None]
    singular: np.ndarray
    nodes: np.ndarray
    dt: float
    extra: dict = field(default_factory=dict)


def reference_samples(tasks: list[Task], t: np.ndarray):
    """Reference value, velocity and acceleration of every task at times t: arrays
    (len(t), B, size)."""
    unique: dict[int, object] = {}
    for task in tasks:
        if id(task) not in unique:
            unique[id(task)] = task.reference(t)
    keys = ("value", "velocity", "acceleration")
    if len(unique) == 1:  # one task for the whole batch: broadcast, no copies
        s = next(iter(unique.values()))
        B = len(tasks)
        return tuple(
            np.broadcast_to(getattr(s, k)[:, None, :], (len(t), B, getattr(s, k).shape[1]))
            for k in keys
        )
    samples = [unique[id(task)] for task in tasks]
    return tuple(np.stack([getattr(s, k) for s in samples], axis=1) for k in keys)


def empty_logs(B: int, K: int, nq: int, nv: int, indices: bool):
    """NaN-filled logs of B trajectories at K nodes: (q, qd, qdd, tau) arrays, the per-node
    ``series`` (SERIES, the running total energy and, with ``indices``, the five indices) and
    zeroed ``integrals``."""
    arrays = tuple(np.full((B, K, size), np.nan) for size in (nq, nv, nv, nv))
    names = SERIES + ("total_energy",) + (INDEX_NAMES if indices else ())
    series = {name: np.full((B, K), np.nan) for name in names}
    integrals = {
        name: np.zeros(B)
        for name in ("kinetic_energy_integral", "torque_integral", "total_energy", "time")
    }
    return arrays, series, integrals


def log_series(series, rows, j: int, E, power_total, err, torque_norm2, total_energy) -> None:
    """Write node ``j``'s per-trajectory values (already selected to ``rows``) into ``series``:
    kinetic energy [J], total power [W], tracking error [m], squared torque norm [N^2 m^2] and
    the running total energy (eq. 5-5 so far) [J]."""
    series["kinetic_energy"][rows, j] = E
    series["power_total"][rows, j] = power_total
    series["tracking_error"][rows, j] = err
    series["torque_norm2"][rows, j] = torque_norm2
    series["total_energy"][rows, j] = total_energy


@dataclass
class NodeMetrics:
    """One node's per-row metrics: joint torques ``tau`` (rows, joints) [N m], kinetic energy
    ``energy`` (rows,) [J], tracking error ``error`` (rows,) [m] and joint powers ``power``
    (rows, joints) [W] (NaN torques, energies and powers without dynamics)."""

    tau: np.ndarray
    energy: np.ndarray
    error: np.ndarray
    power: np.ndarray

    def rule_values(self, joint_speed: np.ndarray) -> dict[RuleKind, np.ndarray]:
        """The quantities the stop rules compare, per row: the largest joint power |tau_i qd_i|
        [W], the largest of the given joint speeds |qd_i| [rad/s] and the tracking error [m]."""
        return {
            RuleKind.POWER: np.max(np.abs(self.power), axis=1),
            RuleKind.JOINT_SPEED: np.max(np.abs(joint_speed), axis=1),
            RuleKind.TRACKING_ERROR: self.error,
        }

    def finite(self, q: np.ndarray, qd: np.ndarray, dynamics: bool) -> np.ndarray:
        """Rows whose positions q [rad] and velocities qd [rad/s] (and, with ``dynamics``,
        energy and torques) are all finite: the solver rule fires on the others."""
        finite = np.isfinite(q).all(axis=1) & np.isfinite(qd).all(axis=1)
        if dynamics:
            finite &= np.isfinite(self.energy) & np.isfinite(self.tau).all(axis=1)
        return finite


def node_metrics(space, x, x_ref, M, bias, friction, qd, qdd, dynamics: bool) -> NodeMetrics:
    """Metrics of one node: tau = M qdd + n + friction qd [N m] and 1/2 qd^T M qd [J] from the
    mass matrix M, the bias torques n (``bias``) and the joint velocities qd [rad/s] and
    accelerations qdd [rad/s^2] (unknown, NaN, without ``dynamics``), the tracking norm [m] of
    the task-space error x_ref (-) x, and the joint powers tau_i qd_i [W]."""
    if dynamics:
        tau = (M @ qdd[..., None])[..., 0] + bias + friction * qd
        E = 0.5 * np.einsum("bi,bij,bj->b", qd, M, qd)
    else:  # no dynamics: energies and torques are unknown, not logged
        tau = np.full(qd.shape, np.nan)
        E = np.full(len(qd), np.nan)
    err = space.tracking_norm(space.difference(x, x_ref))
    return NodeMetrics(tau=tau, energy=E, error=err, power=tau * qd)


@dataclass
class StopRecord:
    """Per trajectory of a batch: the rule that fired first and when [s] (or None), whether it
    is classified singular, and how many nodes it completed."""

    fired: list[tuple[RuleKind, float] | None]
    singular: np.ndarray
    nodes: np.ndarray

    @classmethod
    def start(cls, B: int, N: int) -> StopRecord:
        """B trajectories, no rule fired yet, each to complete all N + 1 nodes."""
        return cls([None] * B, np.zeros(B, dtype=bool), np.full(B, N + 1))

    def apply_rules(self, rules, values, finite, live, rows, k: int, t: float) -> None:
        """Stop-rule evaluation at node ``k``, time ``t`` [s], over the ``live`` rows (a boolean
        mask, cleared in place where a trajectory stops) that are trajectories ``rows`` of the
        batch: the solver rule on non-finite rows, then each rule whose quantity in ``values``
        exceeds its threshold. The first rule to fire is recorded."""
        for i in np.flatnonzero(live & ~finite):
            b = rows[i]
            self.fired[b] = self.fired[b] or (RuleKind.SOLVER, t)
            self.singular[b] = True
            live[i] = False
            self.nodes[b] = k
        for rule in rules:
            for i in np.flatnonzero(live & (values[rule.kind] > rule.threshold)):
                b = rows[i]
                if self.fired[b] is None:
                    self.fired[b] = (rule.kind, t)
                self.singular[b] |= rule.singular
                if rule.stop:
                    live[i] = False
                    self.nodes[b] = k

    def end_tasks(self, live, rows, ends, k: int) -> None:
        """Task ends at node ``k``: the ``live`` rows (trajectories ``rows``) whose task's last
        node ``ends`` is reached complete ends + 1 nodes and are cleared from ``live``."""
        done = live & (ends[rows] <= k)  # tasks shorter than the batch end at their last node
        self.nodes[rows[done]] = ends[rows[done]] + 1
        live &= ~done


def _checked_start(robot, method, tasks, q0, settings, duration, secondary, scene=None):
    """The batch's start configurations q0 (B, nq) [rad], duration T [s] and step count N,
    after checking the robot, the batch size, the dynamics the method and the rules need, the
    secondary task and the scene that avoidance and the collision rule need."""
    if robot.floating_base:
        raise ModelError(
            f"robot {robot.name}: the fixed-base local methods need every joint actuated "
            "(use the free-floating Jacobians for a floating base)"
        )
    q0 = np.atleast_2d(np.asarray(q0, dtype=float))
    B, _ = q0.shape
    if len(tasks) != B:
        raise ValueError(f"{len(tasks)} tasks for {B} initial configurations")
    T = duration if duration is not None else max(task.duration for task in tasks)
    N = round(T / settings.dt)
    if not settings.dynamics and (
        method.level is Level.ACCELERATION
        or settings.indices
        or any(r.kind is RuleKind.POWER for r in settings.rules)
    ):
        raise ValueError("acceleration-level methods, indices and power rules need dynamics=True")
    if secondary is not None and not isinstance(method, LSV):
        raise ValueError(f"a secondary task needs LSV's null space, not {method.name}")
    collision = any(r.kind is RuleKind.COLLISION for r in settings.rules)
    if scene is None and (collision or settings.avoidance is not None):
        raise ValueError("obstacle avoidance and the collision rule need a scene")
    if settings.avoidance is not None and method.level is not Level.VELOCITY:
        raise ValueError(f"obstacle avoidance needs a velocity-level method, not {method.name}")
    return q0, T, N


class _Scheme:
    """The stepping of one fixed-base batch: ``method`` on the tasks' common task space, the
    batched terms, step dt [s], feedback gain K [1/s], joint friction [N m s/rad] (zero unless
    ``settings.friction``) and the optional secondary task."""

    def __init__(self, robot, method, tasks, settings, secondary, n: int, scene=None) -> None:
        """The scheme for ``tasks`` from configurations of n joints (``scene``: the obstacles
        of avoidance and the collision rule, or None)."""
        self.method, self.tasks, self.settings, self.secondary = method, tasks, settings, secondary
        self.space = common_task(tasks)
        self.terms = BatchTerms(robot, self.space, len(tasks), settings.threads,
                                dynamics=settings.dynamics, compiled=settings.compiled)  # fmt: skip
        self.friction = robot.friction if settings.friction else np.zeros(n)
        self.dt, self.gain = settings.dt, settings.feedback_gain
        self.clearance = None
        if scene is not None:
            from ikopt.local.avoidance import ClearanceTerms

            self.clearance = ClearanceTerms(robot, scene, len(tasks),
                                            jacobians=settings.avoidance is not None)  # fmt: skip

    def initial_velocity(self, terms, xd_ref):
        """qd_0 [rad/s] realising the task's initial velocity xd_ref: the method's own solution,
        or the minimum-norm one for acceleration-level methods."""
        start = self.method if self.method.level is Level.VELOCITY else _MIN_NORM
        return start.joint_velocity(terms, xd_ref)

    def step(self, k, t, q, qd, terms, x_ref, x_next, xd_ref, xdd_ref, distances=None):
        """Step k -> k+1 from node k at time t [s]: q_{k+1} [rad], qd_{k+1} [rad/s] and
        qdd_{k+1} [rad/s^2]; x_next is the reference at node k+1; ``distances``: the scene's
        rows [m] and their Jacobians [m/rad] at node k (avoidance only)."""
        e = self.space.difference(terms.x, x_ref)
        if self.method.level is Level.VELOCITY:
            qd_next, qdd_next = self._velocity_step(k, t, q, qd, terms, x_ref, x_next, e)
            if self.settings.avoidance is not None:
                from ikopt.local.avoidance import avoidance_velocity

                qd_next = avoidance_velocity(terms.J, qd_next, *distances,
                                             self.settings.avoidance)  # fmt: skip
                qdd_next = (qd_next - qd) / self.dt
        else:
            qd_next, qdd_next = self._acceleration_step(qd, terms, xd_ref, xdd_ref, e)
        return q + self.dt * qd_next, qd_next, qdd_next

    def _velocity_step(self, k, t, q, qd, terms, x_ref, x_next, e):
        """Velocity level: resolve v = (x_ref(t_k+1) (-) x_ref(t_k)) / dt + K e into qd_{k+1}
        [rad/s] (plus the secondary task's null-space velocities); qdd_{k+1} [rad/s^2] is the
        backward difference."""
        dt = self.dt
        v = self.space.difference(x_ref, x_next) / dt + self.gain * e
        qd0 = None if self.secondary is None else self.secondary(k, t, q, qd, terms)
        qd_next = self.method.joint_velocity(terms, v, qd0)
        return qd_next, (qd_next - qd) / dt

    def _acceleration_step(self, qd, terms, xd_ref, xdd_ref, e):
        """Acceleration level: resolve a = xdd_ref + 2K (xd_ref - J qd) + K^2 e - Jdot qd into
        qdd_{k+1} [rad/s^2]; qd_{k+1} = qd_k + dt qdd_{k+1} [rad/s]."""
        gain = self.gain
        a = xdd_ref + 2 * gain * (xd_ref - (terms.J @ qd[..., None])[..., 0])
        a = a + gain**2 * e - terms.Jdqd
        qdd_next = self.method.joint_acceleration(terms, qd, a)
        return qd + self.dt * qdd_next, qdd_next

    def metrics(self, terms, qd, qdd, x_ref) -> NodeMetrics:
        """Torques [N m], kinetic energy [J], tracking error [m] and powers [W] of a node."""
        return node_metrics(self.space, terms.x, x_ref, terms.M, terms.n, self.friction, qd, qdd,
                            self.settings.dynamics)  # fmt: skip


def _integrate(integrals, active, dt: float, m: NodeMetrics, E_prev):
    """Add one node's rectangle [s] to the integrals of the ``active`` trajectories: kinetic
    energy [J s], squared torque norm [N^2 m^2 s], time [s] and, after node 0, the total energy
    |E_k - E_k-1| [J]. Returns this node's energies, the next node's E_prev."""
    E = m.energy
    w = np.where(active, dt, 0.0)
    integrals["kinetic_energy_integral"] += w * E
    integrals["torque_integral"] += w * np.sum(m.tau**2, axis=1)
    integrals["time"] += w
    if E_prev is not None:
        integrals["total_energy"] += np.where(active, np.abs(E - E_prev), 0.0)
    return E


def _log_node(logs, series, integrals, rows, j, q, qd, qdd, m: NodeMetrics, terms, indices):
    """Write a node into log column ``j`` for the trajectories ``rows`` (a mask): q [rad], qd
    [rad/s], qdd [rad/s^2], tau [N m], the SERIES, the running total energy [J] and, with
    ``indices``, the five kinematic indices."""
    q_log, qd_log, qdd_log, tau_log = logs
    q_log[rows, j], qd_log[rows, j] = q[rows], qd[rows]
    qdd_log[rows, j], tau_log[rows, j] = qdd[rows], m.tau[rows]
    log_series(series, rows, j, m.energy[rows], m.power.sum(axis=1)[rows], m.error[rows],
               np.sum(m.tau**2, axis=1)[rows], integrals["total_energy"][rows])  # fmt: skip
    if indices:
        for name, value in kinematic_indices(terms.J, terms.M).items():
            series[name][rows, j] = value[rows]


COMPILED_MARCH: list = []
"""The compiled march, ``[supported(scheme) -> bool, march]``: registered by
:mod:`ikopt.local.compiled_march` when the package is imported (it imports this module, so this
module does not import it)."""


def _march(scheme: _Scheme, q0, N: int, logs, series, integrals, record: StopRecord, progress):
    """The time loop over nodes k = 0..N at t_k = k dt [s]: terms, step k -> k+1, node metrics,
    stop rules, integrals and logs of node k, then the state of the active trajectories
    advances (stopped ones keep their last state)."""
    tasks, settings, dt = scheme.tasks, scheme.settings, scheme.dt
    B, n = q0.shape
    t_all = np.arange(N + 1) * dt
    every = max(1, settings.log_every)
    active, rows = np.ones(B, dtype=bool), np.arange(B)
    ends = np.array([round(task.duration / dt) for task in tasks])  # each task's last node
    q, qd, qdd_cur = q0.copy(), np.zeros((B, n)), np.zeros((B, n))
    E_prev, chunk = None, 500
    for k in range(N + 1):
        if k % chunk == 0:  # each chunk holds one node past its last step
            ref, ref_start = reference_samples(tasks, t_all[k : min(k + chunk + 1, N + 1)]), k
        r = k - ref_start
        x_ref, xd_ref, xdd_ref = ref[0][r], ref[1][r], ref[2][r]
        terms = scheme.terms(q, qd)
        distances = None if scheme.clearance is None else scheme.clearance(q)
        if k == 0 and np.any(xd_ref):  # zero on rest-to-rest tasks
            qd = scheme.initial_velocity(terms, xd_ref)
            terms = scheme.terms(q, qd)
        if k < N:
            step = scheme.step(k, t_all[k], q, qd, terms, x_ref, ref[0][r + 1], xd_ref, xdd_ref,
                               distances)  # fmt: skip
            q_next, qd_next, qdd_next = step
        qdd_k = qdd_next if k == 0 else qdd_cur
        m = scheme.metrics(terms, qd, qdd_k, x_ref)
        finite = m.finite(q, qd, settings.dynamics)
        values = m.rule_values(qd)
        if distances is not None:  # penetration depth [m]: positive once a distance is negative
            values[RuleKind.COLLISION] = -distances[0].min(axis=1)
        record.apply_rules(settings.rules, values, finite, active, rows, k,
                           float(t_all[k]))  # fmt: skip
        E_prev = _integrate(integrals, active, dt, m, E_prev)
        if k % every == 0:
            _log_node(logs, series, integrals, active, k // every, q, qd, qdd_k, m, terms,
                      settings.indices)  # fmt: skip
        record.end_tasks(active, rows, ends, k)
        if not active.any():
            break
        if k < N:
            q, qd, qdd_cur = _advance(active, q, qd, q_next, qd_next, qdd_next)
        if progress is not None and (k % chunk == 0 or k == N):
            progress(k, N)


def run_batch(
    robot: Robot,
    method: LocalMethod,
    tasks: list[Task],
    q0: np.ndarray,
    settings: EngineSettings = EngineSettings(),
    duration: float | None = None,
    secondary=None,
    progress=None,
    scene=None,
) -> BatchRun:
    """Run ``method`` on every task from the matching row of ``q0`` (B, nq) [rad].

    ``secondary(k, t, q, qd, terms)`` may return null-space joint velocities (B, n) [rad/s] for
    velocity-level methods built on LSV (eq. 3-12). ``progress(done, total)`` is called per chunk.
    ``scene`` (:class:`ikopt.scene.Scene`) gives the distances of ``settings.avoidance`` and of
    the collision rule.
    """
    q0, T, N = _checked_start(robot, method, tasks, q0, settings, duration, secondary, scene)
    B, n = q0.shape
    dt = settings.dt
    logged = np.arange(0, N + 1, max(1, settings.log_every))
    scheme = _Scheme(robot, method, tasks, settings, secondary, n, scene)
    logs, series, integrals = empty_logs(B, len(logged), n, n, settings.indices)
    record = StopRecord.start(B, N)
    if N < 1:
        raise ValueError(f"duration {T} s is shorter than one step of {dt} s")
    march = _march
    if settings.compiled_march and COMPILED_MARCH and COMPILED_MARCH[0](scheme):
        march = COMPILED_MARCH[1]
    march(scheme, q0, N, logs, series, integrals, record, progress)
    if progress is not None:
        progress(N, N)
    q_log, qd_log, qdd_log, tau_log = logs
    return BatchRun(
        t=(np.arange(N + 1) * dt)[logged], q=q_log, qd=qd_log, qdd=qdd_log, tau=tau_log,
        series=series, integrals=integrals, fired=record.fired, singular=record.singular,
        nodes=record.nodes, dt=dt,
    )  # fmt: skip


def _advance(live, q, qd, q_next, qd_next, qdd_next):
    """The next step's (q, qd, qdd) where ``live`` (B,), the current (q, qd) and zero
    acceleration where a trajectory has ended."""
    keep = live[:, None]
    return np.where(keep, q_next, q), np.where(keep, qd_next, qd), np.where(keep, qdd_next, 0.0)


def weighted_rollouts(
    robot: Robot,
    tasks: list[Task],
    starts: np.ndarray,
    weights: np.ndarray,
    dt: float,
    substeps: int,
    duration: float | None = None,
    compiled: bool = False,
) -> BatchRun:
    """Weighted-pseudoinverse trajectories (eq. 3-8), one per weight (B, n, n) from the matching
    row of ``starts`` (B, nq) [rad]: integrated at ``dt`` [s] with full error correction (gain
    1 / dt), no stop rule but the solver's (a non-finite state ends a trajectory), no dynamics,
    logged every ``substeps`` steps, over ``duration`` [s] (default: the tasks'); ``compiled``:
    the step compiled to C. The candidates of IBGKP and of pmke_global's first prediction.

    The engine's scheme (:class:`_Scheme`: the same terms, step and numbers as
    :func:`run_batch` with these settings) without its per-node metrics, rules, integrals
    and series. Logged: q, qd, qdd; torques and the series NaN, the integrals NaN but ``time``
    (no dynamics)."""
    settings = EngineSettings(dt=dt, feedback_gain=1.0 / dt, rules=(), indices=False,
                              log_every=substeps, dynamics=False, compiled=compiled)  # fmt: skip
    method = WeightedPseudoinverse(weights)
    q0, T, N = _checked_start(robot, method, tasks, starts, settings, duration, None)
    if N < 1:
        raise ValueError(f"duration {T} s is shorter than one step of {dt} s")
    B, n = q0.shape
    scheme = _Scheme(robot, method, tasks, settings, None, n)
    t_all = np.arange(N + 1) * dt
    x_ref, xd_ref, xdd_ref = reference_samples(tasks, t_all)
    logged = np.arange(0, N + 1, substeps)
    (q_log, qd_log, qdd_log, tau_log), series, integrals = empty_logs(B, len(logged), n, n, False)
    record = StopRecord.start(B, N)
    ends = np.array([round(task.duration / dt) for task in tasks])
    live, rows = np.ones(B, dtype=bool), np.arange(B)
    q, qd, qdd_cur = q0.copy(), np.zeros((B, n)), np.zeros((B, n))
    for k in range(N + 1):
        terms = scheme.terms(q, qd)
        if k == 0 and np.any(xd_ref[0]):  # zero on rest-to-rest tasks
            qd = scheme.initial_velocity(terms, xd_ref[0])
            terms = scheme.terms(q, qd)
        if k < N:
            q_next, qd_next, qdd_next = scheme.step(k, t_all[k], q, qd, terms, x_ref[k],
                                                    x_ref[k + 1], xd_ref[k], xdd_ref[k])  # fmt: skip
        finite = np.isfinite(q).all(axis=1) & np.isfinite(qd).all(axis=1)
        record.apply_rules((), {}, finite, live, rows, k, float(t_all[k]))
        if k % substeps == 0:
            j = k // substeps
            q_log[live, j], qd_log[live, j] = q[live], qd[live]
            qdd_log[live, j] = (qdd_next if k == 0 else qdd_cur)[live]
        record.end_tasks(live, rows, ends, k)
        if not live.any():
            break
        if k < N:
            q, qd, qdd_cur = _advance(live, q, qd, q_next, qd_next, qdd_next)
    for name in integrals:
        integrals[name] = record.nodes * dt if name == "time" else np.full(B, np.nan)
    return BatchRun(
        t=t_all[logged], q=q_log, qd=qd_log, qdd=qdd_log, tau=tau_log, series=series,
        integrals=integrals, fired=record.fired, singular=record.singular, nodes=record.nodes,
        dt=dt,
    )  # fmt: skip
