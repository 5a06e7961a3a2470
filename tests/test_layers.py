"""The layer contract (pyproject.toml, import-linter) holds and no module imports itself back
through others: the library is a stack, YAML sits on top."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import grimp

ROOT = Path(__file__).resolve().parents[1]


def test_import_linter_contracts_are_kept():
    tool = Path(sys.executable).parent / "lint-imports"  # installed by the dev extra
    out = subprocess.run([str(tool)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:]
    assert "Contracts: 2 kept, 0 broken." in out.stdout


def strongly_connected(graph, modules: list[str]) -> list[list[str]]:
    """Tarjan's strongly connected components of the import graph, larger than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph.find_modules_directly_imported_by(v):
            if not w.startswith("ikopt"):
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for m in modules:
        if m not in index:
            visit(m)
    return out


def test_no_import_cycle():
    graph = grimp.build_graph("ikopt")
    modules = sorted(m for m in graph.modules if m.startswith("ikopt"))
    assert strongly_connected(graph, modules) == []


def test_cycle_finder_finds_a_planted_cycle():
    edges = {"ikopt.a": {"ikopt.b"}, "ikopt.b": {"ikopt.a"}, "ikopt.c": {"ikopt.a"}}

    class Graph:
        def find_modules_directly_imported_by(self, m):
            return edges.get(m, set())

    assert strongly_connected(Graph(), ["ikopt.a", "ikopt.b", "ikopt.c"]) == [
        ["ikopt.a", "ikopt.b"]
    ]
