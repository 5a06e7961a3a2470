"""The scripts under scripts/, by purpose: benchmarks (``scripts/bench``), the thesis's
reproduction (``scripts/reproduce``), the independent reference solvers
(``scripts/reference``) and the generators of inputs (``scripts/generate``). Each script (a
module with a ``__main__`` entry) answers ``python -m scripts.GROUP.NAME --help`` from the
repository root: it imports (so a renamed name it uses fails here, not in a long reproduction
run), parses its arguments and exits 0 with its usage. None edits ``sys.path`` or uses a
private name; no function is over 60 lines."""

from __future__ import annotations

import ast
import runpy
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
def test_script_help(script, monkeypatch, capsys):
    """``python -m scripts.GROUP.NAME --help`` exits 0, prints its usage and writes nothing
    into the repository's top folder (a script that took ``--help`` for its output folder
    once wrote a whole audit into ``./--help``). Run in this process as ``python -m`` runs it
    (``runpy``: the module as ``__main__``, from the repository root): what is checked is the
    script's imports and argument parser, not the interpreter's start, which
    ``test_script_help_as_a_process`` checks (a fresh process per script paid 1-8 s of imports
    on a loaded machine; at their top level the scripts only import and define, see
    ``test_scripts_do_their_work_under_the_main_guard``, so nothing is left behind here)."""
    before = set(ROOT.iterdir())
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(sys, "argv", [str(script), "--help"])
    with pytest.raises(SystemExit) as done:
        runpy.run_module(_module(script), run_name="__main__", alter_sys=True)
    out = capsys.readouterr()
    assert done.value.code == 0, out.err
    assert "usage:" in out.out
    assert set(ROOT.iterdir()) <= before, sorted(p.name for p in set(ROOT.iterdir()) - before)


def test_script_help_as_a_process():
    """One script's ``--help`` as a fresh ``python -m`` process from the repository root
    (the form every script's usage line gives): it exits 0 with its usage."""
    done = subprocess.run(
        [sys.executable, "-m", "scripts.bench.bench_startup", "--help"], capture_output=True,
        text=True, cwd=ROOT, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "usage:" in done.stdout


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _misuses(tree: ast.AST) -> list[str]:
    """Each private import, private attribute (``x._name`` on anything but ``self``/``cls``:
    the scripts' own private state is reached through ``self``, so any other is ikopt's) and
    ``sys.path`` use in a parsed script, as ``line: what``."""
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [*node.module.split("."), *(a.name for a in node.names)]
            bad += [f"{node.lineno}: from {node.module} import {n}" for n in names if _private(n)]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
            bad += [f"{node.lineno}: import {n}" for n in names if any(map(_private, n.split(".")))]
        elif isinstance(node, ast.Attribute):
            base = ast.unparse(node.value)
            if _private(node.attr) and base not in ("self", "cls"):
                bad.append(f"{node.lineno}: {base}.{node.attr}")
            if node.attr == "path" and base == "sys":
                bad.append(f"{node.lineno}: sys.path")
        elif isinstance(node, ast.Call) and ast.unparse(node.func) in ("getattr", "setattr"):
            names = [a.value for a in node.args[1:2] if isinstance(a, ast.Constant)]
            bad += [f"{node.lineno}: {ast.unparse(node.func)} {n!r}"
                    for n in names if isinstance(n, str) and _private(n)]  # fmt: skip
    return bad


def test_the_private_name_check_finds_each_kind():
    """The check below flags a private import, a private attribute, getattr of a private name
    and a ``sys.path`` edit, and passes public code and ``self._x``."""
    code = (
        "import sys\nfrom ikopt.local import _x\nfrom ikopt._y import z\nimport ikopt._w\n"
        "a = t._node_map()\nsys.path.insert(0, 'x')\ngetattr(t, '_q')\n"
        "self._ok = t.public(); cls._ok2 = 1; super().__init__()\n"
    )
    found = sorted(b.split(": ", 1)[1] for b in _misuses(ast.parse(code)))
    assert found == sorted(
        [
            "from ikopt.local import _x",
            "from ikopt._y import _y",
            "import ikopt._w",
            "t._node_map",
            "sys.path",
            "getattr '_q'",
        ]
    )


def test_no_script_edits_sys_path_or_uses_a_private_name():
    """No ``sys.path`` edit and no private ikopt name (imported, or as an attribute) in
    scripts/."""
    bad = []
    for path in sorted((ROOT / "scripts").rglob("*.py")):
        rel = path.relative_to(ROOT)
        bad += [f"{rel}:{b}" for b in _misuses(ast.parse(path.read_text("utf-8")))]
    assert not bad, bad


def test_no_function_over_60_lines():
    """Every function in scripts/ is within 60 lines (a long one is split into named steps)."""
    long = []
    for path in sorted((ROOT / "scripts").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            is_function = isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            if is_function and node.end_lineno - node.lineno + 1 > 60:
                long.append(f"{path.relative_to(ROOT)}: {node.name}")
    assert not long, long


def test_scripts_do_their_work_under_the_main_guard():
    """At a script's top level only its docstring, imports, definitions, assignments and the
    ``if __name__ == "__main__"`` guard (a try only around an import): importing it for
    ``--help`` runs nothing."""
    bad = []
    for path in SCRIPTS:
        for i, node in enumerate(ast.parse(path.read_text("utf-8")).body):
            plain = (ast.Import, ast.ImportFrom, ast.FunctionDef, ast.ClassDef, ast.Assign,
                     ast.AnnAssign)  # fmt: skip
            docstring = (
                i == 0 and isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
            )
            guard = isinstance(node, ast.If) and "__main__" in ast.unparse(node.test)
            import_try = isinstance(node, ast.Try) and all(
                isinstance(s, (ast.Import, ast.ImportFrom))
                for s in [*node.body, *(s for h in node.handlers for s in h.body)]
            )
            if not (isinstance(node, plain) or docstring or guard or import_try):
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: {type(node).__name__}")
    assert not bad, bad
