"""PMKE and PMCI on a free-floating arm (thesis §6.2 on the generalised Jacobian of §5.5): the
prediction of :mod:`ikopt.local.predictive` over the actuated joints a floating method drives,
with the base carried by the conserved momentum.

Prediction NLP (every update, h samples at step dT [s]): the variables are the driven joints'
positions z_1..z_h [rad] (the arm's; with the attitude held and reaction wheels, the wheels' too,
eq. 5-17; the other actuated joints stay where they are). Sample i's joint velocities are
u_i = (z_i - z_i-1) / dT [rad/s]; the base follows from the momentum, v_b,i = G(q_i-1) u_i +
b(q_i-1) (eq. 3-25 with the conserved momentum h_0; b = 0 for zero momentum), and the
configuration q_i = q_i-1 (+) dT [v_b,i; u_i] (the base pose on SE(3), :func:`ikopt.model.spatial
.base_integrate`; the stepping of :mod:`ikopt.local.floating` at the prediction's step). The
objective is sum_i [Q |e_i|^2 + G_i] dT with e_i the task error at q_i and G_i:

* PMKE: the whole system's kinetic energy 1/2 u_i^T H*(q_i-1) u_i [J] (the generalised inertia
  over the driven joints; the momentum's own constant part left out, as the runner's log);
* PMCI: KI(q_i) = a w_d + b k (eq. 5-15) of J*(q_i) over the driven joints weighted by H*(q_i).

With the attitude held, every sample also keeps the base angular velocity zero, W(q_i-1) u_i +
c_att(q_i-1) = 0 (the attitude rows of eq. 5-16 / 5-17), so the prediction is one of the motions
the held-attitude method can follow. The driven joints keep their position and speed limits
(the wheels' 600 rad/s and the like). The SQP and its ascent guard are PMKE's (for PMCI the Hessian
convexified, eigenvalues clipped); the solve runs interpreted (not compiled: the free-floating
graph is large and each update small).

Between updates the prediction's spline (over the driven joints) gives LSV's null-space task on
the method's Jacobian (J*, or [J*; W]) exactly as on a fixed base (eq. 6-2 into eq. 3-12); the
momentum and the attitude rows hold whatever the prediction says.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from ikopt.local.predictive import (
    PredictionNlp,
    PredictionSettings,
    PredictiveSecondary,
    configuration_index,
)
from ikopt.model.floating import FloatingFunctions
from ikopt.model.robot import Robot
from ikopt.model.spatial import base_integrate


def configuration_columns(robot: Robot, velocity_index: np.ndarray) -> np.ndarray:
    """The configuration indices (into q, nq) of one-coordinate joints' velocity indices."""
    model, out = robot.model, []
    for v in velocity_index.tolist():
        j = next(j for j in range(1, model.njoints)
                 if model.joints[j].idx_v <= v < model.joints[j].idx_v + model.joints[j].nv)  # fmt: skip
        jm = model.joints[j]
        if jm.nq != jm.nv:
            raise ValueError(f"joint {model.names[j]}: a predicted joint must have nq == nv")
        out.append(jm.idx_q + v - jm.idx_v)
    return np.array(out, dtype=int)


def integrate_symbolic(model, q, v, dt):
    """q (+) dt v on CasADi SX: q + dt v, or with a free-flyer root its pose on SE(3)
    (:func:`ikopt.model.spatial.base_integrate`) and the joints q + dt v."""
    if model.nq == model.nv:
        return q + dt * v
    if model.joints[1].shortname() != "JointModelFreeFlyer" or model.nq != model.nv + 1:
        raise ValueError("only a free-flyer root joint may give nq != nv")
    return ca.vertcat(base_integrate(q[:7], v[:6], dt), q[7:] + dt * v[6:])


