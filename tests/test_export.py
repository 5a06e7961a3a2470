"""``ikopt export``: an optimum of the Panda resampled at 1 kHz passes through its nodes, its
velocities and accelerations are the derivatives of its positions, the rigid-body torque
(RNEA) and the friction torque are separate columns with units, a rest-to-rest plan ends at
rest, every limit and the tracking (position and orientation apart) are re-checked (a tightened
limit is reported with its time and joint), the JSON has the layout of a ROS JointTrajectory
(effort: the rigid-body torque), and bad input exits 2 with one line. The problem is rebuilt from the result folder's copy, or from result.json's source."""

from __future__ import annotations

import csv
import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ikopt.cli import main
from ikopt.config.schema import InitialKind
from ikopt.constraints import JointTorqueLimit, JointVelocityLimit
from ikopt.errors import ConfigError
from ikopt.files import MARKER
from ikopt.report.problem_copy import PROBLEM_COPY, REBUILD_FILE
from ikopt.results import export
from ikopt.results.folder import load_result_folder

RATE = 1000.0  # [Hz]
#: The fixtures' grids are coarse (dt = 0.1 s): between nodes the spline leaves the path by
#: about 0.1 mm (at the planners' dt = 0.01 s, about 1e-7 m), so the tests allow 1 mm.
TRACKING = 1e-3  # [m]


@pytest.fixture(scope="module")
def loaded(panda_result):
    return load_result_folder(panda_result)


@pytest.fixture(scope="module")
def exported(panda_result, loaded):
    return export.export_result(panda_result, RATE, 1, tracking_tolerance=TRACKING,
                                problem=loaded.problem)  # fmt: skip


@pytest.fixture(scope="module")
def written(exported, tmp_path_factory):
    return export.write_export(exported, tmp_path_factory.mktemp("export") / "out")


def node_indices(exported, t_nodes) -> np.ndarray:
    idx = np.rint(t_nodes * RATE).astype(int)
    np.testing.assert_allclose(exported.t[idx], t_nodes, atol=1e-12)
    return idx


# -- resampling ----------------------------------------------------------------------------------


def test_grid_is_uniform_at_the_rate(exported, loaded):
    """1001 samples k / 1000 s from 0 to the duration."""
    T = float(loaded.trajectories[0].t[-1])
    assert len(exported.t) == round(T * RATE) + 1
    np.testing.assert_allclose(np.diff(exported.t), 1 / RATE, atol=1e-12)
    assert exported.t[0] == 0.0 and exported.t[-1] == pytest.approx(T, abs=1e-12)


def test_positions_pass_through_the_nodes(exported, loaded):
    """At every node of the optimum the resampled positions equal its positions to 1e-9 rad."""
    traj = loaded.trajectories[0]
    idx = node_indices(exported, traj.t)
    assert np.abs(exported.q[idx] - traj.q).max() <= 1e-9
    assert exported.node_error <= 1e-9


def test_start_is_at_rest(exported, loaded):
    """The problem imposes zero initial velocity: the spline is clamped there."""
    assert loaded.problem.initial.zero_velocity
    assert exported.start == "clamped"
    assert np.abs(exported.qd[0]).max() <= 1e-12


def test_a_rest_to_rest_plan_ends_at_rest(exported, loaded):
    """The Panda line starts at rest and its smooth profile stops at t = T: the last exported
    sample (t = T) has |qd| <= 1e-9 rad/s and |qdd| <= 1e-9 rad/s^2, and the samples before it
    come to rest continuously (the C2 spline's qd and qdd, not a jump at the end)."""
    ref = loaded.problem.task.reference(np.array([exported.t[-1]]))
    assert np.abs(ref.velocity).max() <= 1e-12 and np.abs(ref.acceleration).max() <= 1e-12
    assert exported.end == "rest" and exported.ends_at_rest and exported.end_note == ""
    assert exported.t[-1] == pytest.approx(float(loaded.trajectories[0].t[-1]), abs=1e-12)
    assert np.abs(exported.qd[-1]).max() <= 1e-9
    assert np.abs(exported.qdd[-1]).max() <= 1e-9
    h = 1 / RATE  # one step before the end: qd = O(h^2 jerk), qdd = O(h jerk)
    jerk = np.abs(np.diff(exported.qdd, axis=0)).max() / h
    assert np.abs(exported.qd[-2]).max() <= jerk * h**2
    assert np.abs(exported.qdd[-2]).max() <= 1.01 * jerk * h


