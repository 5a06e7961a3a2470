"""PMKE with a near-global first prediction (``pmke_global``).

The thesis's PMKE (:mod:`ikopt.local.predictive`) warm-starts every prediction from the
previous one and its first one from a pseudoinverse rollout of the current configuration: a
local method, it stays in the homotopy class that rollout lies in. On the chapter 6 campaign
the global optimum (IBGKP from the same start) is often in another class (a joint winding the
other way), which no later update reaches: even a prediction over the whole path is then
+30 % and more above it (REPRODUCTION.md, "Why the horizon alone is not it").

``pmke_global`` keeps PMKE's prediction NLP, spline and updates, and replaces only the first
prediction, made at t = 0 before the arm moves, by a multi-start over the first window (with
h dT >= T, the planner's default for ``pmke_global``: the whole path, then a window shrinking to
end at T, dT = (T - t) / h):

1. ``candidates`` weighted-pseudoinverse rollouts (eq. 3-8, random SPD weights as IBGKP's GKP
   candidates, full error correction, ``substeps`` Euler steps per prediction step) from the
   current configuration, sampled at the h prediction times, plus PMKE's own first guess;
2. each scored by the prediction NLP's objective (its coarse kinetic-energy sum);
3. the ``solves`` best solved by Ipopt on the same NLP (Ipopt, not the SQP of the updates:
   from far-off guesses the un-convexified SQP diverges; measured on c1_line_7_8pi_070 at
   h = 10, hard tracking, from 32 rollouts: the SQP converged from 5 of them within 20
   iterations, Ipopt from all 32); the lowest converged objective is the first prediction.

The updates after it are PMKE's (warm-started SQP, ``max_iter`` iterations each).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.local.engine import weighted_rollouts
from ikopt.local.methods import random_spd
from ikopt.local.predictive import PredictionSettings, PredictiveSecondary
from ikopt.model.robot import Robot
from ikopt.settings import Settings, field, positive


@dataclass(frozen=True)
class GlobalStartSettings(Settings):
    """The multi-start first prediction of ``pmke_global``: ``candidates`` rollouts [-],
    ``solves`` Ipopt solves of the best-scored ones [-], ``substeps`` Euler steps of a rollout
    per prediction step [-], the weights' ``seed``, Ipopt's ``max_iter`` and ``tol``; and the
    updates' warm start: ``projection`` Gauss-Newton iterations moving the previous
    prediction's spline samples onto the new reference samples (PMKE: 3; 0 = the samples as
    they are, the default: with hard tracking the SQP's first step puts them on the path)."""

    candidates: int = field(1024, check=positive, reason="must be positive",
                            doc="weighted-pseudoinverse rollouts scored at t = 0")  # fmt: skip
    solves: int = field(8, check=positive, reason="must be positive",
                        doc="Ipopt solves of the best-scored rollouts")  # fmt: skip
    substeps: int = field(10, check=positive, reason="must be positive",
                          doc="rollout Euler steps per prediction step dT")  # fmt: skip
    seed: int = field(0, doc="seed of the rollouts' random SPD weights")
    max_iter: int = field(200, check=positive, reason="must be positive", doc="Ipopt max_iter")
    tol: float = field(1e-10, check=positive, reason="must be positive", doc="Ipopt tol")
    projection: int = field(0, check=lambda k: k >= 0, reason="cannot be negative",
                            doc="Gauss-Newton iterations of an update's warm start")  # fmt: skip


def rollouts(robot: Robot, task, q: np.ndarray, weights: np.ndarray, dT: float, h: int,
             substeps: int) -> np.ndarray:  # fmt: skip
    """Weighted-pseudoinverse trajectories from q [rad] with each weight (C, n, n), Euler at
    dT / substeps [s] with full error correction, sampled at dT, ..., h dT: (C, h, n) [rad]
    (NaN where a rollout failed)."""
    C = len(weights)
    run = weighted_rollouts(robot, [task] * C, np.repeat(q[None], C, 0), weights, dT / substeps,
                            substeps, duration=h * dT)  # fmt: skip
    Q = run.q[:, 1 : h + 1]
    Q[run.nodes < h * substeps + 1] = np.nan
    return Q


