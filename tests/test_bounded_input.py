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


# -- grid steps that do not fit the duration -----------------------------------------------------
def _run_config(tmp_path: Path, planner: dict) -> Path:
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump({"problem": str(VALIDATION), "planner": planner}))
    return path


@pytest.mark.parametrize(
    "planner, key, reason",
    [
        ({"kind": "ibgkp", "final_dt": 2.0, "first_dt": 2.0}, "planner.final_dt = 2.0",
         "the grid step must be at most the task's duration 1 s / 2 (it would give 0.5 intervals)"),
        ({"kind": "ibgkp", "final_dt": 0.3, "first_dt": 0.5}, "planner.final_dt = 0.3",
         "the grid step must divide the task's duration 1 s (it gives 3.33333 intervals; e.g. "
         "0.25 or 0.333333 s)"),
        ({"kind": "local", "method": "lsv", "dt": 0.0007}, "planner.dt = 0.0007",
         "the grid step must divide the task's duration 1 s (it gives 1428.57 intervals; e.g. "
         "0.00069979 or 0.00070028 s)"),
    ],
)  # fmt: skip
def test_a_grid_step_that_does_not_fit_the_duration_is_refused(tmp_path, capsys, planner, key,
                                                               reason):  # fmt: skip
    path = _run_config(tmp_path, planner)
    status, err = validate(path, capsys)
    assert status == 2
    assert err == [f"ikopt: error: {path}: {key}: {reason}"]


def test_a_grid_step_that_divides_the_duration_is_taken(tmp_path, capsys):
    path = _run_config(tmp_path, {"kind": "ibgkp", "final_dt": 0.02, "first_dt": 0.1})
    status, err = validate(path, capsys)
    assert (status, err) == (0, [])


# -- URDF features ikopt does not model ---------------------------------------------------------
LINK = ('<link name="{0}"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
        'ixy="0" ixz="0" iyz="0"/></inertial></link>')  # fmt: skip


def _urdf(tmp_path: Path, j1: str, j2: str) -> Path:
    text = ("<robot name='two'>" + LINK.format("base") + LINK.format("l1") + LINK.format("l2")
            + LINK.format("tip")
            + f'<joint name="j1" {j1}><parent link="base"/><child link="l1"/>'
              '<axis xyz="0 0 1"/></joint>'
            + f'<joint name="j2" {j2}><parent link="l1"/><child link="l2"/>'
              '<origin xyz="0.5 0 0"/><axis xyz="0 0 1"/></joint>'
            + '<joint name="tip_joint" type="fixed"><parent link="l2"/><child link="tip"/>'
              '<origin xyz="0.5 0 0"/></joint></robot>')  # fmt: skip
    path = tmp_path / "two.urdf"
    path.write_text(text)
    return path


def test_a_continuous_joint_is_a_revolute_joint_without_position_limits(tmp_path):
    from ikopt.model.urdf import load_urdf

    path = _urdf(tmp_path, 'type="continuous"', 'type="revolute"')
    text = path.read_text().replace('<joint name="j2" type="revolute">',
                                    '<joint name="j2" type="revolute"><limit lower="-2" '
                                    'upper="2" effort="5" velocity="3"/>')  # fmt: skip
    text = text.replace('<joint name="j1" type="continuous">',
                        '<joint name="j1" type="continuous"><limit effort="7" velocity="4"/>')
    path.write_text(text)
    robot = load_urdf(path, "tip", locked=())
    # Pinocchio's continuous joint has nq = 2 (cos, sin) for nv = 1; ikopt's angle is one
    assert (robot.nq, robot.nv) == (2, 2)
    assert robot.limits.lower.tolist() == [-np.inf, -2.0]
    assert robot.limits.upper.tolist() == [np.inf, 2.0]
    assert robot.limits.velocity.tolist() == [4.0, 3.0]
    assert robot.limits.torque.tolist() == [7.0, 5.0]
    # the kinematics of the angle equal Pinocchio's of the original continuous joint
    original = pin.buildModelFromUrdf(str(path))
    q = np.array([0.7, -0.4])
    data = original.createData()
    pin.framesForwardKinematics(original, data, np.array([np.cos(0.7), np.sin(0.7), -0.4]))
    expected = data.oMf[original.getFrameId("tip")].translation
    assert np.allclose(robot.frame_placement(q, "tip").translation, expected, atol=1e-12)


