"""ikopt.model.cache: the disk cache of the per-node derivative functions and their
compiled C code. Each test uses its own cache folder (``IKOPT_CACHE_DIR``) and the planar arm on
a tiny grid.

Tolerances: solutions with and without the cache, and compiled or interpreted, agree to 1e-9
[rad] (positions) and 1e-9 relative (objectives).
"""

from __future__ import annotations

import logging
import multiprocessing as mp

import numpy as np
import pytest

from ikopt.config import load_problem
from ikopt.model import cache
from ikopt.transcription.nlp import IpoptOptions, Transcription
from tests.helpers import PROBLEMS

TOL = 1e-9
INTERVALS = 8


def _problem():
    return load_problem(PROBLEMS / "global" / "case_1a.yaml")


def _solve(compiled: bool | None = False):
    prob = _problem()
    trans = Transcription(prob, INTERVALS, options=IpoptOptions(compiled=compiled))
    out = trans.solve(np.tile(prob.seed_configuration, (trans.nodes, 1)))
    return trans, out


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv("IKOPT_CACHE_DIR", str(tmp_path / "cache"))
    cache.clear_memory()
    yield tmp_path / "cache"
    cache.clear_memory()


def _agree(a, b) -> None:
    assert np.max(np.abs(a.Q - b.Q)) <= TOL
    assert abs(a.objective - b.objective) <= TOL * abs(b.objective)


def test_second_build_is_a_cache_hit_with_the_same_solution(folder):
    first, out_first = _solve()
    cache.clear_memory()
    second, out_second = _solve()
    assert (first.derivatives_source, second.derivatives_source) == ("built", "cache")
    _agree(out_second, out_first)


def test_no_cache_gives_the_cached_solution(folder, monkeypatch):
    _, cached = _solve()
    monkeypatch.setenv("IKOPT_CACHE_DIR", "off")
    cache.clear_memory()
    trans, uncached = _solve()
    assert trans.derivatives_source == "built"
    _agree(uncached, cached)


def test_model_change_misses_the_cache(folder):
    _solve()
    cache.clear_memory()
    prob = _problem()
    prob.robot.model.inertias[1].mass *= 1.5
    prob.robot.invalidate_functions()
    trans = Transcription(prob, INTERVALS, options=IpoptOptions(compiled=False))
    assert trans.derivatives_source == "built"
    assert len(list(folder.glob("*.casadi.json"))) == 2


def test_corrupt_cache_file_warns_and_rebuilds(folder, caplog):
    _, good = _solve()
    (path,) = folder.glob("*.casadi.json")
    path.write_text(path.read_text()[:1000])  # truncated
    cache.clear_memory()
    with caplog.at_level(logging.WARNING, logger="ikopt.model.cache"):
        trans, again = _solve()
    assert trans.derivatives_source == "built"
    assert any("does not load" in r.getMessage() for r in caplog.records)
    _agree(again, good)
    cache.clear_memory()
    assert _solve()[0].derivatives_source == "cache"  # the rebuilt file is whole again


def _fill(args) -> float:
    """A separate process's solve with the cache at ``path`` (compiled: as ``_solve``)."""
    path, compiled = args
    import os

    os.environ["IKOPT_CACHE_DIR"] = path
    cache.clear_memory()
    return _solve(compiled)[1].objective


def _in_processes(folder, compiled, count: int) -> list[float]:
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    with mp.get_context(method).Pool(count) as pool:
        return pool.map(_fill, [(str(folder), compiled)] * count)


def test_two_processes_fill_one_cache(folder):
    objectives = _in_processes(folder, False, 2)
    assert abs(objectives[0] - objectives[1]) <= TOL * abs(objectives[0])
    assert len(list(folder.glob("*.casadi.json"))) == 1
    assert not list(folder.glob("*.tmp"))
    assert _solve()[0].derivatives_source == "cache"


@pytest.mark.skipif(cache.compiler() is None, reason="no C compiler")
def test_compiled_and_interpreted_agree(folder):
    trans, compiled = _solve(compiled=None)
    assert trans.compiled
    _, interpreted = _solve(compiled=False)
    _agree(compiled, interpreted)


@pytest.mark.skipif(cache.compiler() is None, reason="no C compiler")
def test_corrupt_compiled_file_is_rebuilt(folder, caplog):
    _in_processes(folder, None, 1)  # compiled elsewhere: this process has not loaded the file
    (so,) = folder.glob("*.so")
    so.write_bytes(b"not a shared object")
    cache.clear_memory()
    with caplog.at_level(logging.WARNING, logger="ikopt.model.cache"):
        trans, _ = _solve(compiled=None)
    assert trans.compiled and trans.derivatives_source == "cache+compiled"
    assert any("does not load" in r.getMessage() for r in caplog.records)


