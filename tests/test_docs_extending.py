"""The Python blocks of docs/extending.md run as written, in order, in one namespace (with a
``problem`` loaded), and the extensions they register work; the registries are restored
afterwards so the page's names do not leak into other tests."""

from __future__ import annotations

import re

import pytest

import ikopt
from ikopt.config.registry import COSTS
from ikopt.config.task_spaces import TASK_SPACES
from ikopt.planners import LOCAL_METHODS, PLANNERS
from tests.helpers import PROBLEMS, ROOT

PAGE = ROOT / "docs" / "extending.md"


@pytest.fixture
def registries():
    saved = [(r, dict(r)) for r in (COSTS, TASK_SPACES, PLANNERS, LOCAL_METHODS)]
    yield
    for registry, copy in saved:
        registry.clear()
        registry.update(copy)


def test_the_page_python_blocks_run_and_register(registries):
    """Every block runs; the page's planner, local method and task space then solve the
    validation line (status success) and its cost passes its own check."""
    blocks = re.findall(r"```python\n(.*?)```", PAGE.read_text(encoding="utf-8"), re.S)
    assert len(blocks) >= 6
    ns = {"problem": ikopt.load_problem(PROBLEMS / "validation_line.yaml")}
    for block in blocks:
        exec(compile(block, str(PAGE), "exec"), ns)
    assert ns["result"].success and ns["result"].planner == "local:diagonal"
    assert ikopt.plan(ns["problem"], "pointwise_ik", dt=0.05).success
    assert {"plane_xy", "squared_acceleration"} <= set(TASK_SPACES) | set(COSTS)
