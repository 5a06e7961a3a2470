"""The ``local`` planner through the command line: result folders of the shipped configs, refused
settings and robots (exit 2, one clear message), and singular and stopped runs as results."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from ikopt.cli import main
from ikopt.local import LSE, EngineSettings, run_batch
from ikopt.model import load_builtin
from ikopt.task import Line, PositionTask, SmoothProfile

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
PROBLEMS = ROOT / "problems"
Q4 = [-0.2014, 0.6027588142, -0.6478515673]  # configuration 4 of Table 6-1 [rad]
REACH = 0.176 + 0.176 + 0.1375  # planar3r reach [m]


def write_yaml(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def run_config(tmp_path: Path, problem: Path, **planner) -> Path:
    """A run config in tmp_path for ``problem`` with the local planner and these settings."""
    return write_yaml(
        tmp_path / "run.yaml",
        {"problem": str(problem), "planner": {"kind": "local", **planner}},
    )


def outward_problem(tmp_path: Path, **task) -> Path:
    """A planar3r problem whose smooth 0.1 m line from (0.4678, 0) along +x leaves the workspace,
    from the fixed configuration 4."""
    spec = {"kind": "line", "start": [0.4678, 0.0], "direction": 0.0, "length": 0.1,
            "check_reach": False}  # fmt: skip
    spec.update(duration=1.0, **task)
    return write_yaml(
        tmp_path / "outward.yaml",
        {
            "name": "outward_line",
            "robot": "planar3r",
            "task": spec,
            "initial": {"kind": "fixed", "configuration": Q4},
        },
    )


def solve(config: Path, out: Path) -> int:
    return main(["run", str(config), "--out", str(out), "--no-figures"])


def result(out: Path) -> dict:
    return json.loads((out / "result.json").read_text(encoding="utf-8"))


# -- shipped configs -------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["lsv", "lmke", "lse"])
def test_shipped_config_succeeds(tmp_path, method):
    """configs/local_<method>.yaml exits 0 and writes result.json with status success, the method
    in details and no rule fired."""
    out = tmp_path / "x"
    assert solve(CONFIGS / f"local_{method}.yaml", out) == 0
    doc = result(out)
    assert doc["status"] == "success"
    assert doc["planner"] == f"local:{method}"
    assert doc["details"]["method"] == method
    assert doc["details"]["rule"] is None and doc["details"]["singular"] is False
    assert (out / "trajectory.npz").is_file()


def test_written_trajectory_is_the_engine_run(tmp_path):
    """The written trajectory equals run_batch's LSE run of the same line with the same settings
    (dt, feedback, damping passed through; 1e-12)."""
    problem = PROBLEMS / "chapter6" / "c4_line_7_8pi_040.yaml"
    config = run_config(tmp_path, problem, method="lse", dt=0.002, feedback_gain=5.0, damping=0.01)
    out = tmp_path / "x"
    assert solve(config, out) == 0
    written = np.load(out / "trajectory.npz")
    r = load_builtin("planar3r")
    x0 = np.array([0.4678, 0.0])
    angle = 2.74889357189
    line = Line(x0, np.array([np.cos(angle), np.sin(angle)]), SmoothProfile(0.4, 1.0))
    task = PositionTask(line, axes=(0, 1))
    run = run_batch(
        r, LSE(damping=0.01), [task], np.array([Q4]), EngineSettings(dt=0.002, feedback_gain=5.0)
    )
    np.testing.assert_allclose(written["t"], run.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(written["q"], run.q[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(written["qd"], run.qd[0], rtol=0, atol=1e-12)


def test_index_ranges_reported(tmp_path):
    """details.indices gives min <= max for the five indices of a successful run."""
    out = tmp_path / "x"
    assert solve(CONFIGS / "local_lsv.yaml", out) == 0
    indices = result(out)["details"]["indices"]
    assert set(indices) == {
        "manipulability",
        "dynamic_manipulability",
        "condition_number",
        "worst_case_velocity",
        "spectral_radius",
    }
    for name, span in indices.items():
        assert 0 < span["min"] <= span["max"], name


# -- refused input ---------------------------------------------------------------------------------
def test_unknown_method_refused(tmp_path, capsys):
    """method 'foo' exits 2, names planner.method and 'foo' on stderr and writes nothing."""
    config = run_config(tmp_path, PROBLEMS / "validation_line.yaml", method="foo")
    out = tmp_path / "x"
    assert solve(config, out) == 2
    err = capsys.readouterr().err
    assert "planner.method" in err and "'foo'" in err
    assert "lsv" in err and "lmke" in err and "lse" in err
    assert not out.exists()


def test_floating_base_runs_the_attitude_constrained_method(tmp_path, capsys):
    """The local planner on problems/floating_line.yaml (planar floating base) runs LSV on the
    attitude-constrained generalised Jacobian: success, the base yaw held to 1e-9 rad."""
    config = run_config(tmp_path, PROBLEMS / "floating_line.yaml", method="lsv")
    out = tmp_path / "x"
    assert solve(config, out) == 0, capsys.readouterr().err
    data = np.load(out / "trajectory.npz")
    assert np.max(np.abs(data["q"][:, 2] - data["q"][0, 2])) < 1e-9


def test_floating_base_refused_by_a_fixed_base_planner(tmp_path, capsys):
    """IBGKP on problems/floating_line.yaml exits 2 in one line saying the base is floating."""
    config = tmp_path / "ib.yaml"
    config.write_text(f"problem: {PROBLEMS / 'floating_line.yaml'}\nplanner:\n  kind: ibgkp\n")
    out = tmp_path / "x"
    assert solve(config, out) == 2
    err = capsys.readouterr().err
    assert "floating base" in err and "planar3r_floating" in err and "ibgkp" in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("key", "value"),
    [("damping", -0.1), ("feedback_gain", -1.0), ("dt", 0.0), ("power_limit", 0.0)],
)
def test_bad_numeric_setting_refused(tmp_path, capsys, key, value):
    """A negative damping or feedback gain, or a non-positive dt or power limit, exits 2 naming
    planner.<key>."""
    config = run_config(tmp_path, PROBLEMS / "validation_line.yaml", method="lsv", **{key: value})
    assert solve(config, tmp_path / "x") == 2
    assert f"planner.{key}" in capsys.readouterr().err


def test_missing_method_refused(tmp_path, capsys):
    """A local planner without a method exits 2 naming planner.method."""
    config = run_config(tmp_path, PROBLEMS / "validation_line.yaml")
    assert solve(config, tmp_path / "x") == 2
    assert "planner.method" in capsys.readouterr().err


# -- singular and stopped runs are results ---------------------------------------------------------
def test_singular_run_reported(tmp_path):
    """A line leaving the workspace exits 3 (not solved, result written) with status 'singular', rule power and its time
    within 5 ms of the reference crossing the reach circle (about 0.353 s)."""
    config = run_config(tmp_path, outward_problem(tmp_path), method="lsv")
    out = tmp_path / "x"
    assert solve(config, out) == 3
    doc = result(out)
    assert doc["status"] == "singular" and doc["success"] is False
    assert doc["details"]["singular"] is True
    rule = doc["details"]["rule"]
    assert rule["kind"] == "power"
    # Smooth profile: s(t) = 0.0217 m at t where |x| = REACH; found on a 1e-5 s grid.
    t = np.linspace(0.0, 1.0, 100001)
    s = SmoothProfile(0.1, 1.0)(t)[0]
    t_cross = t[np.argmax(0.4678 + s >= REACH)]
    assert abs(rule["time_s"] - t_cross) <= 0.005
    assert "power" in doc["message"]
    assert len(np.load(out / "trajectory.npz")["t"]) == round(rule["time_s"] / 0.001)


def test_joint_speed_limit_stops_run(tmp_path):
    """joint_speed_limit 2 rad/s ends the outward line early with status 'failed', rule
    joint_speed, not singular."""
    config = run_config(tmp_path, outward_problem(tmp_path), method="lmke", joint_speed_limit=2.0)
    out = tmp_path / "x"
    assert solve(config, out) == 3
    doc = result(out)
    assert doc["status"] == "failed"
    assert doc["details"]["rule"]["kind"] == "joint_speed"
    assert doc["details"]["singular"] is False
    assert doc["message"].startswith("stopped")


def test_tracking_tolerance_fails_drifting_run(tmp_path):
    """Open-loop LSV drifts about 0.8 mm on the chapter-6 line: tracking_tolerance 1e-4 m gives
    status 'failed' naming the tracking error."""
    problem = PROBLEMS / "chapter6" / "c4_line_7_8pi_040.yaml"
    config = run_config(tmp_path, problem, method="lsv", tracking_tolerance=1e-4)
    out = tmp_path / "x"
    assert solve(config, out) == 3
    doc = result(out)
    assert doc["status"] == "failed"
    assert "tracking error" in doc["message"]
    assert doc["metrics"]["max_tracking_error_m"] > 1e-4
