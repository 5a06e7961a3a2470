"""The package as installed: the shipped problems, configs and examples (one copy, under
ikopt/data, with the clone's top-level folders linking to it), their built-in names at every
loader and at the CLI, ``ikopt configs``, ``ikopt examples`` (copying one out never replaces a
file), ``ikopt --version``, the licence metadata, the help texts and the progress lines written
when stderr is not a terminal. (scripts/check_wheel.sh builds and installs the wheel itself.)"""

from __future__ import annotations

import argparse
import hashlib
import re
import sys
from pathlib import Path

import pytest
import yaml

import ikopt
from ikopt import shipped
from ikopt.cli import ProgressBar, _parser, main

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "ikopt" / "data"


@pytest.fixture
def empty_folder(tmp_path, monkeypatch):
    """The current folder is an empty one outside the clone."""
    folder = tmp_path / "empty"
    folder.mkdir()
    monkeypatch.chdir(folder)
    return folder


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# -- one copy of the shipped files ------------------------------------------------------------------


@pytest.mark.parametrize("name", ["problems", "configs", "examples"])
def test_top_level_folders_are_the_shipped_ones(name):
    """problems/, configs/ and examples/ of a clone are the package's ikopt/data folders (links),
    not copies: the same files, by the same path."""
    top = ROOT / name
    assert top.resolve() == (DATA / name).resolve()
    assert shipped.data_dir().resolve() == DATA.resolve()


def test_package_data_covers_every_shipped_file():
    """Every file under ikopt/data has a suffix that pyproject's package-data ships (so the
    wheel holds it: scripts/check_wheel.sh checks the built wheel itself)."""
    tomllib = pytest.importorskip("tomllib")
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = config["tool"]["setuptools"]["package-data"]["ikopt.data"]
    suffixes = {p.removeprefix("**/*") for p in patterns}
    files = [p for p in DATA.rglob("*") if p.is_file() and "__pycache__" not in p.parts]
    assert len(files) > 100
    assert {p.suffix for p in files} <= suffixes, sorted({p.suffix for p in files} - suffixes)