def test_velocities_and_accelerations_are_the_derivatives(exported):
    """Central differences of the resampled positions (velocities) agree with qd (qdd): the
    second-order error at h = 1 ms is ~h^2 |q'''| / 6, and qdd's third derivative jumps at the
    knots (a cubic spline), hence the looser bound on accelerations."""
    t, q, qd, qdd = exported.t, exported.q, exported.qd, exported.qdd
    fd_qd = np.gradient(q, t, axis=0, edge_order=2)
    fd_qdd = np.gradient(qd, t, axis=0, edge_order=2)
    assert np.abs(fd_qd - qd).max() <= 1e-4 * max(1.0, np.abs(qd).max())
    assert np.abs(fd_qdd - qdd).max() <= 2e-2 * max(1.0, np.abs(qdd).max())
    # and the positions integrate back from the velocities (trapezoid rule)
    q_again = q[0] + np.concatenate([[np.zeros(q.shape[1])],
                                     np.cumsum((qd[1:] + qd[:-1]) / 2 * np.diff(t)[:, None], 0)])  # fmt: skip
    assert np.abs(q_again - q).max() <= 1e-5


def test_rigid_body_torque_is_pinocchio_rnea(exported, loaded):
    """tau_rigid_body = pinocchio.rnea(q, qd, qdd) at every exported sample, to 1e-9 N m."""
    robot = loaded.problem.robot
    data = robot.model.createData()
    for k in range(len(exported.t)):
        q, qd, qdd = exported.q[k], exported.qd[k], exported.qdd[k]
        rnea = pin.rnea(robot.model, data, q, qd, qdd)
        assert np.abs(exported.tau_rigid_body[k] - rnea).max() <= 1e-9, k


def test_friction_torque_is_the_robots_friction_model(exported, loaded):
    """tau_friction = the URDF's viscous damping (each joint's <dynamics damping>, read here
    from Pinocchio's model) times qd at every sample, to 1e-12 N m; the checked torque is the
    sum of both columns."""
    robot = loaded.problem.robot
    damping = np.asarray(robot.model.damping, dtype=float)
    assert np.any(damping > 0)  # the Panda's URDF damping is in it
    np.testing.assert_allclose(robot.friction, damping, rtol=0, atol=0)
    assert np.abs(exported.tau_friction - damping * exported.qd).max() <= 1e-12
    np.testing.assert_array_equal(exported.tau, exported.tau_rigid_body + exported.tau_friction)
    assert np.abs(exported.tau_friction).max() > 1e-3  # a column worth keeping apart


# -- checks ------------------------------------------------------------------------------------------


def test_every_limit_and_the_tracking_are_checked(exported, loaded):
    """The Panda problem limits positions, velocities and torques: each is checked at its worst
    point (recomputed here), power is unlimited; the tracking error is small and exact at the
    nodes; nothing is violated."""
    checks = {c.quantity: c for c in exported.checks}
    assert set(checks) == {"joint_position", "joint_velocity", "joint_torque", "joint_power",
                           "tracking_position"}  # fmt: skip
    vmax = loaded.problem.constraint("joint_velocity").limit
    k, j = np.unravel_index(np.argmax(np.abs(exported.qd) - vmax), exported.qd.shape)
    velocity = checks["joint_velocity"]
    assert velocity.joint == exported.joint_names[j] and velocity.time == exported.t[k]
    assert velocity.value == exported.qd[k, j]
    assert velocity.limit == pytest.approx(np.copysign(vmax[j], exported.qd[k, j]))
    assert checks["joint_torque"].limit is not None
    assert checks["joint_position"].excess < 0
    assert checks["joint_power"].limit is None
    assert exported.ok, [c for c in exported.checks if c.violated]
    robot, traj = loaded.problem.robot, loaded.trajectories[0]
    idx = node_indices(exported, traj.t)
    x = np.array([robot.frame_placement(q).translation for q in exported.q[idx]])
    assert np.abs(x - loaded.problem.task.trajectory.sample(traj.t).x).max() <= 1e-9
    assert 0 < checks["tracking_position"].value <= TRACKING


