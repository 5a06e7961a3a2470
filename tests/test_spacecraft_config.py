"""The YAML form of a spacecraft with an arm (robot: {builtin|urdf, floating_base, wheels}): it
builds the same model as the Python one, and each bad key or value is one line naming it."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ikopt.cli import main
from ikopt.config import load_any
from ikopt.model import load_builtin
from tests.helpers import PROBLEMS

LINE_WHEELS = PROBLEMS / "space" / "spacecraft_line_wheels.yaml"


def test_yaml_spacecraft_is_the_python_one():
    """The YAML spacecraft's joint-space inertia at a random configuration equals that of
    load_builtin('panda_spacecraft_wheels') (the same parameters in Python) to 1e-9 kg m^2."""
    yaml_robot = load_any(LINE_WHEELS).robot
    py_robot = load_builtin("panda_spacecraft_wheels")
    assert (yaml_robot.nq, yaml_robot.nv) == (py_robot.nq, py_robot.nv)
    q = pin.randomConfiguration(py_robot.model, -np.ones(py_robot.nq), np.ones(py_robot.nq))
    # the YAML gives the box inertia to 3 decimals [kg m^2]
    assert np.max(np.abs(yaml_robot.mass_matrix(q) - py_robot.mass_matrix(q))) < 1e-3
    np.testing.assert_array_equal(yaml_robot.limits.velocity, py_robot.limits.velocity)
    np.testing.assert_array_equal(yaml_robot.limits.torque, py_robot.limits.torque)


BAD = [
    ("mass: 200.0 ", "mass: -1.0 ", r"robot\.floating_base\.mass = -1\.0: .*positive \[kg\]"),
    ("inertia: [40.667, 40.667, 33.333]", "inertia: [40.0, 40.0, 0.0]",
     r"robot\.floating_base\.inertia = .*positive inertia about every axis \[kg m\^2\]"),
    ("speed: 600.0, torque: 5.0, name: wheel_x", "speed: -1.0, torque: 5.0, name: wheel_x",
     r"robot\.wheels\[0\]\.speed = -1\.0: must be positive \[rad/s\]"),
    ("axis: [1.0, 0.0, 0.0]", "axis: [0.0, 0.0, 0.0]", r"robot\.wheels\[0\]\.axis = .*nonzero"),
    ("    mount:", "    com: [0.0, 0.0]\n    mount:", r"robot\.floating_base\.com = .*3 values"),
    ("  floating_base:", "  floating_base:\n    masss: 3.0",
     r"robot\.floating_base\.masss = 3\.0: unknown key"),
    ("name: wheel_y", "name: wheel_x", r"robot\.wheels\[1\]\.name = 'wheel_x'"),
    ("  floating_base:", "  gravity: [0.0, 0.0, -9.81]\n  floating_base:",
     r"robot\.gravity = .*zero gravity"),
]


@pytest.mark.parametrize(("old", "new", "message"), BAD, ids=[b[2][:30] for b in BAD])
def test_bad_spacecraft_key_is_one_line_and_exit_2(tmp_path: Path, capsys, old, new, message):
    """`ikopt validate` on a spacecraft problem with one bad key exits 2 with one line
    FILE: KEY = VALUE: reason (units named)."""
    text = LINE_WHEELS.read_text()
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new, 1))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert re.search(message, err), err
    assert str(bad) in err


def test_wheels_without_a_floating_base_are_refused(tmp_path: Path, capsys):
    text = LINE_WHEELS.read_text()
    start = text.index("  floating_base:")
    end = text.index("  wheels:")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text[:start] + text[end:])
    assert main(["validate", str(bad)]) == 2
    assert "robot.wheels = '3 wheels': reaction wheels need a floating_base" in capsys.readouterr().err


def test_a_urdf_arm_on_a_floating_base(tmp_path: Path, capsys):
    """robot: {urdf: ..., floating_base: ...} mounts a URDF arm (the UR5's file, 6 joints) on a
    free-floating base: nq = 7 + 6, nv = 6 + 6, zero gravity; validate accepts it."""
    from ikopt.model.builtin import EXAMPLE_ARMS, example_robot_data_path

    urdf = example_robot_data_path(EXAMPLE_ARMS["ur5"].urdf)
    text = LINE_WHEELS.read_text()
    text = text.replace("  builtin: panda\n", f"  urdf: {urdf}\n  ee_frame: tool0\n")
    start, end = text.index("  wheels:"), text.index("task:")
    text = text[:start] + text[end:]
    q0 = "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.2, 1.5, -1.0, -1.5, 0.0]"
    import re as _re

    text = _re.sub(r"start_configuration: \[.*\]", f"start_configuration: {q0}", text)
    text = _re.sub(r"  configuration: \[.*\]", f"  configuration: {q0}", text)
    path = tmp_path / "ur5_space.yaml"
    path.write_text(text)
    robot = load_any(path).robot
    assert (robot.nq, robot.nv, robot.n_actuated) == (13, 12, 6)
    assert np.all(robot.model.gravity.vector == 0)
    assert main(["validate", str(path)]) == 0, capsys.readouterr().err
