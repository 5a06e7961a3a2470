"""Contract checkers for costs, constraints and task spaces (like pink's
``check_jacobian_finite_diff`` and crocoddyl's NumDiff models): every term ikopt has is written
twice, symbolically (CasADi, for the NLPs) and numerically (Pinocchio and numpy, for the
evaluation and the local methods); these check that the two agree, and that a task's Jacobian
and drift are the derivatives of its value. Each raises :class:`AssertionError` naming the
first disagreement (so it reads well under pytest) and returns the largest differences found.

Use them in the tests of your own terms::

    from ikopt.testing import check_cost, check_task, random_states

    robot = ikopt.load_robot("planar3r")
    check_cost(MyCost(), robot)
    check_task(MyTask(path), robot)

The project's own tests run them over every built-in cost (the YAML registry), constraint and
task space (tests/test_contracts.py).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from ikopt.constraints import Constraint
from ikopt.costs import Cost
from ikopt.model.robot import Robot
from ikopt.model.series import NodeSeries
from ikopt.task import Task

__all__ = ["check_constraint", "check_cost", "check_task", "random_states"]


def random_states(robot: Robot, count: int = 5, seed: int = 0, spread: float = 1.0):
    """``count`` random (q, qd, qdd): configurations [rad] within ``spread`` of the neutral one
    (within the joint limits where finite), velocities [rad/s] and accelerations [rad/s^2]
    standard normal times ``spread``."""
    rng = np.random.default_rng(seed)
    q0 = robot.neutral()
    lo, hi = robot.limits.lower, robot.limits.upper
    Q, QD, QDD = [], [], []
    for _ in range(count):
        q = pin.integrate(robot.model, q0, spread * rng.uniform(-1.0, 1.0, robot.nv))
        if robot.nq == robot.nv:
            q = np.clip(
                q, np.where(np.isfinite(lo), lo, -np.inf), np.where(np.isfinite(hi), hi, np.inf)
            )
        Q.append(q)
        QD.append(spread * rng.standard_normal(robot.nv))
        QDD.append(spread * rng.standard_normal(robot.nv))
    return np.array(Q), np.array(QD), np.array(QDD)


def _agree(name: str, got, want, rtol: float, atol: float) -> float:
    """The largest |got - want|; fails when beyond ``atol + rtol |want|``."""
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    if got.shape != want.shape:
        raise AssertionError(f"{name}: shape {got.shape} != {want.shape}")
    diff = np.abs(got - want)
    bad = diff > atol + rtol * np.abs(want)
    if np.any(bad | ~np.isfinite(got)):
        i = np.unravel_index(int(np.argmax(np.where(bad, diff, -1.0))), diff.shape)
        raise AssertionError(
            f"{name}: {got[i]!r} != {want[i]!r} at {tuple(int(k) for k in i)} "
            f"(|difference| {diff[i]:.3g} > {atol:g} + {rtol:g} |expected|)"
        )
    return float(diff.max(initial=0.0))


def _symbols(robot: Robot):
    return ca.SX.sym("q", robot.nq), ca.SX.sym("qd", robot.nv), ca.SX.sym("qdd", robot.nv)


def check_cost(
    cost: Cost, robot: Robot, states=None, rtol: float = 1e-9, atol: float = 1e-9
) -> dict[str, float]:
    """A cost's symbolic integrand (:meth:`Cost.integrand`, CasADi) equals its numeric
    :meth:`Cost.values` (for a cost with smoothed parts, its ``smoothed_values``: what the NLPs
    minimise) at ``states`` (q, qd, qdd) (default :func:`random_states`), and its
    :meth:`Cost.lifted` form (smooth part plus weighted clips) equals the integrand."""
    Q, QD, QDD = random_states(robot) if states is None else states
    q, qd, qdd = _symbols(robot)
    G = ca.Function("G", [q, qd, qdd], [cost.integrand(robot, q, qd, qdd)])
    lifted = cost.lifted(robot, q, qd, qdd)
    L = ca.Function("L", [q, qd, qdd], [lifted.smooth, lifted.clipped])
    symbolic = np.array([float(G(*x)) for x in zip(Q, QD, QDD)])
    numeric = getattr(cost, "smoothed_values", cost.values)(NodeSeries(robot, Q, QD, QDD))
    out = {"values": _agree(f"{cost.name}: integrand vs values", symbolic, numeric, rtol, atol)}
    parts = []
    for x in zip(Q, QD, QDD):
        smooth, clipped = L(*x)
        clip = np.maximum(np.asarray(clipped, dtype=float).ravel(), 0.0)
        parts.append(float(smooth) + float(np.asarray(lifted.weights) @ clip))
    out["lifted"] = _agree(f"{cost.name}: lifted vs integrand", parts, symbolic, rtol, atol)
    return out


def check_constraint(
    constraint: Constraint, robot: Robot, states=None, rtol: float = 1e-9, atol: float = 1e-9
) -> dict[str, float]:
    """A constraint's symbolic :meth:`Constraint.expression` equals its numeric
    :meth:`Constraint.values` at ``states``; its bounds have one entry per row, are not NaN and
    lower <= upper; a configuration box (``position_bounds``) has one entry per coordinate."""
    Q, QD, QDD = random_states(robot) if states is None else states
    q, qd, qdd = _symbols(robot)
    h = ca.Function("h", [q, qd, qdd], [constraint.expression(robot, q, qd, qdd)])
    symbolic = np.array([np.asarray(h(*x), dtype=float).ravel() for x in zip(Q, QD, QDD)])
    numeric = np.asarray(constraint.values(NodeSeries(robot, Q, QD, QDD)), dtype=float)
    numeric = numeric.reshape(len(Q), -1)
    name = constraint.name
    out = {"values": _agree(f"{name}: expression vs values", symbolic, numeric, rtol, atol)}
    lo, hi = (np.asarray(b, dtype=float) for b in constraint.bounds())
    rows = symbolic.shape[1]
    if lo.shape != (rows,) or hi.shape != (rows,):
        raise AssertionError(f"{name}: bounds {lo.shape}, {hi.shape}: expected ({rows},) each")
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
        raise AssertionError(f"{name}: bounds {lo.tolist()}, {hi.tolist()}: need lower <= upper")
    box = constraint.position_bounds()
    if box is not None:
        blo, bhi = (np.asarray(b, dtype=float) for b in box)
        if blo.shape != (robot.nq,) or bhi.shape != (robot.nq,) or np.any(blo > bhi):
            raise AssertionError(
                f"{name}: position_bounds: expected lower <= upper, {robot.nq} each"
            )
    return out


def _fd_jacobian(task: Task, robot: Robot, q: np.ndarray, eps: float) -> np.ndarray:
    """Central differences of the task value along each velocity coordinate, in the task's
    tangent coordinates (its :meth:`Task.difference`)."""
    cols = []
    for i in range(robot.nv):
        step = np.zeros(robot.nv)
        step[i] = eps
        lo = task.value(robot, pin.integrate(robot.model, q, -step))
        hi = task.value(robot, pin.integrate(robot.model, q, step))
        cols.append(task.difference(lo, hi) / (2 * eps))
    return np.column_stack(cols)


def _fd_drift(task: Task, robot: Robot, q: np.ndarray, qd: np.ndarray, eps: float) -> np.ndarray:
    """d/dt (J qd) at qdd = 0 by central differences along q(t) = q (+) t qd."""
    lo = task.jacobian(robot, pin.integrate(robot.model, q, -eps * qd)) @ qd
    hi = task.jacobian(robot, pin.integrate(robot.model, q, eps * qd)) @ qd
    return (hi - lo) / (2 * eps)


def _check_reference(task: Task, t: np.ndarray, eps: float, tol: float) -> dict[str, float]:
    """The reference's velocity and acceleration against differences of its values, and its
    symbolic form against the numeric one."""
    ref = task.reference(t)
    lo, hi = task.reference(t - eps), task.reference(t + eps)
    out = {
        "reference_velocity": _agree(
            "reference velocity vs differences of values",
            task.difference(lo.value, hi.value) / (2 * eps), ref.velocity, tol, tol,
        ),
        "reference_acceleration": _agree(
            "reference acceleration vs differences of velocities",
            (hi.velocity - lo.velocity) / (2 * eps), ref.acceleration, tol, tol,
        ),
    }  # fmt: skip
    ts = ca.SX.sym("t")
    f = ca.Function("ref", [ts], list(task.symbolic_reference(ts)))
    for k, tk in enumerate(t):
        for name, sym, num in zip(("value", "velocity", "acceleration"), f(tk),
                                  (ref.value, ref.velocity, ref.acceleration)):  # fmt: skip
            out[f"symbolic_reference_{name}"] = max(
                out.get(f"symbolic_reference_{name}", 0.0),
                _agree(f"symbolic reference {name} at t = {tk}",
                       np.asarray(sym, dtype=float).ravel(), num[k], 1e-9, 1e-9),
            )  # fmt: skip
    return out


def check_task(
    task: Task, robot: Robot, states=None, eps: float = 1e-6, tol: float = 1e-5
) -> dict[str, float]:
    """A task's Jacobian and drift against finite differences (of its value, in its tangent
    coordinates, and of ``J qd`` along the motion), its symbolic functions (value, error,
    Jacobian, drift) against its numeric ones, ``difference(a, a) = 0``, and its reference's
    velocity and acceleration against differences of its values (``tol`` for the finite
    differences, 1e-9 for symbolic against numeric)."""
    Q, QD, _ = random_states(robot, spread=0.5) if states is None else states
    fn = task.functions(robot)
    out: dict[str, float] = {}

    def keep(key, value):
        out[key] = max(out.get(key, 0.0), value)

    for q, qd in zip(Q, QD):
        x = task.value(robot, q)
        J, a = task.jacobian(robot, q), task.drift(robot, q, qd)
        if J.shape != (task.dim, robot.nv) or x.shape != (task.value_size,):
            raise AssertionError(f"task: value {x.shape}, Jacobian {J.shape}: expected "
                                 f"({task.value_size},) and ({task.dim}, {robot.nv})")  # fmt: skip
        keep("jacobian_fd", _agree("Jacobian vs finite differences", J,
                                   _fd_jacobian(task, robot, q, eps), tol, tol))  # fmt: skip
        keep("drift_fd", _agree("drift vs finite differences of J qd", a,
                                _fd_drift(task, robot, q, qd, eps), tol, tol))  # fmt: skip
        keep("zero_difference", _agree("difference(a, a)", task.difference(x, x),
                                       np.zeros(task.dim), 0.0, 1e-12))  # fmt: skip
        ref = task.start_value
        pairs = (
            ("value", fn.value(q), x),
            ("error", fn.error(q, ref), task.error(robot, q, ref)),
            ("jacobian", fn.jacobian(q), J),
            ("drift", fn.drift(q, qd), a),
        )
        for name, sym, num in pairs:
            sym = np.asarray(sym, dtype=float).reshape(np.shape(num))
            keep(f"symbolic_{name}", _agree(f"symbolic {name} vs numeric", sym, num, 1e-9, 1e-9))
    t = np.linspace(0.1, 0.9, 5) * task.duration
    out.update(_check_reference(task, t, eps * max(task.duration, 1.0), tol))
    return out