def test_a_tightened_limit_is_reported(panda_result, loaded, exported):
    """With the velocity limit of the fastest joint at 80 % of its peak speed and the torque
    limits at half their peaks, the report names both violations, where and when they peak."""
    problem = loaded.problem
    peak_qd = np.abs(exported.qd).max(axis=0)
    peak_tau = np.abs(exported.tau).max(axis=0)
    vmax = problem.constraint("joint_velocity").limit
    j = int(np.argmax(peak_qd / vmax))
    velocity = vmax.copy()
    velocity[j] = 0.8 * peak_qd[j]
    kept = [c for c in problem.constraints if c.name not in ("joint_velocity", "joint_torque")]
    tight = dataclasses.replace(
        problem, constraints=(*kept, JointVelocityLimit(velocity), JointTorqueLimit(0.5 * peak_tau))
    )
    again = export.export_result(panda_result, RATE, 1, tracking_tolerance=TRACKING,
                                 problem=tight)  # fmt: skip
    assert not again.ok
    named = {c.quantity: c for c in again.violations}
    assert set(named) == {"joint_velocity", "joint_torque"}
    v = named["joint_velocity"]
    k = int(np.argmax(np.abs(exported.qd[:, j])))
    assert v.joint == exported.joint_names[j] and v.time == exported.t[k]
    assert v.excess == pytest.approx(0.2 * peak_qd[j])
    tau = named["joint_torque"]
    assert tau.excess == pytest.approx(np.max(0.5 * peak_tau), rel=1e-9)
    report = again.report()
    assert report["ok"] is False
    lines = "\n".join(export.summary_lines(again))
    assert f"joint_velocity  worst {v.value:.6g} rad/s at t = {v.time:.6g} s, {v.joint}" in lines
    assert lines.count("VIOLATED") == 2


# -- files -------------------------------------------------------------------------------------------


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _is_float_list(x, n) -> bool:
    return isinstance(x, list) and len(x) == n and all(isinstance(v, float) for v in x)


