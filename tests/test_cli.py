"""The ``ikopt`` command in-process: ``run`` writes a whole result folder atomically, its trajectory
replays to the same objective, and ``info`` prints the models' parameters."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

from ikopt.cli import main
from ikopt.files import MARKER
from ikopt.report import figures
from tests.helpers import CONFIGS, PROBLEMS

QUICKSTART = CONFIGS / "quickstart.yaml"
REPLAY_CSV = CONFIGS / "data" / "quickstart_lsv.csv"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
METRICS = (
    "objective",
    "kinetic_energy_integral_Js",
    "torque_integral_N2m2s",
    "torque_friction_integral_N2m2s",
    "max_tracking_error_m",
    "rms_tracking_error_m",
    "max_kinetic_energy_J",
    "max_abs_torque_Nm",
    "max_abs_joint_velocity_rad_s",
    "max_abs_power_W",
    "limit_violations",
    "max_limit_violation",
)
FILES = ("result.json", "trajectory.npz", "trajectory.csv", "energy.png", "joints.png",
         "view.html", "problem.yaml", "rebuild.json")  # fmt: skip


@pytest.fixture(scope="module")
def quickstart(tmp_path_factory) -> Path:
    """The result folder of `ikopt run configs/quickstart.yaml --out <tmp>` (run once)."""
    out = tmp_path_factory.mktemp("quickstart") / "result"
    assert main(["run", str(QUICKSTART), "--out", str(out)]) == 0
    return out


def read_result(folder: Path) -> dict:
    return json.loads((folder / "result.json").read_text(encoding="utf-8"))


def replay_config(
    tmp_path: Path,
    trajectory: Path = REPLAY_CSV,
    name: str = "replay",
    figures: bool = False,
    problem: str = "validation_line.yaml",
) -> Path:
    """A run config replaying ``trajectory`` on the validation line (cheap: no optimisation)."""
    path = tmp_path / f"{name}.yaml"
    doc = {
        "problem": str(PROBLEMS / problem),
        "planner": {"kind": "replay", "trajectory": str(trajectory)},
        "output": {"figures": figures},
    }
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


# -- run ---------------------------------------------------------------------------------------


def test_run_quickstart_writes_every_file(quickstart):
    """The quick start's folder holds result.json, the trajectory files, every optimum, both
    figures, the 3-D view and the problem's copy."""
    expected = (*FILES, "optima.npz", MARKER)
    assert sorted(p.name for p in quickstart.iterdir()) == sorted(expected)
    for name in FILES:
        assert (quickstart / name).stat().st_size > 0, name


def test_run_quickstart_result_json(quickstart):
    """result.json says success and carries every metric and the library versions."""
    doc = read_result(quickstart)
    assert doc["status"] == "success"
    assert doc["success"] is True
    assert doc["planner"] == yaml.safe_load(QUICKSTART.read_text())["planner"]["kind"]
    assert set(METRICS) <= set(doc["metrics"])
    assert all(doc["versions"].get(k) for k in ("ikopt", "python", "numpy", "casadi", "pinocchio"))
    assert doc["symbolic_backend"] in ("ikopt", "pinocchio.casadi")
    assert doc["metrics"]["max_tracking_error_m"] <= 1e-3


def test_run_quickstart_figures_are_png(quickstart):
    """energy.png and joints.png are non-empty PNG files (they start with the PNG signature)."""
    for name in ("energy.png", "joints.png"):
        data = (quickstart / name).read_bytes()
        assert data.startswith(PNG_MAGIC), name
        assert len(data) > 1000, name


def test_run_quickstart_trajectory_files_agree(quickstart):
    """trajectory.csv and trajectory.npz hold the same t, q, qd, qdd (to 1e-15, repr floats)."""
    with np.load(quickstart / "trajectory.npz") as npz:
        stacked = np.column_stack([npz["t"], npz["q"], npz["qd"], npz["qdd"]])
    csv = np.loadtxt(quickstart / "trajectory.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(csv, stacked, rtol=0, atol=1e-15)
    assert csv.shape == (len(stacked), 10)


def test_run_with_actuators_writes_the_motor_figure_and_prints_the_joules(tmp_path, capsys):
    """A robot with actuators gets motors.png (a PNG) beside the other figures, and the run's
    summary line gives the electrical energy of result.json (6 significant digits)."""
    config = replay_config(tmp_path, figures=True, problem="electrical/validation_line.yaml")
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out)]) == 0
    assert (out / "motors.png").read_bytes().startswith(PNG_MAGIC)
    energy = read_result(out)["metrics"]["electrical"]["electrical_energy_J"]
    assert f"electrical energy {energy:.6g} J" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["trajectory.csv", "trajectory.npz"])
def test_written_trajectory_replays_to_same_objective(quickstart, tmp_path, name):
    """Replaying the written trajectory file gives the same objective to 1e-9."""
    config = replay_config(tmp_path, quickstart / name)
    out = tmp_path / "again"
    assert main(["run", str(config), "--out", str(out)]) == 0
    first, second = read_result(quickstart), read_result(out)
    assert second["status"] == "success"
    assert second["metrics"]["objective"] == pytest.approx(
        first["metrics"]["objective"], rel=0, abs=1e-9
    )


def test_run_prints_summary(tmp_path, capsys):
    """`ikopt run` prints the problem, the planner, the status and where it wrote."""
    out = tmp_path / "res"
    assert main(["run", str(replay_config(tmp_path)), "--out", str(out), "--no-figures"]) == 0
    text = capsys.readouterr().out
    assert "validation_line: replay success" in text
    assert str(out) in text
    assert not (out / "energy.png").exists()


