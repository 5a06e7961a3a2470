"""The documentation site's sources: the API reference covers every exported name, the nav's
pages exist, the report sections the scripts write are each found once, and no user page
cites internal work items. (CI builds the site itself with ``mkdocs build --strict``.)"""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest
import yaml

import ikopt

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
DIRECTIVE = re.compile(r"^::: ([\w.]+)\s*$", re.MULTILINE)
REPORTS = ("REPRODUCTION.md", "BENCHMARKS.md")


def _resolve(path: str):
    """The object at the dotted ``path`` (a module, then attributes)."""
    parts = path.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for name in parts[k:]:
            obj = getattr(obj, name)
        return obj
    raise ImportError(path)


def _api_directives() -> dict[str, str]:
    """name -> dotted path of every ``::: path`` in the API reference pages."""
    out = {}
    for page in sorted((DOCS / "reference" / "api").glob("*.md")):
        for path in DIRECTIVE.findall(page.read_text(encoding="utf-8")):
            out[path.rsplit(".", 1)[-1]] = path
    return out


def test_the_api_reference_documents_every_exported_name():
    directives = _api_directives()
    missing = [n for n in ikopt.__all__ if n not in directives]
    assert not missing, f"add '::: module.NAME' to a page of docs/reference/api/ for {missing}"
    for name in ikopt.__all__:
        assert _resolve(directives[name]) is getattr(ikopt, name), (name, directives[name])


def _nav_pages(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    if isinstance(node, list):
        return [p for item in node for p in _nav_pages(item)]
    if isinstance(node, dict):
        return [p for value in node.values() for p in _nav_pages(value)]
    return []


def test_every_page_in_the_nav_exists():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    pages = [p for p in _nav_pages(config["nav"]) if not p.startswith("gallery/")]
    assert len(pages) > 30
    assert [p for p in pages if not (DOCS / p).is_file()] == []


def _markers(text: str) -> list[str]:
    return re.findall(r"<!-- ([\w-]+):start -->", text)


@pytest.mark.parametrize("report", REPORTS)
def test_each_generated_section_is_one_well_formed_block(report, tmp_path):
    from importlib.util import module_from_spec, spec_from_file_location

    # the scripts' helper module, wherever under scripts/ it lives
    helper = next(
        p for p in sorted((ROOT / "scripts").rglob("*.py"))
        if "def write_section(" in p.read_text(encoding="utf-8")
    )  # fmt: skip
    spec = spec_from_file_location("_report", helper)
    module = module_from_spec(spec)
    spec.loader.exec_module(module)
    text = (ROOT / report).read_text(encoding="utf-8")
    names = _markers(text)
    assert names and len(names) == len(set(names))
    for name in names:
        start, end = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
        assert text.count(start) == 1 and text.count(end) == 1, name
        assert text.index(start) < text.index(end), name
        copy = tmp_path / report
        copy.write_text(text, encoding="utf-8")
        module.write_section(copy, name, "NEW BODY")
        head, tail = text.split(start)[0], text.split(end)[1]
        assert copy.read_text(encoding="utf-8") == f"{head}{start}\nNEW BODY\n{end}{tail}"


def _written_sections() -> list[tuple[str, str, str]]:
    """``(script, report file, section name or f-string prefix)`` of every write_section call."""
    out = []
    for script in sorted((ROOT / "scripts").rglob("*.py")):
        for node in ast.walk(ast.parse(script.read_text(encoding="utf-8"))):
            if not (isinstance(node, ast.Call) and getattr(node.func, "id", "") == "write_section"):
                continue
            target, name = node.args[0], node.args[1]
            # the file it writes: ROOT / "REPRODUCTION.md", ROOT / "docs" / "improve.md", ...
            parts = [n.value for n in sorted(ast.walk(target), key=lambda n: getattr(n, "col_offset", 0))
                     if isinstance(n, ast.Constant) and isinstance(n.value, str)]  # fmt: skip
            report = next((r for r in REPORTS if r in ast.unparse(target)), "/".join(parts))
            if isinstance(name, ast.Constant):
                out.append((script.name, report, name.value))
            elif isinstance(name, ast.JoinedStr) and isinstance(name.values[0], ast.Constant):
                out.append((script.name, report, name.values[0].value + "*"))
    return out


def test_every_script_finds_its_section():
    sections = _written_sections()
    assert len(sections) > 20
    for script, report, name in sections:
        names = _markers((ROOT / report).read_text(encoding="utf-8"))
        found = any(n.startswith(name[:-1]) for n in names) if name.endswith("*") else name in names
        assert found, f"{script} writes section {name!r}, which {report} does not hold"


def test_no_user_page_cites_an_internal_work_item():
    pages = [ROOT / "README.md", *(ROOT / r for r in REPORTS), *DOCS.rglob("*.md")]
    pattern = re.compile(r"issue [0-9]|issues? #[0-9]|issues [0-9]", re.IGNORECASE)
    hits = [
        f"{p.relative_to(ROOT)}:{k}: {line.strip()}"
        for p in pages
        for k, line in enumerate(p.read_text(encoding="utf-8").splitlines(), start=1)
        if pattern.search(line)
    ]
    assert hits == []


def _hook(name: str):
    """A module of docs/_hooks (the site's build hooks), imported from its file."""
    from importlib.util import module_from_spec, spec_from_file_location

    spec = spec_from_file_location(f"docs_hook_{name}", DOCS / "_hooks" / f"{name}.py")
    module = module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_cli_reference_shows_every_command_and_option():
    import argparse

    from ikopt import cli

    text = _hook("cli_reference").render()
    parser = cli._parser()
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in subparsers.choices.items():
        assert f"## `ikopt {name}`" in text, name
        for action in sub._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"`{option}`" in text, (name, option)


def _records_in(tp) -> list:
    """The dataclasses inside the annotation ``tp`` (unions, tuples, mappings)."""
    import dataclasses
    import typing

    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        return [tp]
    return [r for arg in typing.get_args(tp) for r in _records_in(arg)]


def test_the_yaml_reference_shows_every_key_with_its_unit():
    import dataclasses
    import typing

    from ikopt.config import schema
    from ikopt.planners import PLANNERS

    text = _hook("yaml_reference").render()
    records = [schema.ProblemYaml, schema.RunYaml, schema.ParetoYaml, schema.CampaignYaml,
               schema.WorkspaceYaml, *(cls.settings_class for cls in PLANNERS.values())]  # fmt: skip
    seen = set()
    while records:
        cls = records.pop()
        if cls in seen:
            continue
        seen.add(cls)
        section = text.split(f"### {cls.__name__} {{#")[1].split("\n### ")[0]
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            row = next(r for r in section.splitlines() if r.startswith(f"| `{f.name}` |"))
            assert f.metadata.get("unit", "") in row, (cls.__name__, f.name)
            records += _records_in(hints[f.name])
    assert len(seen) > 20


def test_the_gallery_draws_an_examples_figures_by_running_it(tmp_path):
    import json
    import subprocess
    import sys

    out = tmp_path / "planar_replay"
    subprocess.run(
        [sys.executable, str(DOCS / "_hooks" / "run_example.py"),
         str(ROOT / "examples" / "planar_replay.py"), str(out)],
        check=True, cwd=ROOT,
    )  # fmt: skip
    meta = json.loads((out / "meta.json").read_text(encoding="utf-8"))
    assert [f["file"] for f in meta["figures"]] == ["figure_1.png", "figure_2.png"]
    assert all((out / f["file"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in meta["figures"])
    assert "replay: success" in (out / "output.txt").read_text(encoding="utf-8")
