"""The prediction NLP's solve and its checks as one compiled CasADi function.

After the guess, an update of :class:`ikopt.local.predictive.PredictiveSecondary` solves the
prediction NLP with ``sqpmethod``/``qrqp`` from it, reads the solver's success, and, in PMKE's
penalty form, compares the solution's cost with the guess's when the guess keeps the limits.
Called from Python these are several CasADi calls and a ``stats()`` dictionary per update, most of
an update's time on a 7-joint arm. Here they are one MX function of (q0, guess, x_ref, dT): the
same ``sqpmethod`` solver object, the guess's cost (the solver's own ``nlp_fg``), the limit check
of :meth:`PredictionNlp.keeps_limits_graph` and the solver's convergence test re-evaluated at
the returned point. CasADi generates C for all of it (sqpmethod with qrqp can be code-generated),
compiled and cached by :func:`ikopt.model.cache.compiled`.

The generated code runs the same algorithm on the same expressions as the interpreted solver:
from the same guess it returns the same prediction (measured bit for bit on the benchmark lines,
tests/test_prediction_solver.py checks 1e-12). Two things the interpreted solver's ``stats()``
report are not available from generated code: the iteration count (recorded as -1) and the
success flag, re-evaluated here as sqpmethod decides it: the returned point meets tol_pr on the
bounds and constraints and tol_du on the gradient of the Lagrangian with the returned
multipliers, both from the solver's own ``nlp_jac_fg`` (sqpmethod returns the iterate at which
that test passed; otherwise it stopped at max_iter or on a vanishing step, which it does not count
as a success).

Flags: ``$IKOPT_CFLAGS``, else ``-O2`` (not the node functions' ``-O0``: generated ``-O0`` code
of the SQP loop and qrqp was measured slower than CasADi's own compiled solver on the Panda's
larger windows; ``-O2`` rather than ``-O1``: the same predictions to the bit (no fast-math, no
FMA contraction on the baseline x86-64 target), the Panda's Table 6-2 solve 13 % faster in a
trajectory, and since pmke_global's per-sample Hessian the largest generated solve compiles
in seconds; BENCHMARKS.md). Only PMKE (the kinetic cost) is compiled: PMCI's index cost
(symbolic eigenvalues) took about a minute to compile at ``-O1`` for a 1.35x faster update.
Without a compiler (``IKOPT_COMPILE=0``, none on the PATH, the cache off) or with
``IKOPT_COMPILE_PREDICTION=0`` this module is not used: the update calls the interpreted solver,
as before.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ikopt.model import cache

#: Compiler flags of the prediction solve when ``$IKOPT_CFLAGS`` is unset.
FLAGS = "-O2"


def unavailable(nlp=None) -> str | None:
    """Why the prediction solve is not compiled (None: it is), for ``nlp`` or in general."""
    if cache.cache_dir() is None:
        return "cache off: IKOPT_CACHE_DIR=off"
    if cache.compiler(FLAGS) is None:
        return "IKOPT_COMPILE=0" if cache.switched_off("IKOPT_COMPILE") else "no C compiler"
    if cache.switched_off("IKOPT_COMPILE_PREDICTION"):
        return "IKOPT_COMPILE_PREDICTION=0"
    if nlp is not None and nlp.s.cost != "kinetic":
        return "PMCI's index cost is not compiled"
    return None


def describe() -> str:
    """One line for ``ikopt info``: whether PMKE's prediction solve runs compiled code."""
    why = unavailable()
    how = (
        f"compiled C ({' '.join(cache.compiler(FLAGS))})" if why is None else f"interpreted ({why})"
    )
    return f"PMKE prediction solve: {how}"