class FloatingPredictionNlp(PredictionNlp):
    """The prediction NLP of the module docstring for one floating robot and task space: the
    joints ``cols`` (indices into the actuated joints) predicted, the attitude held when
    ``hold``. Its parameter is the full current configuration q0 (nq) [m, rad]; its solution
    the driven joints' positions (h, n) [rad]."""

    def __init__(self, robot: Robot, task, s: PredictionSettings, fns: FloatingFunctions,
                 cols: np.ndarray, hold: bool) -> None:  # fmt: skip
        split, model = fns.split, robot.model
        n, h, na, nq = len(cols), s.horizon, split.actuated.size, robot.nq
        self.robot, self.task, self.s, self.n, self.h = robot, task, s, n, h
        self.cols, self.hold = np.asarray(cols), hold
        self.qcols = configuration_columns(robot, split.actuated[cols])
        self.scene, self._clear = None, None
        self._vmax = np.asarray(robot.limits.velocity, float)[split.actuated[cols]]
        Z = ca.SX.sym("Z", n, h)
        q0 = ca.SX.sym("q0", nq)
        X = ca.SX.sym("x_ref", task.value_size, h)
        dT = ca.SX.sym("dT")
        err = task.functions(robot).error
        f, g, lbg, ubg = 0, [], [], []
        prev = q0
        m, att = task.dim, split.attitude_rows.size
        for i in range(h):
            _, _, W, G, H, _ = fns.geometry(prev)
            b, c = fns.momentum(prev)
            z_prev = prev[self.qcols.tolist()]
            u = ca.SX.zeros(na)
            u[self.cols.tolist()] = (Z[:, i] - z_prev) / dT
            v = ca.SX.zeros(robot.nv)
            v[split.base.tolist()] = G @ u + b
            v[split.actuated.tolist()] = u
            qi = integrate_symbolic(model, prev, v, dT)
            qi[self.qcols.tolist()] = Z[:, i]  # the same values; the variables themselves
            if s.cost == "kinetic":
                cost = 0.5 * ca.dot(u, H @ u)
            else:
                _, Jn, _, _, Hn, _ = fns.geometry(qi)
                c_ = self.cols.tolist()
                cost = configuration_index(Jn[:, c_], Hn[c_, c_], *s.ki)
            e = err(qi, X[:, i])
            if s.hard_tracking:
                g.append(e)
                lbg += [0.0] * m
                ubg += [0.0] * m
                f += cost * dT
            else:
                f += (s.tracking_weight * ca.dot(e, e) + cost) * dT
            if hold:  # the base angular velocity zero (eq. 5-16 / 5-17's attitude rows)
                g.append(W @ u + c[m : m + att])
                lbg += [0.0] * att
                ubg += [0.0] * att
            rows = np.flatnonzero(np.isfinite(self._vmax))
            if len(rows):
                g.append(((Z[:, i] - z_prev) / dT)[rows.tolist()])
                lbg += (-self._vmax[rows]).tolist()
                ubg += self._vmax[rows].tolist()
            prev = qi
        p = ca.vertcat(q0, ca.vec(X), dT)
        nlp = {"x": ca.vec(Z), "p": p, "f": f, "g": ca.vertcat(*g) if g else ca.SX(0, 1)}
        self.problem = nlp
        lower = np.asarray(robot.limits.lower, float)[self.qcols]
        upper = np.asarray(robot.limits.upper, float)[self.qcols]
        self.lbx, self.ubx = np.tile(lower, h), np.tile(upper, h)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self.limited = bool(np.isfinite(self._vmax).any() or np.isfinite(self.lbx).any()
                            or np.isfinite(self.ubx).any())  # fmt: skip
        self._build_keeps()
        # PMCI: the Hessian convexified (eigenvalues clipped): from the rollout guess the plain
        # SQP was measured to diverge on the index cost (spacecraft_line cut short, h = 1);
        # PMKE keeps the plain SQP (convexified, it failed more updates and cost more energy)
        opts = self.sqp_options()
        if s.cost != "kinetic":
            opts["convexify_strategy"] = "eigen-clip"
        self.solver = ca.nlpsol("floating_prediction", "sqpmethod", nlp, opts)
        self.objective = ca.Function("floating_prediction_cost", [nlp["x"], p], [f],
                                     ["Q", "p"], ["f"])  # fmt: skip
        self.constraints = ca.Function("floating_prediction_rows", [nlp["x"], p], [nlp["g"]],
                                       ["Q", "p"], ["g"])  # fmt: skip
        self.ascents = 0
        self.compiled = None

    def solve(self, q0: np.ndarray, x_ref: np.ndarray, dT: float, guess: np.ndarray):
        """:meth:`PredictionNlp.solve_interpreted`; an SQP stopped on a vanishing step
        (sqpmethod's Search_Direction_Becomes_Too_Small, seen on PMCI's index cost) is taken
        when its point keeps every constraint row and the bounds to 1e-8 and costs no more than
        the guess. A solve whose statistics CasADi cannot report is a failed update."""
        try:
            Q, iters, ok = self.solve_interpreted(q0, x_ref, dT, guess)
            status = self.solver.stats().get("return_status")
        except RuntimeError:  # CasADi 3.8's stats() without a return status: a failed update
            return np.array(guess, dtype=float), -1, False
        if ok or status != "Search_Direction_Becomes_Too_Small":
            return Q, iters, ok
        p = np.concatenate([q0, x_ref.reshape(-1), [dT]])
        g = np.asarray(self.constraints(Q.reshape(-1), p)).ravel()
        z = Q.reshape(-1)
        worst = max(np.max(self.lbg - g, initial=0.0), np.max(g - self.ubg, initial=0.0),
                    np.max(self.lbx - z, initial=0.0), np.max(z - self.ubx, initial=0.0))  # fmt: skip
        cheaper = float(self.objective(z, p)) <= float(self.objective(guess.reshape(-1), p))
        return Q, iters, bool(worst < 1e-8 and cheaper)

    def _keeps_limits(self, q0: np.ndarray, Q: np.ndarray, dT: float) -> bool:
        """:meth:`PredictionNlp._keeps_limits` from the full configuration q0 (nq)."""
        return super()._keeps_limits(np.asarray(q0)[self.qcols], Q, dT)

    def guards_ascent(self) -> bool:
        """PMKE's guard (a costlier solution replaced by its guess) only where the guess keeps
        the attitude rows: with the attitude held the guess does only to first order."""
        return super().guards_ascent() and not self.hold