def test_without_compiler_the_interpreted_path_is_used(folder, monkeypatch):
    monkeypatch.setenv("IKOPT_CC", "/nonexistent/cc")
    trans, out = _solve(compiled=None)
    assert not trans.compiled
    assert out.converged


# -- compiled batch functions (cache.compiled with a batch: the candidates' terms, projection
# and scoring) -----------------------------------------------------------------------------
BATCH = 16


def _projector(robot=None):
    """The planar3r projection terms compiled as one loop over BATCH configurations."""
    from ikopt.task.projection import BatchProjector

    prob = _problem()
    return BatchProjector(robot or prob.robot, prob.task, BATCH, compiled=True), prob.task


def _terms(projector, task):
    Q = np.random.default_rng(4).uniform(-2.0, 2.0, (BATCH, 3))
    return projector.terms(Q, task.start_value)


def _fill_batch(folder: str) -> list[float]:
    import os

    os.environ["IKOPT_CACHE_DIR"] = folder
    cache.clear_memory()
    e, J = _terms(*_projector())
    return [*e.ravel().tolist(), *J.ravel().tolist()]


needs_cc = pytest.mark.skipif(cache.compiler() is None, reason="no C compiler")


@needs_cc
def test_compiled_batch_is_a_cache_hit_with_the_same_values(folder):
    """A second process-like load (memory cleared) of a compiled batch function reuses its .so
    file and gives the same values (exactly); the interpreted map gives them too (1e-14)."""
    from ikopt.task.projection import BatchProjector

    first = _terms(*_projector())
    files = sorted(folder.glob("*.so"))
    cache.clear_memory()
    again = _terms(*_projector())
    assert sorted(folder.glob("*.so")) == files
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    prob = _problem()
    plain = _terms(BatchProjector(prob.robot, prob.task, BATCH), prob.task)
    for a, b in zip(first, plain, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)


@needs_cc
def test_compiled_batch_misses_after_a_model_change(folder):
    """A longer first link (another model) or another batch size compiles a new file, and the
    changed model's values are its own (the end effector moves by the added length)."""
    from ikopt.model import load_builtin
    from ikopt.task.projection import BatchProjector

    _terms(*_projector())
    assert len(list(folder.glob("*.so"))) == 1
    robot = load_builtin("planar3r")
    robot.model.jointPlacements[2].translation[0] += 0.1
    e_long, _ = _terms(*_projector(robot))
    assert len(list(folder.glob("*.so"))) == 2
    e_ref, _ = _terms(*_projector())
    assert np.max(np.abs(e_long - e_ref)) > 1e-3
    prob = _problem()
    BatchProjector(prob.robot, prob.task, BATCH + 1, compiled=True)
    assert len(list(folder.glob("*.so"))) == 3


@needs_cc
def test_corrupt_compiled_batch_file_warns_and_is_rebuilt(folder, caplog):
    """A compiled batch file that does not load logs a warning and is compiled again, with the
    same values as before (exactly)."""
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    with mp.get_context(method).Pool(1) as pool:  # compiled elsewhere: not loaded here
        (before,) = pool.map(_fill_batch, [str(folder)])
    (so,) = folder.glob("*.so")
    so.write_bytes(b"not a shared object")
    cache.clear_memory()
    with caplog.at_level(logging.WARNING, logger="ikopt.model.cache"):
        after = _terms(*_projector())
    assert any("does not load" in r.getMessage() for r in caplog.records)
    assert [*after[0].ravel().tolist(), *after[1].ravel().tolist()] == before


@needs_cc
def test_two_processes_fill_one_compiled_batch(folder):
    """Two processes compiling one batch function at once: one complete .so, no temporary
    files left, the same values in both (exactly)."""
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    with mp.get_context(method).Pool(2) as pool:
        a, b = pool.map(_fill_batch, [str(folder)] * 2)
    assert a == b
    assert len(list(folder.glob("*.so"))) == 1
    assert not [p for p in folder.iterdir() if ".build." in p.name or p.suffix == ".tmp"]


@needs_cc
def test_evaluation_flags_give_the_numbers_of_O0(folder, monkeypatch):
    """The batch functions' optimisation flags (EVALUATION_FLAGS, no fused multiply-add) give
    the numbers of -O0 bit for bit."""
    optimised = _terms(*_projector())
    monkeypatch.setenv("IKOPT_CFLAGS", "-O0")
    cache.clear_memory()
    plain = _terms(*_projector())
    assert len(list(folder.glob("*.so"))) == 2
    for a, b in zip(optimised, plain, strict=True):
        np.testing.assert_array_equal(a, b)