def test_json_has_the_joint_trajectory_layout(written, exported):
    """joint_trajectory.json: header {stamp {sec, nanosec}, frame_id}, joint_names, points with
    positions, velocities, accelerations, effort (floats, one per joint) and time_from_start
    {sec, nanosec} (integers, 0 <= nanosec < 10^9, increasing, equal to t to 1 ns)."""
    doc = json.loads((written / "joint_trajectory.json").read_text(encoding="utf-8"))
    assert set(doc) == {"header", "joint_names", "points"}
    assert doc["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    names = doc["joint_names"]
    n = len(exported.joint_names)
    assert names == list(exported.joint_names) and all(isinstance(s, str) for s in names)
    assert n == 7
    assert len(doc["points"]) == len(exported.t)
    stamps = []
    for point in doc["points"]:
        assert set(point) == {"positions", "velocities", "accelerations", "effort",
                              "time_from_start"}  # fmt: skip
        for key in ("positions", "velocities", "accelerations", "effort"):
            assert _is_float_list(point[key], n), key
        stamp = point["time_from_start"]
        assert set(stamp) == {"sec", "nanosec"}
        assert _is_int(stamp["sec"]) and _is_int(stamp["nanosec"])
        assert stamp["sec"] >= 0 and 0 <= stamp["nanosec"] < 10**9
        stamps.append(stamp["sec"] * 10**9 + stamp["nanosec"])
    assert np.all(np.diff(stamps) > 0)
    np.testing.assert_allclose(np.array(stamps) * 1e-9, exported.t, atol=1e-9)
    assert stamps[-1] == 10**9  # the last point is at t = 1 s exactly: {sec: 1, nanosec: 0}
    np.testing.assert_array_equal([p["positions"] for p in doc["points"]], exported.q)
    np.testing.assert_array_equal([p["effort"] for p in doc["points"]], exported.tau_rigid_body)


def test_csv_holds_q_qd_qdd_and_both_torques_with_units(written, exported):
    """trajectory.csv: "t [s]", then per joint q [rad], qd [rad/s], qdd [rad/s^2],
    tau_rigid_body [N m] and tau_friction [N m] (the Panda's joints are revolute), one row per
    sample, full precision."""
    with (written / "trajectory.csv").open(encoding="utf-8") as stream:
        rows = list(csv.reader(stream))
    names = exported.joint_names
    groups = (("q", "rad"), ("qd", "rad/s"), ("qdd", "rad/s^2"), ("tau_rigid_body", "N m"),
              ("tau_friction", "N m"))  # fmt: skip
    assert rows[0] == ["t [s]", *(f"{p}_{n} [{u}]" for p, u in groups for n in names)]
    assert rows[0][1] == "q_panda_joint1 [rad]"
    table = np.array(rows[1:], dtype=float)
    n = len(names)
    assert table.shape == (len(exported.t), 1 + 5 * n)
    np.testing.assert_array_equal(table[:, 0], exported.t)
    for g, series in enumerate((exported.q, exported.qd, exported.qdd, exported.tau_rigid_body,
                                exported.tau_friction)):  # fmt: skip
        np.testing.assert_array_equal(table[:, 1 + g * n : 1 + (g + 1) * n], series)


def test_report_json(written, exported):
    """report.json: rate, samples, end conditions, node error, every check with where, ok."""
    report = json.loads((written / "report.json").read_text(encoding="utf-8"))
    assert report["rate_hz"] == RATE and report["samples"] == len(exported.t)
    assert report["optimum"] == 1 and report["optima"] == exported.count
    assert report["interpolation"]["start"] == "clamped"
    assert report["interpolation"]["end"] == "rest" and report["interpolation"]["ends_at_rest"]
    assert report["torques"]["joint_trajectory_effort"] == "tau_rigid_body"
    assert report["node_error_rad"] <= 1e-9
    assert [c["quantity"] for c in report["checks"]] == [c.quantity for c in exported.checks]
    for c in report["checks"]:
        assert set(c) == {"quantity", "value", "limit", "excess", "time_s", "joint", "violated"}
    assert report["ok"] is True


# -- end conditions -----------------------------------------------------------------------------------


def test_end_conditions_follow_the_problem(loaded):
    """A free start gives not-a-knot at the start (the end still at rest, through every node);
    a cyclic problem a periodic spline (same velocity and acceleration at both ends)."""
    problem, traj = loaded.problem, loaded.trajectories[0]
    free = dataclasses.replace(problem.initial, zero_velocity=False)
    fit, start, end = export.spline(dataclasses.replace(problem, initial=free), traj.t, traj.q)
    assert (start, end) == ("not-a-knot", "rest")
    assert np.abs(fit(traj.t) - traj.q).max() <= 1e-12
    T = traj.t[-1]
    assert np.abs(fit(T, 1)).max() <= 1e-9 and np.abs(fit(T, 2)).max() <= 1e-9
    assert np.abs(fit(0.0, 1)).max() > 1e-6  # not clamped: the start velocity from the data
    cyclic = dataclasses.replace(problem.initial, kind=InitialKind.CYCLIC)
    q = traj.q.copy()
    q[-1] = q[0]
    fit, start, end = export.spline(dataclasses.replace(problem, initial=cyclic), traj.t, q)
    assert (start, end) == ("periodic", "periodic")
    np.testing.assert_allclose(fit(traj.t[0], 1), fit(traj.t[-1], 1), atol=1e-9)
    np.testing.assert_allclose(fit(traj.t[0], 2), fit(traj.t[-1], 2), atol=1e-9)


def test_a_task_still_moving_at_the_end_is_not_forced_to_rest(loaded):
    """The same nodes with a constant-speed line (0.3 m/s at t = T): the end is not-a-knot,
    the velocity there comes from the data, and the export says why it is not at rest."""
    from ikopt.task import ConstantSpeedProfile, Line, PositionTask

    problem, traj = loaded.problem, loaded.trajectories[0]
    start = problem.task.reference(np.array([0.0])).value[0]
    moving = PositionTask(Line(start=start, direction=np.array([0.0, 1.0, 0.0]),
                               profile=ConstantSpeedProfile(speed=0.3, duration=1.0)))  # fmt: skip
    still_moving = dataclasses.replace(problem, task=moving)
    note = export.rest_end_note(still_moving)
    assert "still moves at t = T (velocity norm 0.3" in note
    fit, start_kind, end = export.spline(still_moving, traj.t, traj.q)
    assert (start_kind, end) == ("clamped", "not-a-knot")
    assert np.abs(fit(traj.t) - traj.q).max() <= 1e-12


def test_pose_tracking_is_reported_as_position_and_orientation():
    """For a 6-D pose task the checks report the position error [m] and the orientation error
    [rad] apart, each the worst over the samples of what Pinocchio gives: ||p(q) - p_ref|| and
    the angle of R_ref^T R(q) (here of a configuration held still along the pose line, its
    wrist turning 0.2 rad/s)."""
    from ikopt.config.loader import load_problem

    problem = load_problem("spatial/panda_pose_line")
    robot = problem.robot
    t = np.linspace(0.0, problem.task.duration, 21)
    q = np.tile(problem.seed_configuration, (len(t), 1))
    q[:, 6] += 0.2 * t  # the wrist turns: an orientation error that grows with t
    qd = np.zeros_like(q)
    checks = {c.quantity: c for c in export._checks(problem, t, q, qd, qd, 1e-6, 1e-4)}
    assert "tracking_position" in checks and "tracking_orientation" in checks
    ref = problem.task.reference(t).value
    frame = robot.model.getFrameId(robot.ee_frame)
    data = robot.model.createData()
    position, angle = [], []
    for k in range(len(t)):
        pin.framesForwardKinematics(robot.model, data, q[k])
        M = data.oMf[frame]
        position.append(np.linalg.norm(M.translation - ref[k, :3]))
        angle.append(np.linalg.norm(pin.log3(ref[k, 3:12].reshape(3, 3).T @ M.rotation)))
    assert checks["tracking_position"].value == pytest.approx(max(position), abs=1e-9)
    assert checks["tracking_orientation"].value == pytest.approx(max(angle), abs=1e-9)
    assert max(angle) == pytest.approx(0.2, abs=1e-6)  # the wrist's turn at t = 1 s
    assert checks["tracking_position"].time == t[int(np.argmax(position))]


def test_a_rate_off_the_node_grid_ends_at_the_duration():
    """At 3 Hz over 1 s: 0, 1/3, 2/3 and then 1 s (a last shorter step is not dropped)."""
    np.testing.assert_allclose(export.time_grid(1.0, 3.0), [0, 1 / 3, 2 / 3, 1.0])
    np.testing.assert_allclose(export.time_grid(1.0, 4.0), [0, 0.25, 0.5, 0.75, 1.0])
    assert export.time_from_start(1.25) == {"sec": 1, "nanosec": 250_000_000}


# -- rebuilding the problem ------------------------------------------------------------------------


def test_result_folder_holds_the_problem_copy(panda_result):
    """The writer copies the problem file and records its absolute path and folder."""
    info = json.loads((panda_result / REBUILD_FILE).read_text(encoding="utf-8"))
    assert info["problem_file"].endswith("problems/panda_line.yaml")
    assert (panda_result / PROBLEM_COPY).read_bytes() == Path(info["problem_file"]).read_bytes()


def test_old_folder_rebuilds_from_the_recorded_source(panda_result, tmp_path):
    """Without the copy (folders written before it), result.json's problem.source is used."""
    copy = tmp_path / "old"
    shutil.copytree(panda_result, copy)
    (copy / PROBLEM_COPY).unlink()
    (copy / REBUILD_FILE).unlink()
    assert load_result_folder(copy).problem.name == "panda_line"
    doc = json.loads((copy / "result.json").read_text(encoding="utf-8"))
    doc["problem"]["source"] = str(tmp_path / "gone.yaml")
    (copy / "result.json").write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(ConfigError, match=r"result\.json: problem\.source = .*gone\.yaml"):
        load_result_folder(copy)


def test_an_edited_problem_copy_is_refused(panda_result, tmp_path):
    """A problem that no longer describes itself as result.json recorded is not used."""
    copy = tmp_path / "edited"
    shutil.copytree(panda_result, copy)
    text = (copy / PROBLEM_COPY).read_text(encoding="utf-8")
    (copy / PROBLEM_COPY).write_text(text.replace("length: 0.3", "length: 0.25"), "utf-8")
    with pytest.raises(ConfigError, match=r"result\.json: problem\.task = .* differs"):
        load_result_folder(copy)


# -- the command ---------------------------------------------------------------------------------------


def test_export_command_writes_and_prints(panda_result, tmp_path, capsys):
    """`ikopt export DIR --rate 1000 --optimum 2 --out OUT` writes the three files and prints
    every check with its worst value, time and joint."""
    out = tmp_path / "exp"
    args = ["export", str(panda_result), "--rate", "1000", "--optimum", "2", "--out", str(out),
            "--tracking-tolerance", str(TRACKING)]  # fmt: skip
    assert main(args) == 0
    text = capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir() if p.name != MARKER) == [
        "joint_trajectory.json", "report.json", "trajectory.csv"]  # fmt: skip
    assert "optimum 2 of" in text and "1000 Hz" in text and "all checks passed" in text
    assert "ends at rest (qd = qdd = 0 at t = T)" in text
    for quantity in ("joint_position", "joint_velocity", "joint_torque", "tracking_position"):
        assert quantity in text
    assert json.loads((out / "report.json").read_text(encoding="utf-8"))["optimum"] == 2