class FloatingPredictiveSecondary(PredictiveSecondary):
    """PMKE's or PMCI's secondary task on a floating arm: null-space velocities (L, n) [rad/s]
    of the driven joints ``cols`` for the floating runner (:mod:`ikopt.local.floating`), from
    predictions of :class:`FloatingPredictionNlp`."""

    def __init__(self, robot: Robot, tasks, settings: PredictionSettings, dt: float,
                 fns: FloatingFunctions, cols: np.ndarray, hold: bool) -> None:  # fmt: skip
        self.fns, self.cols, self.hold = fns, np.asarray(cols), hold
        super().__init__(robot, tasks, settings, dt)
        self.u_prev = np.zeros((len(self.tasks), self.n))

    def prediction_nlp(self, robot, space, settings, scene) -> FloatingPredictionNlp:
        return FloatingPredictionNlp(robot, space, settings, self.fns, self.cols, self.hold)

    def own(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(q)[self.nlp.qcols]

    def velocities(self, k: int, t: float, q: np.ndarray, u: np.ndarray, rows) -> np.ndarray:
        """Null-space velocities (L, n) [rad/s] of the driven joints at node k (time t [s]) of
        the live trajectories ``rows`` at configurations q (L, nq) with the actuated velocities
        u (L, na) [rad/s] that reached them: (q_pred(t + dt) - q) / dt (eq. 6-2), zero at node
        0 (the start at rest keeps the task's own velocities); predictions made again every
        update interval."""
        uc = u[:, self.cols]
        qdd = np.zeros_like(uc) if k == 0 else (uc - self.u_prev[rows]) / self.dt
        self.u_prev[rows] = uc
        if k % self.interval_steps == 0:
            for j, b in enumerate(rows.tolist()):
                self.replan(b, t, q[j], uc[j], qdd[j])
        out = np.zeros((len(rows), self.n))
        for j, b in enumerate(rows.tolist()):
            if self.coef[b] is None or k == 0:  # node 0 starts from rest: the task's alone
                continue
            s = (t + self.dt - self.t0[b]) / self.dT[b]
            out[j] = (self.spline.basis_at([s])[0] @ self.coef[b] - self.own(q[j])) / self.dt
        return out

    def first_guess(self, q, x_ref, dT: float) -> np.ndarray:
        """A minimum-norm rollout of the prediction's own stepping from q (nq): sample i's
        driven-joint velocities solve A u = [(x_ref,i (-) x(q_i-1)) / dT; 0] - c (A the task
        rows of J*, and W when the attitude is held, over the driven joints)."""
        split, space, m = self.fns.split, self.space, self.space.dim
        att = split.attitude_rows.size if self.hold else 0
        out, prev = np.empty((self.s.horizon, self.n)), np.array(q, dtype=float)
        for i, target in enumerate(x_ref):
            x, Jstar, W, G, _, _ = (np.asarray(a) for a in self.fns.geometry(prev))
            b, c = (np.asarray(a).ravel() for a in self.fns.momentum(prev))
            A = np.vstack([Jstar, W[:att]])[:, self.cols]
            rhs = np.concatenate([space.difference(x.ravel(), target) / dT, np.zeros(att)])
            u = np.zeros(split.actuated.size)
            u[self.cols] = np.linalg.pinv(A) @ (rhs - c[: m + att])
            v = np.zeros(self.robot.nv)
            v[split.base], v[split.actuated] = G @ u + b, u
            prev = pin.integrate(self.robot.model, prev, dT * v)
            out[i] = self.own(prev)
        return out

    def onto_path(self, q, seed, x_ref, iterations: int = 3) -> np.ndarray:
        """The warm start: the previous prediction's spline at the new sample times as it is
        (the SQP's first step puts it back on the path)."""
        return np.array(seed, dtype=float)
