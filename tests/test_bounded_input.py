"""Inputs that would be silently reinterpreted or would take unbounded work: each is refused
with one line naming the file, the key (or row) and the rule, before the work starts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from ikopt.cli import main
from ikopt.config import parse
from ikopt.config.loader import load_problem
from ikopt.errors import ConfigError
from ikopt.task import rotation
from ikopt.task.waypoints import MAX_WAYPOINTS, SplineOrientation, SplinePath, read_waypoints

ROOT = Path(__file__).resolve().parents[1]
VALIDATION = ROOT / "problems" / "validation_line.yaml"
XARM_CSV = ROOT / "problems" / "spatial" / "data" / "xarm7_waypoints.csv"


def validate(path: Path, capsys) -> tuple[int, list[str]]:
    status = main(["validate", str(path)])
    return status, capsys.readouterr().err.strip().splitlines()


def test_a_key_given_twice_is_refused_with_both_lines(tmp_path, capsys):
    text = VALIDATION.read_text().replace("  duration: 1.0", "  duration: 1.0\n  duration: 2.0")
    path = tmp_path / "dup.yaml"
    path.write_text(text)
    first = 1 + text.splitlines().index("  duration: 1.0")
    status, err = validate(path, capsys)
    assert status == 2
    assert err == [f"ikopt: error: {path}: task.duration = 'line {first + 1}': duplicate key "
                   f"(first at line {first}; YAML would keep only the last)"]  # fmt: skip


def test_a_merge_key_may_override_what_it_merges(tmp_path):
    # `<<` merges are not duplicates: a key given beside them overrides the merged one
    path = tmp_path / "m.yaml"
    path.write_text("base: &b {x: 1, y: 2}\nother:\n  <<: *b\n  x: 3\n")
    assert parse.read_yaml(path)["other"] == {"x": 3, "y": 2}


def test_alias_expansion_is_bounded(tmp_path, capsys):
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    path = tmp_path / "laughs.yaml"
    path.write_text("\n".join(lines) + "\n")
    status, err = validate(path, capsys)
    assert status == 2
    assert err == [f"ikopt: error: {path}: <yaml> = 'over {parse.MAX_NODES} values': too many "
                   "values once its aliases are expanded"]  # fmt: skip


def test_deep_flow_nesting_is_refused_before_parsing(tmp_path, capsys):
    # 100,000 brackets: the YAML parser's time grows with the square of this depth
    path = tmp_path / "deep.yaml"
    path.write_text("name: " + "[" * 100_000 + "]" * 100_000 + "\n")
    status, err = validate(path, capsys)
    assert status == 2
    assert err == [f"ikopt: error: {path}: <yaml> = 'line 1': nested deeper than "
                   f"{parse.MAX_DEPTH} levels"]  # fmt: skip


def test_deep_block_nesting_is_refused_naming_the_key(tmp_path, capsys):
    depth = parse.MAX_DEPTH + 5
    path = tmp_path / "deep.yaml"
    path.write_text("".join(" " * i + f"k{i}:\n" for i in range(depth)) + " " * depth + "x\n")
    status, err = validate(path, capsys)
    assert status == 2 and len(err) == 1
    assert f"nested deeper than {parse.MAX_DEPTH} levels" in err[0]
    assert ": k0.k1.k2." in err[0]


def test_a_file_over_the_size_limit_is_refused_unread(tmp_path, capsys):
    path = tmp_path / "big.yaml"
    path.write_text("description: '" + "x" * parse.MAX_CONFIG_BYTES + "'\n")
    status, err = validate(path, capsys)
    assert status == 2
    assert err == [f"ikopt: error: {path}: <file> = 'over {parse.MAX_CONFIG_BYTES} bytes': "
                   "larger than a config may be (at most 1024 KiB)"]  # fmt: skip


def test_an_integer_beyond_the_floats_is_refused(tmp_path, capsys):
    data = yaml.safe_load(VALIDATION.read_text())
    data["task"]["duration"] = 10**400
    path = tmp_path / "huge.yaml"
    path.write_text(yaml.safe_dump(data))
    status, err = validate(path, capsys)
    assert status == 2 and len(err) == 1
    assert err[0].startswith(f"ikopt: error: {path}: task.duration = 1000")
    assert err[0].endswith(": too large a number")


# -- waypoint files ------------------------------------------------------------------------------
def _resampled(tmp_path: Path, n: int, header: str = "t,x,y,z,qx,qy,qz,qw") -> Path:
    """The shipped xArm7 path's splines at n uniform times."""
    w = read_waypoints(XARM_CSV)
    t = np.linspace(0.0, float(w.t[-1]), n)
    p = SplinePath(w).sample(t).x
    R = SplineOrientation(w).sample(t).R
    if header.endswith("qw"):
        o = np.array([rotation.matrix_quaternion(r) for r in R])
    else:
        o = np.array([pin.rpy.matrixToRpy(r) for r in R])
    path = tmp_path / "w.csv"
    np.savetxt(path, np.column_stack([t, p, o]), delimiter=",", fmt="%.15g", header=header,
               comments="")  # fmt: skip
    return path