def test_export_command_default_folder(panda_result, capsys):
    """Without --out the export goes inside the result folder."""
    assert main(["export", str(panda_result), "--rate", "250"]) == 0
    assert (panda_result / "export_250hz_optimum1" / "joint_trajectory.json").is_file()
    shutil.rmtree(panda_result / "export_250hz_optimum1")


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--rate", "0"], "command line: --rate = 0.0: must be a positive number"),
        (["--rate", "-1000"], "command line: --rate = -1000.0: must be a positive number"),
        (["--rate", "nan"], "command line: --rate = nan: must be a positive number"),
        (["--rate", "1000", "--optimum", "0"], "command line: --optimum = 0: out of range"),
        (["--rate", "1000", "--optimum", "99"], "command line: --optimum = 99: out of range"),
    ],
)
def test_bad_options_exit_2_with_one_line(panda_result, tmp_path, capsys, args, needle):
    out = tmp_path / "never"
    assert main(["export", str(panda_result), *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ikopt: error: ") and needle in err[0]
    assert not out.exists()


@pytest.mark.parametrize("case", ["empty", "missing", "file"])
def test_not_a_result_folder_exits_2_with_one_line(tmp_path, capsys, case):
    target = tmp_path / "x"
    if case == "empty":
        target.mkdir()
    elif case == "file":
        target.write_text("not a folder", encoding="utf-8")
    assert main(["export", str(target), "--rate", "1000"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"ikopt: error: {target}: <folder> = ")


def test_missing_optima_file_exits_2(panda_result, tmp_path, capsys):
    """A result folder whose trajectory files are gone names the missing file."""
    copy = tmp_path / "broken"
    shutil.copytree(panda_result, copy)
    (copy / "optima.npz").unlink()
    (copy / "trajectory.npz").unlink()
    assert main(["export", str(copy), "--rate", "1000"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "trajectory.npz" in err[0] and "missing file" in err[0]


# -- the report and the printed lines of a synthetic export ------------------------------------------


def synthetic_export(**changes) -> export.ExportedTrajectory:
    """An export of three samples at 10 Hz of two revolute joints, with hand-picked checks (a
    position margin, a violated velocity, an unlimited power, a tracking error within its
    tolerance), whose report and printed lines are written out by hand below."""
    t = np.array([0.0, 0.1, 0.2])
    z = np.zeros((3, 2))
    checks = (
        export.Check("joint_position", 1.5, 2.0, -0.5, 0.1, "a", False),
        export.Check("joint_velocity", -3.0, -2.5, 0.5, 0.2, "b", True),
        export.Check("joint_power", 4.0, None, None, 0.0, "a", False),
        export.Check("tracking_position", 2e-5, 1e-4, -8e-5, 0.1, None, False),
    )
    fields = dict(source=Path("/results/run"), problem_name="demo", optimum=2, count=3,
                  rate=10.0, t=t, q=z, qd=z, qdd=z, tau_rigid_body=z, tau_friction=z,
                  joint_names=("a", "b"), joint_units=(export.REVOLUTE_UNITS,) * 2,
                  start="clamped", end="rest", end_note="", node_error=1e-12, checks=checks,
                  tolerances={"limit": 1e-6, "tracking": 1e-4})  # fmt: skip
    fields.update(changes)
    return export.ExportedTrajectory(**fields)


def test_report_of_a_synthetic_export_by_hand():
    """report(): every field of report.json, written out (the timing fixed, one violation)."""
    ex = synthetic_export()
    assert not ex.ok and [c.quantity for c in ex.violations] == ["joint_velocity"]
    assert ex.report() == {
        "result": "/results/run", "problem": "demo", "optimum": 2, "optima": 3,
        "rate_hz": 10.0, "samples": 3, "duration_s": 0.2,
        "interpolation": {
            "method": "C2 cubic spline through the nodes (scipy CubicSpline; with a rest end "
            "make_interp_spline, one more knot in the last interval)",
            "start": "clamped", "end": "rest", "ends_at_rest": True, "end_note": ""},
        "torques": {
            "tau_rigid_body": "pinocchio rnea(q, qd, qdd) [N m]",
            "tau_friction": "viscous joint friction: friction * qd [N m]",
            "checked": "tau_rigid_body + tau_friction (what the drives must give)",
            "joint_trajectory_effort": "tau_rigid_body"},
        "timing": {"kind": "fixed"}, "node_error_rad": 1e-12,
        "tolerances": {"limit": 1e-6, "tracking": 1e-4},
        "checks": [c.describe() for c in ex.checks], "ok": False,
    }  # fmt: skip
    assert ex.checks[1].describe() == {"quantity": "joint_velocity", "value": -3.0,
                                       "limit": -2.5, "excess": 0.5, "time_s": 0.2,
                                       "joint": "b", "violated": True}  # fmt: skip


def test_summary_lines_of_a_synthetic_export_by_hand():
    """The printed lines: the header, the rest end, then one line per check: a margin, an
    excess with VIOLATED, no limit, a tracking error against its tolerance."""
    assert export.summary_lines(synthetic_export()) == [
        "demo: optimum 2 of 3 resampled at 10 Hz (3 points over 0.2 s), cubic spline: start "
        "clamped, end rest; through the nodes within 1e-12 rad",
        "  ends at rest (qd = qdd = 0 at t = T)",
        "  joint_position  worst 1.5 rad at t = 0.1 s, a (limit 2 rad, margin 0.5 rad): ok",
        "  joint_velocity  worst -3 rad/s at t = 0.2 s, b (limit -2.5 rad/s, exceeds by 0.5 "
        "rad/s): VIOLATED",
        "  joint_power     worst 4 W at t = 0 s, a (no limit)",
        "  tracking_position max 2e-05 m at t = 0.1 s (tolerance 0.0001 m): ok",
    ]  # fmt: skip


def test_a_free_timing_export_reports_its_path_columns_and_units():
    """A free-timing export on arc length [m]: rate unit m/s, the CSV's last columns
    "s [m]" and "ds/dt [m/s]", the timing block of report.json and the printed line; on a
    waypoint spline's time [s] the rate is [-]."""
    s = np.array([0.0, 0.05, 0.1])
    ex = synthetic_export(end="not-a-knot", end_note="still moving", path_parameter=s,
                          path_rate=np.array([0.0, 1.0, 0.5]), path_unit="m")  # fmt: skip
    assert ex.rate_unit == "m/s" and not ex.ends_at_rest
    assert export.timing_columns(ex) == ("s [m]", "ds/dt [m/s]")
    assert export.csv_header(ex)[-2:] == ["s [m]", "ds/dt [m/s]"]
    assert export.csv_header(ex)[:2] == ["t [s]", "q_a [rad]"] and len(export.csv_header(ex)) == 13
    rows = export.csv_text(ex).splitlines()
    assert rows[2].split(",")[-2:] == ["0.05", "1.0"]
    assert ex.timing_report() == {
        "kind": "free", "parameter_unit": "m", "rate_unit": "m/s",
        "columns": ["s [m]", "ds/dt [m/s]"], "s_end": 0.1, "peak_rate": 1.0,
        "interpolation": "monotone cubic Hermite through the nodes' s_k (PCHIP slopes, zero "
        "at a start at rest)"}  # fmt: skip
    lines = export.summary_lines(ex)
    assert lines[1] == "  does NOT end at rest: still moving"
    assert lines[2] == ("  free timing: s from 0 to 0.1 m, peak ds/dt 1 m/s (columns s [m], "
                        "ds/dt [m/s])")  # fmt: skip
    assert synthetic_export(path_parameter=s, path_rate=s, path_unit="s").rate_unit == "-"


def test_default_export_folder_names_the_rate_and_the_optimum():
    """At 2.5 Hz, optimum 2: export_2p5hz_optimum2 inside the result folder."""
    ex = synthetic_export(rate=2.5)
    assert export.default_out_dir(ex) == Path("/results/run") / "export_2p5hz_optimum2"


@pytest.mark.parametrize("rate", (0.0, -1.0, float("nan"), float("inf"), "10"))
def test_a_rate_that_is_not_a_positive_number_is_refused(rate):
    """check_rate: 0, negative, nan, inf and a string are refused naming --rate."""
    with pytest.raises(ConfigError, match="--rate"):
        export.check_rate(rate)
    assert export.check_rate(250) == 250.0