# -- atomic writes -----------------------------------------------------------------------------


def _failing_save(monkeypatch) -> list[str]:
    """Make the second figure's save raise, after the first figure was written."""
    calls: list[str] = []
    real = figures.save

    def save(fig, path):
        calls.append(Path(path).name)
        if len(calls) == 2:
            raise RuntimeError("disk full (simulated)")
        real(fig, path)

    monkeypatch.setattr(figures, "save", save)
    return calls


def test_interrupted_run_leaves_no_folder(tmp_path, monkeypatch):
    """A run failing while saving its second figure leaves no target and no staging folder."""
    config = replay_config(tmp_path, figures=True)
    calls = _failing_save(monkeypatch)
    parent = tmp_path / "results"
    out = parent / "quick"
    assert main(["run", str(config), "--out", str(out)]) == 1  # an internal error
    assert calls == ["energy.png", "joints.png"]
    assert not out.exists()
    assert list(parent.iterdir()) == []


def test_interrupted_run_keeps_previous_result(tmp_path, monkeypatch):
    """A run failing midway leaves a previous result in the target folder byte for byte."""
    config = replay_config(tmp_path, figures=True)
    out = tmp_path / "results" / "quick"
    assert main(["run", str(config), "--out", str(out)]) == 0
    before = snapshot(out)
    _failing_save(monkeypatch)
    assert main(["run", str(config), "--out", str(out)]) == 1  # an internal error
    assert snapshot(out) == before
    assert [p.name for p in out.parent.iterdir()] == ["quick"]


def test_rerun_replaces_previous_result(tmp_path):
    """A second successful run replaces the folder whole, leaving no stale file (the first
    run's view, which the second does not write) or sibling."""
    config = replay_config(tmp_path)
    out = tmp_path / "results" / "quick"
    assert main(["run", str(config), "--out", str(out)]) == 0
    assert (out / "view.html").is_file()
    assert main(["run", str(config), "--out", str(out), "--no-view"]) == 0
    assert not (out / "view.html").exists()
    assert (out / "result.json").is_file()
    assert [p.name for p in out.parent.iterdir()] == ["quick"]


# -- info --------------------------------------------------------------------------------------


def info(capsys, name: str) -> str:
    assert main(["info", name]) == 0
    return capsys.readouterr().out


def table_rows(text: str, header: str) -> dict[str, list[str]]:
    """Rows of the table whose header line starts with ``header``, by first column."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = {}
    for line in lines[start + 1 :]:
        if not line.strip():
            break
        name, *rest = line.split(maxsplit=4 if header == "link" else 7)
        rows[name] = rest
    return rows


def test_info_planar3r_prints_table_3_1(capsys):
    """`ikopt info planar3r` prints Table 3-1's mass, length, inertia and com per link (1e-9)."""
    table = {
        "link1": (0.615, 0.176, 0.001811, 0.095),
        "link2": (0.615, 0.176, 0.003173, 0.0717),
        "link3": (0.307, 0.1375, 0.002103, 0.0526),
    }
    text = info(capsys, "planar3r")
    rows = table_rows(text, "link")
    for link, (mass, length, inertia, com) in table.items():
        got = rows[link]
        assert [float(v) for v in got[:3]] == pytest.approx([mass, length, inertia], abs=1e-9)
        assert float(re.findall(r"-?[\d.]+", got[3])[0]) == pytest.approx(com, abs=1e-9)
    for number in ("0.615", "0.176", "0.001811", "0.095", "0.0717", "0.003173", "0.307",
                   "0.1375", "0.002103", "0.0526"):  # fmt: skip
        assert number in text
    assert "joints: 3" in text


def _panda_urdf_limits(urdf: Path) -> dict[str, dict[str, float]]:
    root = ET.parse(urdf).getroot()
    out = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") == "revolute" and limit is not None:
            out[joint.get("name")] = {k: float(limit.get(k)) for k in limit.attrib}
    return out


def test_info_panda_prints_urdf_limits(capsys):
    """`ikopt info panda` shows 7 joints and the URDF's own position/velocity/effort limits (1e-4).

    The expected limits are read from the URDF file with an XML parser, independently of ikopt.
    """
    text = info(capsys, "panda")
    assert "joints: 7 (nq = 7)" in text
    for number in ("2.8973", "2.175", "87"):
        assert number in text
    urdf = Path(re.search(r"^robot: panda\s+\((.*)\)$", text, re.M).group(1))
    limits = _panda_urdf_limits(urdf)
    rows = table_rows(text, "joint ")
    arm = [f"panda_joint{k}" for k in range(1, 8)]
    assert [r for r in rows if r.startswith("panda_")] == arm
    for name in arm:
        _, lower, upper, vel, torque, *_ = rows[name]
        expected = limits[name]
        got = [float(lower), float(upper), float(vel), float(torque)]
        want = [expected["lower"], expected["upper"], expected["velocity"], expected["effort"]]
        assert got == pytest.approx(want, abs=1e-4), name


def test_info_floating_prints_base_and_wheel(capsys):
    """`ikopt info planar3r_floating` shows the base mass 2.136 kg and wheel inertia 0.002."""
    text = info(capsys, "planar3r_floating")
    rows = table_rows(text, "link")
    assert float(rows["base"][0]) == pytest.approx(2.136, abs=1e-9)
    assert float(rows["reaction_wheel"][2]) == pytest.approx(0.002, abs=1e-12)
    assert "joints: 7" in text


def test_info_unknown_robot_is_refused(capsys):
    """`ikopt info` on an unknown name: status 2 and one line naming it."""
    assert main(["info", "r2d2"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "r2d2" in err
