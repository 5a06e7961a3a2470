"""The compiled march: the engine's time loop (:func:`ikopt.local.engine.run_batch`) with the
stepping of :data:`CHUNK` nodes of every trajectory in one call of compiled C, and the node
metrics, stop rules, integrals and logs of those nodes in a few vectorised numpy operations.

The stepped march (``engine._march``) costs tens of Python-level operations per step whatever
the batch size, and a batch steps until its longest line stops (a workspace line of 0.96 m at
0.05 m/s is 19,112 steps). Here one step of one trajectory is a CasADi function
(``local_march_node``: the batch's per-configuration terms, the method's solution through its
:attr:`~ikopt.local.methods.LocalMethod.symbolic` twin, the Euler update of eq. 3-19), accumulated
over :data:`CHUNK` nodes (``mapaccum``), mapped over the batch and compiled to C through the cache
(:func:`ikopt.model.cache.compiled`, interpreted when no compiler is found). Trajectories are
not frozen inside a chunk: a trajectory's state after its stop node is never read (its logs,
integrals and rules end there), and a chunk's nodes after the batch's last stop are dropped.

Node 0 (the initial velocity and the first step) is the stepped march's own code. The numbers
are those of the stepped march up to the rounding of the two linear solves (CasADi's symbolic
QR against LAPACK's LU: agreement within 1e-12 in the tests), the rules, integrals (summed in
the same order) and logs the same.

Used when :attr:`~ikopt.local.engine.EngineSettings.compiled_march` is set and the batch needs
nothing the twin lacks (:func:`supported`): no secondary task, obstacle avoidance or scene, with
dynamics, a method with a symbolic twin, a vector task space (``b - a`` differences) and the
power, joint speed and tracking error rules.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ikopt.local.engine import COMPILED_MARCH, RuleKind, node_metrics, reference_samples
from ikopt.local.indices import kinematic_indices
from ikopt.local.methods import Level
from ikopt.model import cache
from ikopt.task.base import TaskNumerics

#: Nodes stepped per compiled call (a batch that stops early wastes at most one chunk).
CHUNK = 500

_RULES = (RuleKind.POWER, RuleKind.JOINT_SPEED, RuleKind.TRACKING_ERROR)


def supported(scheme) -> bool:
    """Whether the batch of ``scheme`` (``engine._Scheme``) can run on the compiled march."""
    s = scheme.settings
    return (
        scheme.secondary is None
        and scheme.clearance is None
        and s.avoidance is None
        and s.dynamics
        and scheme.method.symbolic is not None
        and type(scheme.space).difference is TaskNumerics.difference
        and all(r.kind in _RULES for r in s.rules)
    )


def node_function(scheme, n: int) -> ca.Function:
    """One step of one trajectory: from the state [q; qd; qdd] (3n) at node k [rad, rad/s,
    rad/s^2] and the reference [x_ref(t_k); x_ref(t_k+1); xd_ref(t_k); xdd_ref(t_k)], the state at
    node k+1 (``next``) and node k's terms [x; vec J; vec M; n] (``node``, column-major)."""
    space, settings, method = scheme.space, scheme.settings, scheme.method
    m, size = space.dim, space.value_size
    dt, gain = settings.dt, settings.feedback_gain
    s = ca.SX.sym("state", 3 * n)
    r = ca.SX.sym("reference", 2 * size + 2 * m)
    q, qd = s[:n], s[n : 2 * n]
    x, Jv, Jdqd, Mv, nle = scheme.terms.single(q, qd)
    J, M = ca.reshape(Jv, m, n), ca.reshape(Mv, n, n)
    x_ref, x_next = r[:size], r[size : 2 * size]
    xd_ref, xdd_ref = r[2 * size : 2 * size + m], r[2 * size + m :]
    e = x_ref - x  # the vector space's difference x (-) x_ref
    if method.level is Level.VELOCITY:
        v = (x_next - x_ref) / dt + gain * e
        qd_next = method.symbolic(J, M, nle, v)
        qdd_next = (qd_next - qd) / dt
    else:
        a = xdd_ref + 2 * gain * (xd_ref - J @ qd)
        a = a + gain**2 * e - Jdqd
        qdd_next = method.symbolic(J, M, nle, a)
        qd_next = qd + dt * qdd_next
    nxt = ca.vertcat(q + dt * qd_next, qd_next, qdd_next)
    return ca.Function("local_march_node", [s, r], [nxt, ca.vertcat(x, Jv, Mv, nle)],
                       ["state", "reference"], ["next", "node"], {"cse": True})  # fmt: skip