def test_a_mimic_joint_is_refused_with_the_way_out(tmp_path, capsys):
    path = _urdf(tmp_path, 'type="revolute"', 'type="revolute"')
    text = path.read_text().replace(
        '<joint name="j2" type="revolute">',
        '<joint name="j2" type="revolute"><mimic joint="j1" multiplier="1"/>',
    )
    text = text.replace('type="revolute">', 'type="revolute"><limit lower="-2" upper="2" '
                        'effort="5" velocity="3"/>')  # fmt: skip
    path.write_text(text)
    problem = tmp_path / "p.yaml"
    problem.write_text(yaml.safe_dump({
        "name": "m", "robot": {"urdf": str(path), "ee_frame": "tip", "task_space": "xy"},
        "task": {"kind": "line", "start": [1.0, 0.0], "end": [0.9, 0.1], "duration": 1.0}}))
    status, err = validate(problem, capsys)
    assert status == 2 and len(err) == 1
    assert err[0].startswith(f"ikopt: error: {problem}: robot.urdf = '{path}': URDF file {path}: "
                             "joint 'j2' mimics joint 'j1'; ikopt does not model mimic joints")
    assert "lock it (robot.locked_joints)" in err[0]


def test_a_floating_joint_is_refused(tmp_path):
    from ikopt.errors import ModelError
    from ikopt.model.urdf import load_urdf

    path = _urdf(tmp_path, 'type="floating"', 'type="revolute"')
    with pytest.raises(ModelError, match="joint 'j1' is floating; ikopt loads URDF robots as "
                       "fixed-base arms"):  # fmt: skip
        load_urdf(path, "tip")


# -- angles implausible in radians ---------------------------------------------------------------
def test_urdf_limits_that_can_only_be_degrees_warn_once(tmp_path, caplog):
    from ikopt.model.urdf import load_urdf

    path = _urdf(tmp_path, 'type="revolute"', 'type="revolute"')
    path.write_text(path.read_text().replace('type="revolute">', 'type="revolute"><limit '
                                             'lower="-90" upper="90" effort="5" velocity="3"/>'))
    with caplog.at_level("WARNING"):
        robot = load_urdf(path, "tip")
    assert robot.limits.upper.tolist() == [90.0, 90.0]  # taken as given
    assert [r.getMessage() for r in caplog.records] == [
        f"URDF file {path}: joint 'j1' limits = [-90, 90] rad: more than two turns, in degrees? "
        "(taken as radians)"]  # fmt: skip


def test_a_joint_box_in_degrees_warns_with_one_line(tmp_path, caplog):
    data = yaml.safe_load(VALIDATION.read_text())
    data["constraints"] = {"joint_position": {"lower": [-90, -90, -90], "upper": [90, 90, 90]}}
    path = tmp_path / "deg.yaml"
    path.write_text(yaml.safe_dump(data))
    with caplog.at_level("WARNING"):
        load_problem(path)
    assert [r.getMessage() for r in caplog.records] == [
        f"{path}: constraints.joint_position.lower = [-90.0, -90.0, -90.0]: -90 rad is more "
        "than two turns: in degrees? (taken as radians)",
        f"{path}: constraints.joint_position.upper = [90.0, 90.0, 90.0]: 90 rad is more than "
        "two turns: in degrees? (taken as radians)"]  # fmt: skip