def test_licence_and_version_metadata():
    """pyproject declares the licence in the SPDX form with its file (setuptools >= 77), the
    LICENSE file is that licence, and the version is read from ikopt.__version__."""
    tomllib = pytest.importorskip("tomllib")
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    project = config["project"]
    assert project["license"] == "BSD-3-Clause" and project["license-files"] == ["LICENSE"]
    assert "setuptools>=77" in config["build-system"]["requires"]
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("BSD 3-Clause License") and "Neither the name of" in text
    assert project["dynamic"] == ["version"]
    assert config["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "ikopt.__version__"}


def test_changelog_speaks_to_users():
    """CHANGELOG.md exists, has a section for this version and cites no work items."""
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert f"## {ikopt.__version__}" in text
    assert not re.search(r"issue\s*#?\d|#\d+", text, flags=re.IGNORECASE)


# -- built-in names ----------------------------------------------------------------------------------


def test_loaders_take_built_in_names_from_any_folder(empty_folder):
    """From an empty folder: load_run("quickstart") reads the shipped config (and the problem it
    names relative to itself), load_problem("validation_line") the shipped problem, the same
    files as the clone's paths."""
    run = ikopt.load_run("quickstart")
    by_path = ikopt.load_run(DATA / "configs" / "quickstart.yaml")
    assert run.problem.name == by_path.problem.name == "validation_line"
    assert run.problem.describe() == by_path.problem.describe()
    problem = ikopt.load_problem("validation_line")
    assert Path(problem.source).resolve() == (ROOT / "problems" / "validation_line.yaml").resolve()
    clone = ikopt.load_problem(ROOT / "problems" / "validation_line.yaml")
    assert {**problem.describe(), "source": ""} == {**clone.describe(), "source": ""}
    assert ikopt.load_problem("chapter6/c1_line_pi_010").name
    assert not any(empty_folder.iterdir())


def test_a_config_of_the_users_may_name_a_shipped_problem(tmp_path):
    """problem: validation_line in a config of the user's (no such file beside it) is the
    shipped problem; a file of that name beside the config would win."""
    config = tmp_path / "mine.yaml"
    config.write_text(yaml.safe_dump({"problem": "validation_line",
                                      "planner": {"kind": "local", "method": "lsv"}}),
                      encoding="utf-8")  # fmt: skip
    assert ikopt.load_run(config).problem.name == "validation_line"


def test_an_unknown_name_is_one_line_with_the_closest(empty_folder, capsys):
    """ikopt run quickstar: exit 2, one line naming it and suggesting quickstart; nothing
    written."""
    assert main(["run", "quickstar"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("ikopt: error: quickstar: <file> = 'quickstar': no such file")
    assert "did you mean quickstart?" in err[0]
    assert not any(empty_folder.iterdir())


def test_validate_takes_built_in_names(empty_folder, capsys):
    assert main(["validate", "quickstart"]) == 0
    assert main(["validate", "validation_line"]) == 0
    out = capsys.readouterr().out
    assert "valid run config (ibgkp): validation_line" in out and "valid problem" in out


def test_configs_lists_every_shipped_name(capsys):
    """ikopt configs prints every shipped config and problem by the name the loaders take."""
    assert main(["configs"]) == 0
    listed = {line.strip() for line in capsys.readouterr().out.splitlines()}
    configs = {p.relative_to(DATA / "configs").with_suffix("").as_posix()
               for p in (DATA / "configs").rglob("*.yaml")}  # fmt: skip
    problems = {p.relative_to(DATA / "problems").with_suffix("").as_posix()
                for p in (DATA / "problems").rglob("*.yaml")}  # fmt: skip
    assert {"quickstart", "global/case_1a", "validation_line"} <= configs | problems
    assert configs | problems <= listed


# -- examples ----------------------------------------------------------------------------------------


def test_examples_lists_every_example(capsys):
    assert main(["examples"]) == 0
    out = capsys.readouterr().out
    names = sorted(p.stem for p in (DATA / "examples").glob("*.py"))
    assert len(names) >= 10
    for name in names:
        assert re.search(rf"^{name}\s+\S", out, flags=re.MULTILINE), name


def test_examples_copy_writes_the_shipped_file(tmp_path, capsys):
    """ikopt examples copy planar_local DIR makes DIR and writes the example there, byte for
    byte."""
    target = tmp_path / "new" / "folder"
    assert main(["examples", "copy", "planar_local", str(target)]) == 0
    copied = target / "planar_local.py"
    assert copied.read_bytes() == (DATA / "examples" / "planar_local.py").read_bytes()
    assert sorted(p.name for p in target.iterdir()) == ["planar_local.py"]


def test_examples_copy_never_replaces_a_users_file(empty_folder, capsys):
    """A file of the example's name in the folder (the user's edited copy): exit 2, one line,
    the file byte-identical, nothing else written."""
    mine = empty_folder / "planar_local.py"
    mine.write_text("# my own edits\n", encoding="utf-8")
    before = sha256(mine)
    assert main(["examples", "copy", "planar_local"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exists already: not replaced" in err[0], err
    assert sha256(mine) == before
    assert sorted(p.name for p in empty_folder.iterdir()) == ["planar_local.py"]


def test_examples_copy_refuses_an_unknown_name_and_a_file_as_folder(tmp_path, capsys):
    assert main(["examples", "copy", "planar_locl", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no such example" in err and "did you mean planar_local" in err
    a_file = tmp_path / "a_file"
    a_file.write_text("x", encoding="utf-8")
    assert main(["examples", "copy", "planar_local", str(a_file)]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err
    assert a_file.read_text(encoding="utf-8") == "x"


# -- CLI texts ---------------------------------------------------------------------------------------


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"ikopt {ikopt.__version__}"


def _commands(parser: argparse.ArgumentParser):
    """(name, parser) of the top parser and every subcommand, nested ones too."""
    yield "ikopt", parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                for inner, p in _commands(sub):
                    yield f"{name}" if inner == "ikopt" else f"{name} {inner}", p


def test_every_argument_has_help_and_no_rest_markup():
    """Every argument of every command has a help text, no help shows reST backticks, and every
    command's description is whole sentences (it ends with a full stop)."""
    for name, parser in _commands(_parser()):
        text = parser.format_help()
        assert "``" not in text and ":mod:" not in text and ":class:" not in text, name
        if name != "ikopt":
            assert parser.description and parser.description.endswith("."), name
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for choice in action._choices_actions:
                    assert choice.help, (name, choice.dest)
                continue
            assert action.help and action.help != argparse.SUPPRESS, (name, action.dest)


def test_top_help_lists_the_exit_statuses(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "exit statuses:" in out
    for status in ("0", "1", "2", "3", "130"):
        assert re.search(rf"^  {status}\s+\S", out, flags=re.MULTILINE), status
    assert out.rstrip().endswith(".") or out.rstrip().endswith(")")


# -- progress off a terminal ---------------------------------------------------------------------------


def test_progress_off_a_terminal_is_one_line_per_tenth(capsys):
    """Not on a terminal (and without --progress) the progress callback writes whole lines, one
    when the work starts and one per tenth done: 11 lines for 20 tasks, the last at 20/20."""
    bar = ProgressBar("campaign", enabled=False)
    for done in range(1, 21):
        bar(done, 20)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 11
    assert lines[0].startswith("campaign: 1/20 done (5%)")
    assert lines[-1].startswith("campaign: 20/20 done (100%)")
    assert all("\r" not in line for line in lines)


def test_a_run_writes_progress_lines_to_stderr_off_a_terminal(tmp_path, capsys):
    """ikopt run with stderr not a terminal (captured here): IBGKP's progress as lines."""
    assert not sys.stderr.isatty()
    config = tmp_path / "run.yaml"
    config.write_text(yaml.safe_dump({
        "problem": str(DATA / "problems" / "validation_line.yaml"),
        "planner": {"kind": "ibgkp", "levels": [50], "initial_configurations": 4, "n_runs": 4,
                    "processes": 1},
        "output": {"figures": False},
    }), encoding="utf-8")  # fmt: skip
    assert main(["run", str(config), "--out", str(tmp_path / "out"), "--no-view"]) == 0
    err = capsys.readouterr().err.splitlines()
    progress = [line for line in err if line.startswith("ibgkp: ")]
    assert progress and progress[-1].startswith("ibgkp: 4/4 done (100%)"), err
