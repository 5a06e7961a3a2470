"""Session fixtures: small result folders (short grids) of the Panda and of the planar arm,
written by ``ikopt run`` once per test session and shared by the view and export tests; the
derivative cache (:mod:`ikopt.model.cache`) in a folder of the session's own, never the user's."""

from __future__ import annotations

import os

# One BLAS thread (before numpy is imported; a value set by the caller wins): the matrices here
# are small, and on the shared 2-core machine OpenBLAS's spinning threads made one 202 x 303
# SVD (the variational planner's null space) take 36 ms to 2.2 s instead of 14 ms.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import signal
from pathlib import Path

import pytest
import yaml

# Ctrl-C as from a terminal even in a run started in the background (whose shell ignores
# SIGINT): the interruption tests send it to this process, and ikopt keeps an ignored signal
# ignored.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

from tests.helpers import PROBLEMS

try:  # the property tests' profiles (tests/test_property_inputs.py): a few examples per test by
    # default; `--hypothesis-profile=fuzz`: 700 per test, 2,100 in all. No example database
    # written into the checkout. A hang is caught by the tests' own guard (60 s per example,
    # HANG_S); the suite's profiles have no time deadline (a timed verdict would depend on the
    # machine's load: the examples take 0.01 to 0.5 s, seconds on a loaded 2-core machine);
    # the fuzz profile, run by hand to look for slow inputs, fails an example over 5 s.
    from datetime import timedelta

    from hypothesis import HealthCheck, settings

    # The default profile draws the same examples every run (derandomized: the suite stays
    # deterministic); the fuzz profile draws new ones each run (a failure prints its seed).
    _PROPERTY = {"deadline": None, "database": None,
                 "suppress_health_check": [HealthCheck.too_slow, HealthCheck.filter_too_much]}
    settings.register_profile("default", max_examples=12, derandomize=True, **_PROPERTY)
    settings.register_profile("fuzz", max_examples=700, derandomize=False, print_blob=True,
                              **{**_PROPERTY, "deadline": timedelta(seconds=5)})
    # CI's run: as many examples as "fuzz", the same ones every run, so that CI's verdict
    # depends on the code alone; "fuzz" draws new ones each run to look further
    settings.register_profile("ci", max_examples=700, derandomize=True, print_blob=True,
                              **_PROPERTY)
    settings.load_profile("default")
except ImportError:  # hypothesis is a dev dependency
    pass

#: IBGKP on short grids (intervals per level), few starts: several distinct optima on both
#: problems in a few seconds. The Panda's final step, 0.1 s, puts its nodes on a 1 kHz grid.
LEVELS = {"panda_line": [5, 10], "validation_line": [8, 16]}


@pytest.fixture(scope="session", autouse=True)
def session_cache(tmp_path_factory):
    """IKOPT_CACHE_DIR in a session temporary folder (tests that need another set their own),
    and PMKE's prediction solve interpreted (IKOPT_COMPILE_PREDICTION=0: compiling it takes
    seconds per prediction NLP; tests/test_prediction_solver.py compiles it and checks that it
    gives the interpreted solver's predictions)."""
    import os

    names = ("IKOPT_CACHE_DIR", "IKOPT_COMPILE_PREDICTION")
    old = {name: os.environ.get(name) for name in names}
    os.environ["IKOPT_CACHE_DIR"] = str(tmp_path_factory.mktemp("ikopt-cache"))
    os.environ["IKOPT_COMPILE_PREDICTION"] = "0"
    yield
    for name, value in old.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


def small_result(folder: Path, problem: str) -> Path:
    """Run IBGKP on short grids on ``problems/<problem>`` and return the result folder."""
    from ikopt.cli import main

    config = folder / f"{problem}.yaml"
    planner = {"kind": "ibgkp", "levels": LEVELS[problem], "initial_configurations": 8,
               "n_runs": 4, "processes": 1}  # fmt: skip
    doc = {
        "problem": str(PROBLEMS / f"{problem}.yaml"),
        "planner": planner,
        "output": {"figures": False},
        "seed": 0,
    }
    config.write_text(yaml.safe_dump(doc), encoding="utf-8")
    out = folder / f"{problem}_result"
    assert main(["run", str(config), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="session")
def panda_result(tmp_path_factory) -> Path:
    """The result folder of IBGKP on ``problems/panda_line.yaml`` with short grids."""
    return small_result(tmp_path_factory.mktemp("panda"), "panda_line")


@pytest.fixture(scope="session")
def planar_result(tmp_path_factory) -> Path:
    """The result folder of IBGKP on ``problems/validation_line.yaml`` with short grids."""
    return small_result(tmp_path_factory.mktemp("planar"), "validation_line")


@pytest.fixture(scope="session")
def variational_validation_run(tmp_path_factory) -> tuple[int, Path]:
    """``ikopt run configs/variational_validation.yaml --out <tmp> --no-figures``, run once per
    session (about 10 s): its exit code and result folder, read by tests/test_validation.py and
    tests/test_variational.py."""
    from ikopt.cli import main
    from tests.helpers import CONFIGS

    out = tmp_path_factory.mktemp("variational") / "result"
    rc = main(["run", str(CONFIGS / "variational_validation.yaml"), "--out", str(out),
               "--no-figures"])  # fmt: skip
    return rc, out