class _MarchFunction:
    """:func:`node_function` accumulated over :data:`CHUNK` nodes and mapped over the B
    trajectories, compiled through the cache, called through a function buffer on C-ordered
    arrays (the column-major matrices it reads and writes): the states (B, 3n) and references
    (B, CHUNK, nr) -> the states after each step (B, CHUNK, 3n) and the node terms
    (B, CHUNK, no)."""

    def __init__(self, scheme, B: int, n: int) -> None:
        chunk = node_function(scheme, n).mapaccum("local_march", CHUNK)
        self.fn = cache.compiled(chunk, cache.EVALUATION_FLAGS, batch=B)
        self.sizes = [self.fn.size1_out(i) for i in range(2)]
        self.B = B
        self._buffer, self._eval = self.fn.buffer()

    def __call__(self, s: np.ndarray, r: np.ndarray):
        s, r = np.ascontiguousarray(s, dtype=float), np.ascontiguousarray(r, dtype=float)
        outs = [np.empty((self.B, CHUNK, size)) for size in self.sizes]
        for i, a in enumerate((s, r)):
            self._buffer.set_arg(i, memoryview(a))
        for i, out in enumerate(outs):
            self._buffer.set_res(i, memoryview(out))
        self._eval()
        return outs


class _Nodes:
    """The nodes k0 .. k0 + C - 1 of a batch (B, C, ...): q [rad], qd [rad/s], qdd [rad/s^2],
    the task value x, J, M, the bias torques n [N m] and the reference values x_ref."""

    def __init__(self, q, qd, qdd, x, J, M, nle, x_ref):
        self.q, self.qd, self.qdd, self.x = q, qd, qdd, x
        self.J, self.M, self.nle, self.x_ref = J, M, nle, x_ref
        self.B, self.C = q.shape[:2]

    def flat(self, a):
        return a.reshape(self.B * self.C, *a.shape[2:])


def _stop_events(rules, fires, finite, b, stop, seen):
    """The rule events (node, order, kind, singular) of trajectory ``b`` at the nodes it was
    live at (``seen`` the last of them), ``stop`` the node it stops at (or past the chunk): the
    non-stopping rules firing before, and at the stop node the solver rule or the rules up to
    the first stopping one (as ``StopRecord.apply_rules`` walks them)."""
    C = finite.shape[1]
    events = []
    first_stop_rule = None
    if stop < C and finite[b, stop]:
        first_stop_rule = next(i for i, r in enumerate(rules) if r.stop and fires[i][b, stop])
    for i, rule in enumerate(rules):
        if rule.stop:
            continue
        hit = np.flatnonzero(fires[i][b, : seen + 1])
        if stop < C and stop <= seen:  # at the stop node only rules walked before the stop
            keep = first_stop_rule is not None and i < first_stop_rule
            hit = hit if keep else hit[hit < stop]
        if len(hit):
            events.append((int(hit[0]), i + 1, rule.kind, rule.singular))
    if stop < C and stop <= seen:
        if first_stop_rule is None:
            events.append((stop, 0, RuleKind.SOLVER, True))
        else:
            rule = rules[first_stop_rule]
            events.append((stop, first_stop_rule + 1, rule.kind, rule.singular))
    return sorted(events)


