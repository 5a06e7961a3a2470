"""The scripts under scripts/, by purpose: benchmarks (``scripts/bench``), the thesis's
reproduction (``scripts/reproduce``), the independent reference solvers
(``scripts/reference``) and the generators of inputs (``scripts/generate``). Each script (a
module with a ``__main__`` entry) answers ``python -m scripts.GROUP.NAME --help`` from the
repository root: it imports (so a renamed name it uses fails here, not in a long reproduction
run) and parses its arguments, exit 0 with its usage. None edits ``sys.path`` or imports a
private name; no function but the listed ones is over 60 lines."""

from __future__ import annotations

import ast
import subprocess
import sys

import pytest

from tests.helpers import ROOT

GROUPS = ("bench", "reproduce", "reference", "generate")
SCRIPTS = sorted(
    p for p in (ROOT / "scripts").rglob("*.py") if '__name__ == "__main__"' in p.read_text("utf-8")
)


def _module(path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts)


def test_every_script_is_in_a_purpose_folder():
    """Every script lives in one of the four folders (found: at least 25)."""
    assert len(SCRIPTS) >= 25
    outside = [p.name for p in SCRIPTS if p.parent.name not in GROUPS]
    assert not outside, f"move {outside} into scripts/{{{','.join(GROUPS)}}}/"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: str(p.relative_to(ROOT / "scripts")))
def test_script_help(script):
    """``python -m scripts.GROUP.NAME --help`` exits 0 and prints its usage."""
    done = subprocess.run(
        [sys.executable, "-m", _module(script), "--help"], capture_output=True, text=True,
        cwd=ROOT, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "usage:" in done.stdout


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def test_no_script_edits_sys_path_or_imports_a_private_name():
    """No ``sys.path`` edit and no import of a private module or name in scripts/."""
    bad = []
    for path in sorted((ROOT / "scripts").rglob("*.py")):
        text = path.read_text("utf-8")
        if "sys.path.insert" in text or "sys.path.append" in text:
            bad.append(f"{path.name}: sys.path")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [*node.module.split("."), *(a.name for a in node.names)]
                bad += [f"{path.name}: from {node.module} {n}" for n in names if _private(n)]
    assert not bad, bad


#: The functions over 60 lines the scripts still have (script, function): to be split; a new
#: one fails the test below, and so does a listed one once it is short (remove it here).
LONG_FUNCTIONS = {
    ("bench_global.py", "main"),
    ("bench_ibgkp_profile.py", "case_1a_choices"),
    ("bench_ibgkp_profile.py", "main"),
    ("bench_ibgkp_speed.py", "main"),
    ("bench_peers.py", "main"),
    ("bench_peers.py", "__init__"),
    ("bench_pmke.py", "main"),
    ("reference_dense.py", "main"),
    ("reproduce_floating.py", "main"),
    ("reproduce_global.py", "main"),
    ("reproduce_local.py", "main"),
    ("reproduce_validation.py", "main"),
    ("reproduce_workspace.py", "notes"),
    ("reproduce_workspace.py", "main"),
}


def test_no_new_function_over_60_lines():
    """Functions in scripts/ stay within 60 lines, but for the listed ones."""
    long = set()
    for path in sorted((ROOT / "scripts").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            is_function = isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            if is_function and node.end_lineno - node.lineno + 1 > 60:
                long.add((path.name, node.name))
    assert long == LONG_FUNCTIONS, (sorted(long - LONG_FUNCTIONS), sorted(LONG_FUNCTIONS - long))
