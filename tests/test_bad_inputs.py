"""Bad inputs found by trying the tool as a new user would (issue 14), each refused with one
line and exit status 2, and the documented exit statuses of the command line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import ikopt
from ikopt import cli
from ikopt.errors import ProblemError

ROOT = Path(__file__).resolve().parents[1]
VALIDATION = ROOT / "problems" / "validation_line.yaml"


def ikopt_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ikopt.cli", *args], capture_output=True, text=True,
        cwd=cwd or ROOT, timeout=120,
    )  # fmt: skip


def one_line(out: subprocess.CompletedProcess) -> str:
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert "Traceback" not in out.stderr
    return lines[0]


def write_problem(tmp_path: Path, **changes) -> Path:
    data = yaml.safe_load(VALIDATION.read_text())
    data.update(changes)
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_file_that_is_not_utf8_text(tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"name: x\n\xff\xfe\x00\x81 garbage")
    out = ikopt_cli("validate", str(path))
    assert out.returncode == 2
    assert (
        one_line(out)
        == f"ikopt: error: {path}: <file> = 'byte 8': not UTF-8 text (is it a YAML file?)"
    )


def test_a_path_out_of_reach_names_its_first_unreachable_time_and_point(tmp_path):
    # the planar arm reaches 0.49 m from its base; the line ends 2 m away
    path = write_problem(tmp_path, task={"kind": "line", "start": [0.4678, 0.0], "end": [2.0, 0.0],
                                         "duration": 1.0})  # fmt: skip
    out = ikopt_cli("validate", str(path))
    assert out.returncode == 2
    line = one_line(out)
    assert line.startswith(f"ikopt: error: {path}: task = {{'t_s': ")
    assert "the path leaves the reach of planar3r at t = " in line
    t = float(line.split("'t_s': ")[1].split(",")[0])
    # the first sample beyond 0.49 m along the smooth profile (the reach is about 0.49 m)
    problem_path = ikopt.Line(np.array([0.4678, 0.0]), np.array([1.0, 0.0]),
                              ikopt.SmoothProfile(2.0 - 0.4678, 1.0))  # fmt: skip
    x = problem_path.sample(t).x[0, 0]
    assert 0.48 < x < 0.52


def test_a_path_out_of_reach_from_python(tmp_path):
    base = ikopt.load_problem(VALIDATION)
    far = ikopt.PositionTask(
        ikopt.Line(np.array([0.4678, 0.0]), np.array([1.0, 0.0]), ikopt.SmoothProfile(1.5, 1.0)),
        axes=(0, 1),
    )
    with pytest.raises(ProblemError, match=r"^problem 'far': task = .*leaves the reach"):
        ikopt.Problem("far", base.robot, far, costs=[ikopt.KineticEnergy()])


def test_a_reachable_path_passes_the_reach_check():
    problem = ikopt.load_problem(ROOT / "problems" / "panda_line.yaml")
    assert problem.task.duration > 0


def write_run(tmp_path: Path, planner: dict) -> Path:
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump({"problem": str(VALIDATION), "planner": planner}))
    return path


@pytest.mark.parametrize(
    ("planner", "key", "what"),
    [
        ({"kind": "local", "method": "lsv", "dt": 1.0e-9}, "planner.dt", "steps of the run"),
        ({"kind": "ibgkp", "final_dt": 1.0e-9}, "planner.final_dt", "nodes of the final grid"),
        ({"kind": "ibgkp", "levels": [10, 100000]}, "planner.levels", "nodes of the final grid"),
        (
            {"kind": "ibgkp", "candidates": 10**9},
            "planner.candidates",
            "the candidate trajectories would need",
        ),
        ({"kind": "ibgkp", "n_runs": 10**7}, "planner.n_runs", "multi-start runs"),
        ({"kind": "variational", "dt": 1.0e-9}, "planner.dt", "nodes of the output grid"),
    ],
)
def test_grids_too_large_are_refused_before_allocation(tmp_path, planner, key, what):
    out = ikopt_cli("validate", str(write_run(tmp_path, planner)))
    assert out.returncode == 2
    line = one_line(out)
    assert line.startswith(f"ikopt: error: {tmp_path / 'run.yaml'}: {key} = ")
    assert what in line and "(at most" in line


def test_info_takes_a_urdf_with_its_end_effector_frame():
    from ikopt.model.builtin import example_robot_data_path

    # (the Panda's own URDF has a mimic finger joint: refused unless locked in a robot YAML)
    urdf = example_robot_data_path("ur_description/urdf/ur5_robot.urdf")
    out = ikopt_cli("info", str(urdf), "--ee-frame", "tool0")
    assert out.returncode == 0, out.stderr
    assert "end effector: tool0" in out.stdout
    out = ikopt_cli("info", str(urdf))
    assert out.returncode == 2
    assert "a URDF robot needs its end-effector frame" in one_line(out)


def test_info_takes_a_chain_yaml(tmp_path):
    data = yaml.safe_load((ROOT / "problems" / "custom_chain_line.yaml").read_text())
    chain = tmp_path / "arm.yaml"
    chain.write_text(yaml.safe_dump(data["robot"]))
    out = ikopt_cli("info", str(chain))
    assert out.returncode == 0, out.stderr
    assert "joints:" in out.stdout


def test_info_names_an_unknown_robot():
    out = ikopt_cli("info", "no_such_arm")
    assert out.returncode == 2
    assert one_line(out).startswith("ikopt: error: command line: robot.builtin = 'no_such_arm'")


def test_exit_status_3_when_the_planner_does_not_succeed_and_the_result_is_written(tmp_path):
    problem = write_problem(tmp_path, constraints={"joint_velocity": 0.5})  # LSV breaks it
    run = tmp_path / "run.yaml"
    run.write_text(yaml.safe_dump({"problem": str(problem),
                                   "planner": {"kind": "local", "method": "lsv"}}))  # fmt: skip
    out = ikopt_cli("run", str(run), "--out", str(tmp_path / "out"), "--no-figures", "--no-view")
    assert out.returncode == 3, out.stderr
    assert (tmp_path / "out" / "result.json").is_file()
    assert "infeasible" in out.stdout


def test_exit_status_0_on_success(tmp_path):
    run = write_run(tmp_path, {"kind": "local", "method": "lsv", "feedback_gain": 50.0})
    out = ikopt_cli("run", str(run), "--out", str(tmp_path / "out"), "--no-figures", "--no-view")
    assert out.returncode == 0, out.stderr


def test_exit_status_1_on_an_internal_error(monkeypatch, capsys):
    def broken(args):
        raise RuntimeError("a bug")

    monkeypatch.setitem(cli.COMMANDS, "validate", broken)
    assert cli.main(["validate", "x.yaml"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "RuntimeError: a bug" in err
    assert err.strip().splitlines()[-1].startswith("ikopt: internal error")
