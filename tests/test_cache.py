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