class GlobalPredictiveSecondary(PredictiveSecondary):
    """PMKE's secondary task (:class:`ikopt.local.predictive.PredictiveSecondary`) whose first
    prediction of each trajectory is the multi-start of the module doc. ``first_times`` holds
    those predictions' wall times [s] (also counted in ``update_times``)."""

    def __init__(self, robot: Robot, tasks, settings: PredictionSettings, dt: float,
                 start: GlobalStartSettings = GlobalStartSettings(), scene=None) -> None:  # fmt: skip
        super().__init__(robot, tasks, settings, dt, scene)
        self.start = start
        opts = {"print_time": False,
                "ipopt": {"print_level": 0, "sb": "yes", "max_iter": start.max_iter,
                          "tol": start.tol}}  # fmt: skip
        self.ipopt = ca.nlpsol("prediction_start", "ipopt", self.nlp.problem, opts)
        self.first_times: list[float] = []

    def replan(self, b, t, q, qd, qdd) -> None:
        if self.coef[b] is not None:
            super().replan(b, t, q, qd, qdd)
            return
        s = self.s
        dT = min(s.step, (self.tasks[b].duration - t) / s.horizon)  # PMKE's first window
        times = t + dT * np.arange(1, s.horizon + 1)
        x_ref = self.tasks[b].reference(times).value
        start = self._clock()
        Q = self.first_prediction(b, q, x_ref, dT)
        elapsed = self._clock() - start
        self.update_times.append(elapsed)
        self.first_times.append(elapsed)
        self._adopt(b, t, q, qd, qdd, Q, dT)

    def onto_path(self, q, seed, x_ref, iterations: int | None = None) -> np.ndarray:
        """PMKE's warm-start projection (:meth:`PredictiveSecondary.onto_path`) with
        ``iterations`` Gauss-Newton iterations (default: the settings' ``projection``; 0: the
        seed as it is)."""
        k = self.start.projection if iterations is None else iterations
        return np.array(seed, dtype=float) if k == 0 else super().onto_path(q, seed, x_ref, k)

    def guesses(self, b: int, q: np.ndarray, x_ref: np.ndarray, dT: float) -> np.ndarray:
        """The candidate first predictions (C + 1, h, n) [rad]: PMKE's own guess (a
        pseudoinverse rollout onto the samples) and the weighted-pseudoinverse rollouts."""
        h, st = self.s.horizon, self.start
        rng = np.random.default_rng(st.seed)
        W = random_spd(st.candidates, self.n, rng)
        own = self.onto_path(q, np.repeat(q[None], h, axis=0), x_ref, 3)  # PMKE's first guess
        return np.concatenate([own[None], rollouts(self.robot, self.tasks[b], q, W, dT, h,
                                                   st.substeps)])  # fmt: skip

    def first_prediction(self, b: int, q: np.ndarray, x_ref: np.ndarray, dT: float):
        """The lowest-objective converged Ipopt solution from the ``solves`` best-scored
        guesses (h, n) [rad], or None when none converged."""
        p = np.concatenate([q, x_ref.reshape(-1), [dT]])
        G = self.guesses(b, q, x_ref, dT)
        finite = np.all(np.isfinite(G), axis=(1, 2))
        scores = np.full(len(G), np.inf)
        if finite.any():
            F = self.nlp.objective.map(int(finite.sum()))(G[finite].reshape(-1, G[0].size).T,
                                                           np.repeat(p[:, None], finite.sum(), 1))  # fmt: skip
            scores[finite] = np.asarray(F).ravel()
        order = [i for i in np.argsort(scores, kind="stable") if np.isfinite(scores[i])]
        best, best_f = None, np.inf
        bounds = {"lbx": self.nlp.lbx, "ubx": self.nlp.ubx}
        for i in order[: self.start.solves]:
            sol = self.ipopt(x0=G[i].reshape(-1), p=p, lbg=self.nlp.lbg, ubg=self.nlp.ubg,
                             **bounds)  # fmt: skip
            f = float(sol["f"])
            if self.ipopt.stats()["success"] and f < best_f:
                best, best_f = np.asarray(sol["x"]).reshape(self.h_shape), f
        return best

    @property
    def h_shape(self) -> tuple[int, int]:
        """The shape (h, n) of a prediction."""
        return (self.s.horizon, self.n)
