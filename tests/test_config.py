"""Problem and run loading: every bad input is refused with exit status 2 and one line on stderr
that names the file, the key and the value (no traceback), and ``run`` writes nothing."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from ikopt.cli import main
from ikopt.config import load_problem
from ikopt.errors import ConfigError
from tests.helpers import PROBLEMS

VALID = PROBLEMS / "validation_line.yaml"
CHAIN = PROBLEMS / "custom_chain_line.yaml"
REPLAY_CSV = PROBLEMS.parent / "configs" / "data" / "quickstart_lsv.csv"


def _set(path: tuple, value):
    """An edit of a YAML mapping: set the value at a path of keys and list indices."""

    def edit(data):
        node = data
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value

    return edit


def _fixed_off_start() -> str:
    """The distance [m] of fk(0, 0, 0) = (sum of lengths, 0) from the start (0.4678, 0)."""
    return f"{abs(0.176 + 0.176 + 0.1375 - 0.4678):.4g} m off"


# name: (source problem, edit, key, value as shown, what the reason must say)
BAD_PROBLEMS = {
    "unknown_top_level_key": (VALID, _set(("nmae",), "foo"), "nmae", "'foo'", "unknown key"),
    "unknown_nested_key": (
        VALID, _set(("task", "lenght"), 0.4), "task.lenght", "0.4", "unknown key"
    ),
    "wrong_type": (
        VALID, _set(("task", "duration"), "one"), "task.duration", "'one'", "expected a number"
    ),
    "negative_mass": (
        CHAIN, _set(("robot", "chain", "links", 1, "mass"), -0.615),
        "robot.chain.links[1].mass", "-0.615", "negative",
    ),
    "negative_length": (
        CHAIN, _set(("robot", "chain", "links", 0, "length"), -0.176),
        "robot.chain.links[0].length", "-0.176", "positive",
    ),
    "start_out_of_reach": (
        VALID, _set(("task", "start"), [2.0, 0.0]), "task.start", "[2.0, 0.0]", "out of reach"
    ),
    "fixed_start_off_the_path": (
        VALID, _set(("initial",), {"kind": "fixed", "configuration": [0.0, 0.0, 0.0]}),
        "initial.configuration", "[0.0, 0.0, 0.0]", _fixed_off_start(),
    ),
    "position_limits_crossed": (
        VALID,
        _set(("constraints",), {"joint_position": {"lower": [1.0, -2.0, -2.0],
                                                   "upper": [-1.0, 2.0, 2.0]}}),
        "constraints.joint_position.lower", "[1.0, -2.0, -2.0]", "above upper limit",
    ),
    "chain_limits_crossed": (
        CHAIN, _set(("robot", "chain", "links", 2, "lower"), 2.5),
        "robot.chain.links[2].lower", "2.5", "above upper limit",
    ),
    "missing_urdf": (
        VALID, _set(("robot",), {"urdf": "nope.urdf", "ee_frame": "ee"}),
        "robot.urdf", "'nope.urdf'", "no such file",
    ),
    "unknown_cost": (VALID, _set(("cost",), "energy"), "cost", "'energy'", "unknown cost"),
    "final_off_the_path_end": (
        VALID, _set(("final",), {"configuration": [0.0, 0.0, 0.0]}),
        "final.configuration", "[0.0, 0.0, 0.0]", "off the path's end",
    ),
    "final_wrong_length": (
        VALID, _set(("final",), {"configuration": [0.0, 0.0]}),
        "final.configuration", "[0.0, 0.0]", "expected 3 values",
    ),
    "final_unknown_key": (
        VALID, _set(("final",), {"configuration": [0.0, 0.0, 0.0], "velocity": 0.0}),
        "final.velocity", "0.0", "unknown key",
    ),
}  # fmt: skip

# name: (file text, key, value as shown, reason)
BAD_TEXT = {
    "not_yaml": ("name: x\ntask: [unclosed\n", "<yaml>", "'line ", "not valid YAML"),
    "list_not_mapping": ("- name: x\n- task: {}\n", "<top>", "'list'", "must hold a mapping"),
}


def write_problem(tmp_path: Path, name: str) -> Path:
    """Write the bad problem ``name`` into ``tmp_path``."""
    if name in BAD_TEXT:
        path = tmp_path / f"{name}.yaml"
        path.write_text(BAD_TEXT[name][0], encoding="utf-8")
        return path
    source, edit, *_ = BAD_PROBLEMS[name]
    data = yaml.safe_load(source.read_text(encoding="utf-8"))
    edit(data)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def expected(name: str) -> tuple[str, str, str]:
    return (BAD_TEXT[name] if name in BAD_TEXT else BAD_PROBLEMS[name][1:])[-3:]


def write_run(tmp_path: Path, problem, planner: dict, name: str = "run") -> Path:
    path = tmp_path / f"{name}.yaml"
    doc = {"problem": str(problem), "planner": planner, "output": {"figures": False}}
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def assert_refused(rc: int, err: str, path: Path, key: str, value: str, reason: str) -> None:
    """Exit status 2 and one stderr line naming file, key and value, without a traceback."""
    assert rc == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert path.name in line, line
    assert f"{key} = {value}" in line, line
    assert reason in line, line


ALL_BAD = [*BAD_PROBLEMS, *BAD_TEXT]


def test_valid_problem_is_accepted(capsys):
    """The unmodified validation problem validates with exit status 0 (sanity of the fixtures)."""
    assert main(["validate", str(VALID)]) == 0
    assert "valid problem" in capsys.readouterr().out


def test_rewritten_problems_are_valid(tmp_path, capsys):
    """The two source problems, round-tripped through yaml.safe_dump, still validate."""
    for source in (VALID, CHAIN):
        path = tmp_path / source.name
        path.write_text(yaml.safe_dump(yaml.safe_load(source.read_text())), encoding="utf-8")
        assert main(["validate", str(path)]) == 0, capsys.readouterr().err


@pytest.mark.parametrize("name", ALL_BAD)
def test_validate_refuses_bad_problem(name, tmp_path, capsys):
    """`ikopt validate` on a bad problem: status 2, one line naming file, key and value."""
    path = write_problem(tmp_path, name)
    rc = main(["validate", str(path)])
    out, err = capsys.readouterr()
    assert_refused(rc, err, path, *expected(name))
    assert out == ""


@pytest.mark.parametrize("name", ALL_BAD)
def test_run_refuses_bad_problem_and_writes_nothing(name, tmp_path, capsys, monkeypatch):
    """`ikopt run` on a config naming a bad problem: status 2, one line, no output folder."""
    monkeypatch.chdir(tmp_path)
    problem = write_problem(tmp_path, name)
    config = write_run(tmp_path, problem, {"kind": "replay", "trajectory": str(REPLAY_CSV)})
    out_dir = tmp_path / "results" / "out"
    rc = main(["run", str(config), "--out", str(out_dir)])
    _, err = capsys.readouterr()
    assert_refused(rc, err, problem, *expected(name))
    assert not (tmp_path / "results").exists()


BAD_RUNS = {
    "unknown_planner": ({"kind": "magic"}, "planner.kind", "'magic'", "unknown planner"),
    "missing_replay_file": (
        {"kind": "replay", "trajectory": "missing.csv"},
        "planner.trajectory", "'missing.csv'", "no such file",
    ),
    "unknown_planner_setting": (
        {"kind": "replay", "trajectory": str(REPLAY_CSV), "tolerance": 1.0},
        "planner.tolerance", "1.0", "unknown key",
    ),
}  # fmt: skip


@pytest.mark.parametrize("name", list(BAD_RUNS))
@pytest.mark.parametrize("command", ["validate", "run"])
def test_bad_run_config_is_refused(name, command, tmp_path, capsys, monkeypatch):
    """A bad planner section: status 2, one line naming file, key and value; nothing written."""
    monkeypatch.chdir(tmp_path)
    planner, key, value, reason = BAD_RUNS[name]
    config = write_run(tmp_path, VALID, planner, name=name)
    extra = ["--out", str(tmp_path / "results" / "out")] if command == "run" else []
    rc = main([command, str(config), *extra])
    _, err = capsys.readouterr()
    assert_refused(rc, err, config, key, value, reason)
    assert not (tmp_path / "results").exists()


def test_run_config_with_missing_problem_is_refused(tmp_path, capsys):
    """A run config naming a problem file that does not exist: status 2, key `problem`."""
    config = write_run(tmp_path, "no_such_problem.yaml", {"kind": "magic"})
    rc = main(["validate", str(config)])
    assert_refused(rc, capsys.readouterr().err, config, "problem", "'no_such_problem.yaml'",
                   "no such file")  # fmt: skip


def test_missing_config_file_is_refused(tmp_path, capsys):
    """Validating a file that does not exist: status 2, one line naming it."""
    path = tmp_path / "absent.yaml"
    rc = main(["validate", str(path)])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1
    assert "absent.yaml" in err
    assert "no such file" in err


def test_run_subprocess_has_no_traceback(tmp_path):
    """`python -m ikopt.cli run` on a bad config: status 2, one line, no traceback, no output."""
    problem = write_problem(tmp_path, "unknown_nested_key")
    config = write_run(tmp_path, problem, {"kind": "replay", "trajectory": str(REPLAY_CSV)})
    out_dir = tmp_path / "results" / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "ikopt.cli", "run", str(config), "--out", str(out_dir)],
        capture_output=True, text=True, cwd=tmp_path, timeout=120, check=False,
    )  # fmt: skip
    assert_refused(proc.returncode, proc.stderr, problem, *expected("unknown_nested_key"))
    assert proc.stdout == ""
    assert not (tmp_path / "results").exists()


def test_unparseable_urdf_is_one_line(tmp_path, capfd):
    """A URDF that exists but cannot be parsed: status 2 and one line on stderr (fd level)."""
    (tmp_path / "broken.urdf").write_text("<robot name='x'><link name='a'/>", encoding="utf-8")
    data = yaml.safe_load(VALID.read_text(encoding="utf-8"))
    data["robot"] = {"urdf": "broken.urdf", "ee_frame": "ee"}
    path = tmp_path / "broken_urdf.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    rc = main(["validate", str(path)])
    err = capfd.readouterr().err
    assert_refused(rc, err, path, "robot.urdf", "", "cannot be parsed")
    assert "broken.urdf" in err


def test_config_error_carries_key_and_value(tmp_path):
    """load_problem raises ConfigError whose source, key and value are the offending ones."""
    path = write_problem(tmp_path, "wrong_type")
    with pytest.raises(ConfigError) as info:
        load_problem(path)
    assert (info.value.source, info.value.key, info.value.value) == (str(path), "task.duration",
                                                                     "one")  # fmt: skip


def test_out_of_reach_reports_distance(tmp_path):
    """An unreachable start reports the closest distance found: 2.0 - 0.4895 m (to 1e-3 m)."""
    path = write_problem(tmp_path, "start_out_of_reach")
    with pytest.raises(ConfigError) as info:
        load_problem(path)
    reason = info.value.reason
    found = float(reason.split("found is ")[1].split(" m")[0])
    assert found == pytest.approx(2.0 - (0.176 + 0.176 + 0.1375), abs=1e-3)
    assert np.isfinite(found)