class CompiledSolve:
    """The compiled solve of one :class:`ikopt.local.predictive.PredictionNlp` (from
    :meth:`build`, which returns None when no compiled code is available)."""

    def __init__(self, fn: ca.Function, nlp) -> None:
        self.fn, self.nlp = fn, nlp
        n, h, m = nlp.n, nlp.h, nlp.task.value_size
        # numpy arrays the compiled function reads and writes in place (CasADi's function
        # buffer: no conversion per call); (n, h) column-major is (h, n) row-major
        self._q0, self._guess, self._x_ref = np.zeros(n), np.zeros((h, n)), np.zeros((h, m))
        self._dT, self._Q, self._scalars = np.zeros(1), np.zeros((h, n)), np.zeros((4, 1))
        self._buffer, self._evaluate = fn.buffer()
        for i, a in enumerate((self._q0, self._guess, self._x_ref, self._dT)):
            self._buffer.set_arg(i, memoryview(a))
        self._buffer.set_res(0, memoryview(self._Q))
        for i in range(4):
            self._buffer.set_res(1 + i, memoryview(self._scalars[i]))

    @staticmethod
    def build(nlp) -> CompiledSolve | None:
        """The compiled solve of ``nlp``, or None (see :func:`unavailable`, or compiling
        failed)."""
        if unavailable(nlp) is not None:
            return None
        fn = solve_function(nlp)
        native = cache.compiled(fn, FLAGS)
        if native is fn:  # compiling failed: the interpreted solver stays
            return None
        return CompiledSolve(native, nlp)

    def solve(self, q0: np.ndarray, x_ref: np.ndarray, dT: float, guess: np.ndarray):
        """As :meth:`PredictionNlp.solve`: predicted configurations (h, n) [rad] from the guess
        (h, n) [rad] with the current configuration q0 [rad], references x_ref (h, m) and step
        dT [s]; iterations (-1: generated code does not report them) and success."""
        self._q0[:], self._guess[:], self._x_ref[:], self._dT[0] = q0, guess, x_ref, dT
        self._evaluate()
        Q = self._Q.copy()
        f, f_guess, keeps, ok = self._scalars[:, 0]
        ok = bool(ok > 0.5)
        if ok and self.nlp.guards_ascent() and keeps > 0.5:
            Q = self.nlp.better(Q, float(f), guess, float(f_guess))
        return Q, -1, ok


def _violation(z, lb, ub):
    """Largest bound violation of z, as sqpmethod's casadi_max_viol (0 when none; infinite
    bounds are never violated)."""
    return ca.mmax(ca.fmax(ca.fmax(lb - z, z - ub), 0))


def solve_function(nlp) -> ca.Function:
    """The MX function (q0 (n), guess (n, h), x_ref (m, h), dT) -> (Q (n, h), f, f_guess,
    keeps, success) of ``nlp``: its solver from the guess, the guess's cost, whether the guess
    keeps the limits (1/0) and the solver's convergence test at the returned point (1/0)."""
    n, h, m = nlp.n, nlp.h, nlp.task.value_size
    q0, guess = ca.MX.sym("q0", n), ca.MX.sym("guess", n, h)
    x_ref, dT = ca.MX.sym("x_ref", m, h), ca.MX.sym("dT")
    p = ca.vertcat(q0, ca.vec(x_ref), dT)
    bounds = {"lbx": nlp.lbx, "ubx": nlp.ubx} if nlp.limited else {}
    sol = nlp.solver(x0=ca.vec(guess), p=p, lbg=nlp.lbg, ubg=nlp.ubg, **bounds)
    x, lam_x, lam_g = sol["x"], sol["lam_x"], sol["lam_g"]
    # the solver's own functions: the same code as its iterations, generated once
    f_guess = nlp.solver.get_function("nlp_fg")(ca.vec(guess), p)[0]
    _, grad_f, g, jac_g = nlp.solver.get_function("nlp_jac_fg")(x, p)
    du_inf = ca.norm_inf(ca.vec(grad_f) + jac_g.T @ lam_g + lam_x)
    lbx, ubx = (nlp.lbx, nlp.ubx) if nlp.limited else (-np.inf, np.inf)
    pr_inf = _violation(x, lbx, ubx)
    if g.numel():
        pr_inf = ca.fmax(pr_inf, _violation(g, nlp.lbg, nlp.ubg))
    ok = ca.logic_and(pr_inf < nlp.tolerance, du_inf < nlp.tolerance)
    keeps = nlp.keeps_limits_graph(q0, ca.vec(guess), dT)
    return ca.Function(
        "prediction_solve", [q0, guess, x_ref, dT],
        [ca.reshape(x, n, h), sol["f"], f_guess, keeps, ok],
        ["q0", "guess", "x_ref", "dT"], ["Q", "f", "f_guess", "keeps", "success"],
    )  # fmt: skip
