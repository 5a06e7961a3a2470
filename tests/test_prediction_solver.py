"""The compiled prediction solve (ikopt.local.prediction_solver) against the interpreted CasADi
solver it replaces: the same predictions, success flags and guess replacements from the same
inputs, the same PMKE trajectory, and the interpreted fallback when compiling is switched off."""

from __future__ import annotations

import numpy as np
import pytest

from ikopt.local import LSV, EngineSettings, prediction_solver, run_batch
from ikopt.local.predictive import PredictionNlp, PredictionSettings, PredictiveSecondary

from .test_predictive import DT, prediction_case, problem


@pytest.fixture
def compiling(monkeypatch):
    """Compiled prediction solves for this test (the session keeps them interpreted); skipped
    when no C compiler is found."""
    monkeypatch.setenv("IKOPT_COMPILE_PREDICTION", "1")
    if prediction_solver.unavailable() is not None:
        pytest.skip(f"no compiled prediction solve: {prediction_solver.unavailable()}")


@pytest.mark.parametrize("hard_tracking", [False, True])
def test_compiled_solve_equals_interpreted(compiling, hard_tracking):
    """From the planner's guess and 20 random guesses (0.5 rad) around a planar3r state on the
    0.40 m line, the compiled solve returns the interpreted solver's prediction (1e-12 rad),
    success flag and guess replacements (``ascents``), in the penalty and the hard form."""
    r, _, q0, x_ref, guess, _, _ = prediction_case(False)
    s = PredictionSettings(hard_tracking=hard_tracking)
    nlp = PredictionNlp(r, problem("planar3r").task, s)
    assert nlp.compiled is not None
    rng = np.random.default_rng(3)
    guesses = [guess] + [q0 + rng.uniform(-0.5, 0.5, guess.shape) for _ in range(20)]
    oks = []
    for g in guesses:
        before = nlp.ascents
        Q_c, _, ok_c = nlp.solve(q0, x_ref, s.step, g)
        replaced = nlp.ascents - before
        Q_i, _, ok_i = nlp.solve_interpreted(q0, x_ref, s.step, g)
        assert ok_c == ok_i and nlp.ascents - before == 2 * replaced
        np.testing.assert_allclose(Q_c, Q_i, rtol=0, atol=1e-12)
        oks.append(ok_c)
    assert any(oks)
    assert (nlp.ascents > 0) == (not hard_tracking)  # the guard acts in the penalty form only


def test_compiled_solve_reports_failure_as_interpreted(compiling):
    """With two SQP iterations allowed, the solve from the converged prediction succeeds and
    those from random guesses (0.3 rad) stop before converging: the compiled solve's success
    flag equals the interpreted solver's ``stats()`` on every guess (both outcomes occur) and
    its point equals the interpreted one (1e-12 rad)."""
    r, _, q0, x_ref, guess, Q, _ = prediction_case(False)
    s = PredictionSettings(max_iter=2)
    nlp = PredictionNlp(r, problem("planar3r").task, s)
    rng = np.random.default_rng(5)
    flags = []
    for g in [Q, guess] + [q0 + rng.uniform(-0.3, 0.3, guess.shape) for _ in range(10)]:
        Q_c, _, ok_c = nlp.solve(q0, x_ref, s.step, g)
        Q_i, _, ok_i = nlp.solve_interpreted(q0, x_ref, s.step, g)
        assert ok_c == ok_i
        np.testing.assert_allclose(Q_c, Q_i, rtol=0, atol=1e-12)
        flags.append(ok_c)
    assert True in flags and False in flags


def test_compiled_pmke_trajectory_equals_interpreted(compiling):
    """A whole PMKE run on the planar3r 0.40 m line: the same joint trajectory with the compiled
    and the interpreted solve (1e-12 rad), the same failures, 20 updates each."""
    p = problem("planar3r")
    runs = []
    for compiled in (True, False):
        sec = PredictiveSecondary(p.robot, [p.task], PredictionSettings(), DT)
        assert sec.nlp.compiled is not None
        if not compiled:
            sec.nlp.compiled = None
        run = run_batch(p.robot, LSV(), [p.task], p.initial.configuration[None],
                        EngineSettings(indices=False), secondary=sec)  # fmt: skip
        runs.append((run.q, sec.failures, len(sec.update_times)))
    np.testing.assert_allclose(runs[0][0], runs[1][0], rtol=0, atol=1e-12)
    assert runs[0][1:] == runs[1][1:] and runs[0][2] == 20


def test_interpreted_without_compiler(monkeypatch):
    """IKOPT_COMPILE=0: no compiled solve is built, and ``ikopt info``'s line says why."""
    monkeypatch.setenv("IKOPT_COMPILE_PREDICTION", "1")
    monkeypatch.setenv("IKOPT_COMPILE", "0")
    r, s, *_ = prediction_case(False)
    assert PredictionNlp(r, problem("planar3r").task, s).compiled is None
    assert prediction_solver.describe() == "PMKE prediction solve: interpreted (IKOPT_COMPILE=0)"


def test_pmci_stays_interpreted(compiling):
    """PMCI's index cost is not compiled (see the module's docstring)."""
    r, *_ = prediction_case(False)
    nlp = PredictionNlp(r, problem("planar3r").task, PredictionSettings(horizon=1, cost="indices"))
    assert nlp.compiled is None