@pytest.mark.parametrize("header", ["t,x,y,z,qx,qy,qz,qw", "t,x,y,z,roll,pitch,yaw"])
def test_the_vectorised_reading_equals_pinocchios_rotations(tmp_path, header):
    path = _resampled(tmp_path, 200, header)
    w = read_waypoints(path)
    rows = np.loadtxt(path, delimiter=",", skiprows=1)
    if header.endswith("qw"):
        expected = [rotation.quaternion_matrix(r[4:]) for r in rows]  # Pinocchio's Quaternion
    else:
        expected = [pin.rpy.rpyToMatrix(*r[4:]) for r in rows]
    assert np.max(np.abs(w.R - np.array(expected))) < 1e-12
    assert np.array_equal(w.t, rows[:, 0]) and np.array_equal(w.p, rows[:, 1:4])


def test_more_rows_than_the_limit_are_refused_naming_it(tmp_path):
    rows = "\n".join(f"{k},0.3,0,0.4,0,0,0,1" for k in range(MAX_WAYPOINTS + 1))
    path = tmp_path / "w.csv"
    path.write_text("t,x,y,z,qx,qy,qz,qw\n" + rows + "\n")
    with pytest.raises(ConfigError) as info:
        read_waypoints(path)
    assert info.value.key == "<rows>" and info.value.value == MAX_WAYPOINTS + 1
    assert f"at most {MAX_WAYPOINTS:,}" in info.value.reason


def test_a_bad_cell_in_a_large_file_is_named(tmp_path):
    path = _resampled(tmp_path, 1000)
    lines = path.read_text().splitlines()
    cells = lines[700].split(",")
    cells[2] = "abc"
    lines[700] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ConfigError) as info:
        read_waypoints(path)
    assert (info.value.key, info.value.value, info.value.reason) == ("row 700.y", "abc",
                                                                     "not a number")  # fmt: skip


def test_the_first_unreachable_row_of_a_dense_file_is_reported(tmp_path):
    # 600 rows: most are checked by the batched projection from an anchor, not one by one
    path = _resampled(tmp_path, 600)
    lines = path.read_text().splitlines()
    for row in (333, 500):  # both out of reach (3 m away); the first is the one named
        cells = lines[row].split(",")
        cells[1] = "3.0"
        lines[row] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    spec = yaml.safe_load((ROOT / "problems" / "spatial" / "xarm7_waypoints.yaml").read_text())
    spec["task"]["waypoints"] = str(path)
    problem = tmp_path / "p.yaml"
    problem.write_text(yaml.safe_dump(spec))
    with pytest.raises(ConfigError) as info:
        load_problem(problem)
    assert info.value.source == str(path) and info.value.key == "row 333"
    assert "out of reach of xarm7" in info.value.reason


# -- the Python API's boundary -------------------------------------------------------------------
@pytest.fixture(scope="module")
def base():
    return load_problem(VALIDATION)


def _problem_error(base, **changes) -> str:
    import ikopt

    kwargs = {"name": "p", "robot": base.robot, "task": base.task,
              "costs": [ikopt.KineticEnergy()], **changes}  # fmt: skip
    with pytest.raises(ikopt.ProblemError) as info:
        ikopt.Problem(**kwargs)
    return str(info.value)


def test_a_velocity_limit_of_the_wrong_length_names_both_lengths(base):
    import ikopt

    # two limits on the 3-joint arm: joint 3 would otherwise go unbounded
    message = _problem_error(base, constraints=[ikopt.JointVelocityLimit([0.5, 0.5])])
    assert message == ("problem 'p': constraints[0] = JointVelocityLimit([0.5, 0.5]): "
                       "joint_velocity: expected 3 limits [rad/s] (one per joint of planar3r), "
                       "got 2")  # fmt: skip


def test_a_position_box_of_the_wrong_length_is_refused(base):
    import ikopt

    message = _problem_error(base, constraints=[ikopt.JointPositionLimit([-1] * 4, [1] * 4)])
    assert message.endswith("joint_position: expected 3 bounds [rad] (one per coordinate of "
                            "planar3r), got 4")  # fmt: skip


@pytest.mark.parametrize(
    "changes, expected",
    [
        ({"robot": "planar3r"},
         "robot = 'planar3r': expected a Robot (ikopt.load_robot('planar3r') gives it)"),
        ({"costs": "kinetic_energy"}, "costs = 'kinetic_energy': expected a Cost or (weight, "
         "Cost) pairs, not a name (e.g. ikopt.KineticEnergy())"),
        ({"task": "line"}, "task = 'line': expected a Task"),
        ({"constraints": "joint_velocity"}, "constraints = 'joint_velocity': expected a list"),
    ],
)  # fmt: skip
def test_a_name_where_an_object_is_expected(base, changes, expected):
    assert _problem_error(base, **changes).startswith(f"problem 'p': {expected}")


def test_a_weight_given_as_a_string(base):
    import ikopt

    message = _problem_error(base, costs=[("2", ikopt.KineticEnergy())])
    assert message == "problem 'p': costs[0].weight = '2': must be a positive number [-]"


@pytest.mark.parametrize(
    "limit, reason",
    [("fast", "expected numbers [rad/s], one per joint"),
     ([np.nan, 1.0, 1.0], "expected numbers, not NaN"),
     ([-1.0, 1.0, 1.0], "cannot be negative")],
)  # fmt: skip
def test_a_limit_that_is_not_numbers_is_refused_on_construction(limit, reason):
    import ikopt

    with pytest.raises(ikopt.ProblemError) as info:
        ikopt.JointVelocityLimit(limit)
    assert str(info.value).startswith("JointVelocityLimit: limit = ")
    assert info.value.reason == reason