def account(scheme, nodes: _Nodes, k0: int, t_all, state, logs, series, integrals, record,
            ends) -> None:  # fmt: skip
    """Metrics, stop rules, integrals and logs of ``nodes`` (nodes k0 ..) for the trajectories
    live in ``state['active']`` (cleared where one stops or its task ends); ``state['E_prev']``
    holds the previous node's kinetic energies [J] (None before node 0)."""
    # a trajectory marched past its stop node may overflow there: those values are not used
    with np.errstate(over="ignore", invalid="ignore"):
        _account(scheme, nodes, k0, t_all, state, logs, series, integrals, record, ends)


def _account(scheme, nodes, k0, t_all, state, logs, series, integrals, record, ends) -> None:
    settings, dt, rules = scheme.settings, scheme.dt, scheme.settings.rules
    B, C = nodes.B, nodes.C
    f = nodes.flat
    m = node_metrics(scheme.space, f(nodes.x), f(nodes.x_ref), f(nodes.M), f(nodes.nle),
                     scheme.friction, f(nodes.qd), f(nodes.qdd), True)  # fmt: skip
    finite = m.finite(f(nodes.q), f(nodes.qd), True).reshape(B, C)
    values = {k: v.reshape(B, C) for k, v in m.rule_values(f(nodes.qd)).items()}
    fires = [values[r.kind] > r.threshold for r in rules]
    stop_at = ~finite
    for rule, fire in zip(rules, fires):
        if rule.stop:
            stop_at = stop_at | fire
    stop = np.where(stop_at.any(axis=1), stop_at.argmax(axis=1), C)
    end = ends - k0  # each task's last node in this chunk's numbering
    live = state["active"]
    active = live[:, None] & (np.arange(C)[None, :] <= np.minimum(stop - 1, end)[:, None])
    stops_here = np.zeros((B, C), dtype=bool)
    for b in np.flatnonzero(live):
        seen = min(stop[b], end[b], C - 1)
        events = _stop_events(rules, fires, finite, b, stop[b], seen)
        if events and record.fired[b] is None:
            record.fired[b] = (events[0][2], float(t_all[k0 + events[0][0]]))
        record.singular[b] |= any(event[3] for event in events)
        if stop[b] < C and stop[b] <= end[b]:
            record.nodes[b], stops_here[b, stop[b]] = k0 + stop[b], True
        elif end[b] < C:
            record.nodes[b] = ends[b] + 1
        live[b] = not (stop[b] < C and stop[b] <= end[b]) and end[b] >= C
    E = m.energy.reshape(B, C)
    tau2 = np.sum(m.tau**2, axis=1).reshape(B, C)
    for name, rate in (("kinetic_energy_integral", dt * E), ("torque_integral", dt * tau2),
                       ("time", np.full((B, C), dt))):  # fmt: skip
        # a stopped trajectory adds 0 x its stop node's value (NaN stays NaN, as stepped)
        add = np.where(active, rate, np.where(stops_here, 0.0 * rate, 0.0))
        integrals[name] = _running(integrals[name], add)[:, -1]
    if state["E_prev"] is None:
        dE = np.column_stack([np.zeros(B), np.abs(np.diff(E, axis=1))])
    else:
        dE = np.abs(np.diff(np.column_stack([state["E_prev"], E]), axis=1))
    if state["E_prev"] is None:
        dE[:, 0] = 0.0
    total = _running(integrals["total_energy"], np.where(active, dE, 0.0))
    integrals["total_energy"] = total[:, -1]
    state["E_prev"] = E[:, -1]
    every = max(1, settings.log_every)
    logged = active & ((k0 + np.arange(C)) % every == 0)[None, :]
    bs, cs = np.nonzero(logged)
    j = (k0 + cs) // every
    q_log, qd_log, qdd_log, tau_log = logs
    q_log[bs, j], qd_log[bs, j], qdd_log[bs, j] = nodes.q[bs, cs], nodes.qd[bs, cs], nodes.qdd[bs, cs]
    tau_log[bs, j] = m.tau.reshape(B, C, -1)[bs, cs]
    series["kinetic_energy"][bs, j] = E[bs, cs]
    series["power_total"][bs, j] = m.power.sum(axis=1).reshape(B, C)[bs, cs]
    series["tracking_error"][bs, j] = m.error.reshape(B, C)[bs, cs]
    series["torque_norm2"][bs, j] = tau2[bs, cs]
    series["total_energy"][bs, j] = total[bs, cs + 1]
    if settings.indices and len(bs):
        for name, value in kinematic_indices(nodes.J[bs, cs], nodes.M[bs, cs]).items():
            series[name][bs, j] = value