# -- a Dask connection has one deadline ----------------------------------------------------------
def _serve(reply: bytes | None):
    """A TCP server on 127.0.0.1 that accepts every connection and then says nothing (reply
    None) or answers ``reply`` to whatever it is sent; its address and a stop function."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    server.settimeout(0.2)
    held, stop = [], threading.Event()

    def loop():
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except OSError:
                continue
            held.append(conn)
            if reply is not None:
                conn.recv(4096)
                conn.sendall(reply)

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()

    def close():
        stop.set()
        thread.join(5)
        for c in held:
            c.close()
        server.close()

    return f"tcp://127.0.0.1:{server.getsockname()[1]}", close


def _connect_error(address: str) -> str:
    """The ExecutionError of connecting within 1 s, asserting that it comes at all (the call
    runs in a thread given a generous 60 s: without the deadline it hangs for ever)."""
    import threading

    from ikopt.execution import ExecutionError, ExecutorKind, ExecutorSpec, make_executor

    outcome: list = []

    def connect():
        try:
            make_executor(ExecutorSpec(ExecutorKind.DASK, address=address, timeout=1.0)).close()
            outcome.append("connected")
        except ExecutionError as exc:
            outcome.append(str(exc))
        except BaseException as exc:
            outcome.append(exc)

    thread = threading.Thread(target=connect, daemon=True)
    thread.start()
    thread.join(60)
    assert outcome, "the connection did not end within 60 s"
    assert isinstance(outcome[0], str), outcome[0]
    return outcome[0]


def test_a_server_that_never_answers_fails_within_the_deadline():
    address, close = _serve(None)
    try:
        message = _connect_error(address)
    finally:
        close()
    assert message == (f"executor.address = {address!r}: no Dask scheduler reached within 1 s "
                       "(no answer to the connection or its handshake)")  # fmt: skip


def test_a_server_that_is_not_dask_is_one_error():
    address, close = _serve(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 4)
    try:
        message = _connect_error(address)
    finally:
        close()
    assert message.startswith(f"executor.address = {address!r}: ")
    assert "not a Dask scheduler" in message or "no Dask scheduler reached within 1 s" in message


def test_a_key_with_a_line_break_character_stays_one_line(tmp_path, capsys):
    # found by tests/test_property_inputs.py: "\x1e" is a line break to str.splitlines
    data = yaml.safe_load(VALIDATION.read_text())
    data["\x1e"] = None
    path = tmp_path / "sep.yaml"
    path.write_text(yaml.safe_dump(data))
    status, err = validate(path, capsys)
    assert status == 2 and len(err) == 1
    assert err[0].startswith(f"ikopt: error: {path}: \\x1e = None: unknown key (known: ")


def test_a_duration_beyond_a_day_is_refused(tmp_path, capsys):
    # 1e308 s overflowed the profile's T**2 (a traceback)
    data = yaml.safe_load(VALIDATION.read_text())
    data["task"]["duration"] = 1e308
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(data))
    status, err = validate(path, capsys)
    assert (status, err) == (2, [f"ikopt: error: {path}: task.duration = 1e+308: must be "
                                 "at least 1e-06 s and at most 86400 s"])  # fmt: skip


def test_a_grid_of_more_intervals_than_can_be_counted_is_refused():
    from ikopt.planners.ibgkp import IbgkpSettings
    from ikopt.planners.sizes import check_grid
    from ikopt.settings import SettingsError

    with pytest.raises(SettingsError, match=r"final_dt = 1e-300: intervals of the grid on the "
                       r"task's duration 1 s: 1e\+300 \(far more than any grid may have\)"):  # fmt: skip
        check_grid(IbgkpSettings(final_dt=1e-300, first_dt=1.0), "final_dt", 1.0)


def test_a_planner_kind_that_is_not_a_name(tmp_path, capsys):
    # found by tests/test_property_inputs.py: `kind: []` was a TypeError (unhashable list)
    path = _run_config(tmp_path, {"kind": []})
    status, err = validate(path, capsys)
    assert status == 2
    from ikopt.planners import PLANNERS  # the built-in ones and any a test module registered

    assert "ibgkp" in PLANNERS and "local" in PLANNERS
    assert err == [f"ikopt: error: {path}: planner.kind = []: unknown planner (known: "
                   f"{', '.join(sorted(PLANNERS))})"]  # fmt: skip


@pytest.mark.parametrize(
    "task, key",
    [({"end": [1e308, 1e308]}, "task.end"),
     ({"start": [1e308, 0.0]}, "task.start"),
     ({"end": None, "direction": [1e308, 1e308], "length": 0.1}, "task.direction")],
)  # fmt: skip
def test_task_geometry_beyond_any_arm_is_refused(tmp_path, capsys, task, key):
    # 1e308 m overflowed the profile into NaN starts and numpy warnings; a direction of
    # [1e308, 1e308] normalised to [0, 0] and was a valid line that does not move
    data = yaml.safe_load(VALIDATION.read_text())
    data["task"].update(task)
    data["task"] = {k: v for k, v in data["task"].items() if v is not None}
    path = tmp_path / "huge.yaml"
    path.write_text(yaml.safe_dump(data))
    status, err = validate(path, capsys)
    assert status == 2 and len(err) == 1
    assert err[0].startswith(f"ikopt: error: {path}: {key} = ")
    assert err[0].endswith(": expected finite values within ±1e+06")


def test_a_python_warning_is_one_line_at_the_command_line(capsys, monkeypatch):
    import warnings

    from ikopt import cli

    def warn(args):
        warnings.warn("overflow\nin cos", RuntimeWarning, stacklevel=1)
        return 0

    monkeypatch.setitem(cli.COMMANDS, "validate", warn)
    assert main(["validate", "x"]) == 0
    assert capsys.readouterr().err == "ikopt: warning: RuntimeWarning: overflow\\nin cos\n"


def test_a_duration_too_short_to_square_is_one_line(tmp_path, capsys):
    """Found by the fuzz run: duration 5e-324 s passed 'positive', then T^2 underflowed to zero
    and the profile divided by it (a traceback). Refused at the key in YAML, and by the profile
    in Python."""
    from ikopt.errors import TaskError
    from ikopt.task import SmoothProfile

    problem = yaml.safe_load(VALIDATION.read_text(encoding="utf-8"))
    problem["task"]["duration"] = 5e-324
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(problem), encoding="utf-8")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "task.duration = 5e-324: must be at least 1e-06 s" in err[0], err
    with pytest.raises(TaskError, match=r"duration = 5e-324: must be a finite time of at least"):
        SmoothProfile(length=0.4, duration=5e-324)
