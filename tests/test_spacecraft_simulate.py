"""`ikopt simulate` on a spacecraft's result: routed to the MuJoCo free-floating replay (free
joint, zero gravity, base free, joints servoed), its simulation folder written like a fixed-base
replay's, the base attitude error, end-effector error and momentum drift reported. MuJoCo is an
engine independent of Pinocchio and of ikopt's Jacobians."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("mujoco")

from ikopt.cli import main
from tests.helpers import PROBLEMS


@pytest.fixture(scope="module")
def short_result(tmp_path_factory):
    """LMKE's plan (attitude free) of a 3 cm line in 0.3 s on the shipped spacecraft, from
    `ikopt run`."""
    root = tmp_path_factory.mktemp("space_sim")
    text = (PROBLEMS / "space" / "spacecraft_line.yaml").read_text()
    text = text.replace("length: 0.2 ", "length: 0.03").replace("duration: 2.0 ", "duration: 0.3")
    (root / "p.yaml").write_text(text)
    (root / "c.yaml").write_text("problem: p.yaml\nplanner:\n  kind: local\n  method: lmke\n"
                                 "  hold_attitude: false\n  dt: 0.001\n")  # fmt: skip
    assert main(["run", str(root / "c.yaml"), "--out", str(root / "r")]) == 0
    return root / "r"


def test_simulate_replays_a_spacecraft_plan_in_mujoco(short_result, capsys):
    """`ikopt simulate RESULT`: exit 0, simulation.json and simulation.csv written; MuJoCo's
    base attitude within 1e-4 rad and hand within 1e-4 m of the plan at every node, its momentum
    drift below 1e-9 (the report's numbers equal the CSV's)."""
    capsys.readouterr()
    assert main(["simulate", str(short_result)]) == 0
    out = capsys.readouterr().out
    assert "base attitude" in out and "end effector" in out and "momentum drift" in out
    doc = json.loads((short_result / "simulation" / "simulation.json").read_text())
    m = doc["metrics"]
    assert m["base_attitude_rad"]["max"] < 1e-4 and m["end_effector_m"]["max"] < 1e-4
    assert m["momentum_drift"]["linear_Ns"] < 1e-9 and m["momentum_drift"]["angular_Nms"] < 1e-9
    table = np.loadtxt(short_result / "simulation" / "simulation.csv", delimiter=",", skiprows=1)
    assert len(table) == 301
    assert abs(table[:, 1].max() - m["base_attitude_rad"]["max"]) < 1e-15
    assert abs(table[:, 2].max() - m["end_effector_m"]["max"]) < 1e-15
    # a rerun replaces its own output
    assert main(["simulate", str(short_result)]) == 0


def test_simulate_refuses_fixed_base_options_on_a_spacecraft(short_result, capsys):
    """--contacts on a spacecraft's result: one line naming the flag, exit 2."""
    capsys.readouterr()
    assert main(["simulate", str(short_result), "--contacts"]) == 2
    err = capsys.readouterr().err
    assert "--contacts" in err and len(err.strip().splitlines()) == 1


def test_python_simulate_gives_the_cli_metrics(short_result, capsys):
    """ikopt.simulate() on the spacecraft's result folder, and on the same plan made in Python
    (a Result), gives the metrics `ikopt simulate` writes, each within 1e-9."""
    import dataclasses

    import ikopt
    from ikopt.planners import LocalPlanner, LocalSettings

    capsys.readouterr()
    out = short_result.parent / "cli_sim"
    assert main(["simulate", str(short_result), "--out", str(out)]) == 0
    cli = json.loads((out / "simulation.json").read_text())["metrics"]
    by_folder = ikopt.simulate(short_result)
    problem = ikopt.load_problem(short_result.parent / "p.yaml")
    result = LocalPlanner(LocalSettings(method="lmke", hold_attitude=False, dt=0.001)).plan(problem)
    by_result = ikopt.simulate(result)

    def flat(m, prefix=""):
        for k, v in m.items():
            yield from flat(v, f"{prefix}{k}.") if isinstance(v, dict) else [(prefix + k, v)]

    expected = dict(flat(cli))
    assert expected["end_effector_m.max"] > 0
    for sim in (by_folder, by_result):
        got = dict(flat(sim.metrics))
        assert got.keys() == expected.keys()
        for key, value in expected.items():
            assert abs(got[key] - value) <= 1e-9 * max(abs(value), 1.0) + 1e-15, key
    assert dataclasses.is_dataclass(by_folder) and by_folder.rate == 1000.0


def test_python_simulate_refuses_a_controller_on_a_spacecraft(short_result):
    """A controller other than the joint servo on a spacecraft: one ConfigError naming it."""
    import ikopt

    with pytest.raises(ikopt.ConfigError, match="controller"):
        ikopt.simulate(short_result, controller="feedforward")