def _running(start, add):
    """Running sums (B, C + 1) of ``start`` (B,) plus the columns of ``add`` (B, C), added one
    node at a time (the stepped march's order)."""
    return np.cumsum(np.column_stack([start, add]), axis=1)


def march(scheme, q0, N: int, logs, series, integrals, record, progress) -> None:
    """The time loop over nodes k = 0..N (as ``engine._march``): node 0 stepped in Python, the
    rest :data:`CHUNK` nodes per compiled call until every trajectory has stopped."""
    tasks, dt = scheme.tasks, scheme.dt
    B, n = q0.shape
    t_all = np.arange(N + 1) * dt
    ends = np.array([round(task.duration / dt) for task in tasks])
    state = {"active": np.ones(B, dtype=bool), "E_prev": None}
    x_ref, xd_ref, xdd_ref = (s[0] for s in reference_samples(tasks, t_all[:1]))
    x_next = reference_samples(tasks, t_all[1:2])[0][0]
    q, qd = q0.copy(), np.zeros((B, n))
    terms = scheme.terms(q, qd)
    if np.any(xd_ref):  # zero on rest-to-rest tasks
        qd = scheme.initial_velocity(terms, xd_ref)
        terms = scheme.terms(q, qd)
    q1, qd1, qdd1 = scheme.step(0, 0.0, q, qd, terms, x_ref, x_next, xd_ref, xdd_ref)
    one = _Nodes(q[:, None], qd[:, None], qdd1[:, None], terms.x[:, None], terms.J[:, None],
                 terms.M[:, None], terms.n[:, None], np.asarray(x_ref)[:, None])  # fmt: skip
    account(scheme, one, 0, t_all, state, logs, series, integrals, record, ends)
    fn = _MarchFunction(scheme, B, n) if state["active"].any() and N > 0 else None
    s = np.concatenate([q1, qd1, qdd1], axis=1)  # (B, 3n): the state at node 1
    k0 = 1
    while fn is not None and k0 <= N and state["active"].any():
        C = min(CHUNK, N + 1 - k0)
        idx = np.minimum(np.arange(k0, k0 + CHUNK + 1), N)  # past N: the last node again
        ref = reference_samples(tasks, t_all[idx])
        r = np.concatenate([ref[0][:-1], ref[0][1:], ref[1][:-1], ref[2][:-1]], axis=2)
        nxt, node = fn(s, r.transpose(1, 0, 2))  # (B, CHUNK, 3n), (B, CHUNK, no)
        node = node[:, :C]
        states = np.concatenate([s[:, None], nxt[:, : C - 1]], axis=1)  # nodes k0 .. k0 + C - 1
        m, size = scheme.space.dim, scheme.space.value_size
        x = node[..., :size]
        J = node[..., size : size + m * n].reshape(B, C, n, m).transpose(0, 1, 3, 2)
        M = node[..., size + m * n : size + m * n + n * n].reshape(B, C, n, n).transpose(0, 1, 3, 2)
        nodes = _Nodes(states[..., :n], states[..., n : 2 * n], states[..., 2 * n :], x,
                       np.ascontiguousarray(J), np.ascontiguousarray(M), node[..., -n:],
                       np.ascontiguousarray(ref[0][:C].transpose(1, 0, 2)))  # fmt: skip
        account(scheme, nodes, k0, t_all, state, logs, series, integrals, record, ends)
        s = nxt[:, C - 1]
        k0 += C
        if progress is not None:
            progress(min(k0, N), N)


COMPILED_MARCH[:] = [supported, march]
