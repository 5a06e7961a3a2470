"""``ikopt improve``: a recorded joint motion (CSV, ROS 2 JointTrajectory JSON, rosbag2) is
fitted as a waypoint path and audited against the nearest local and the global optimum.

The default tests run on the planar validation line (a recording made from IBGKP's third
optimum resampled at 1 kHz by ``ikopt export``, with +-1e-5 rad uniform noise); the Panda pose
line's audit is marked slow."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import ikopt
from ikopt.cli import main
from ikopt.errors import ConfigError
from ikopt.results.export import export_result, write_export
from ikopt.results.improve import read_recording

ROOT = Path(__file__).resolve().parents[1]
NOISE = 1e-5  # [rad], uniform
#: IBGKP in the audit of the planar line (its multi-start finds the line's best optimum)
SMALL = {"n_runs": 12, "initial_configurations": 12}


def noisy_csv(export_dir: Path, out: Path, seed: int = 0) -> Path:
    """The export's trajectory.csv (t, q_<joint>...) with uniform noise on every position."""
    with (export_dir / "trajectory.csv").open() as stream:
        rows = list(csv.reader(stream))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    cols = [k for k, h in enumerate(header) if h.startswith("q_")]
    rng = np.random.default_rng(seed)
    data[:, cols] += rng.uniform(-NOISE, NOISE, (len(data), len(cols)))
    with out.open("w", newline="") as stream:
        w = csv.writer(stream)
        w.writerow(["t", *(header[k] for k in cols)])
        for row in data:
            w.writerow([repr(float(row[0])), *(repr(float(row[k])) for k in cols)])
    return out


def task_gap(task_a, task_b, duration: float) -> dict[str, float]:
    """Largest difference of two tasks' references over [0, duration] (each part, its unit)."""
    t = np.linspace(0.0, duration, 2001)
    err = task_b.tracking_errors(task_b.difference(task_b.reference(t).value,
                                                   task_a.reference(t).value))  # fmt: skip
    return {k: float(v.max()) for k, v in err.items()}


@pytest.fixture(scope="module")
def planar(tmp_path_factory):
    """IBGKP on the validation line, its third optimum exported at 1 kHz, a noisy recording
    of it, and the audit of that recording (position space)."""
    work = tmp_path_factory.mktemp("improve_planar")
    problem = ikopt.load_problem(ROOT / "problems" / "validation_line.yaml")
    result = ikopt.plan(problem, "ibgkp", **SMALL)
    folder = result.save(work / "ibgkp")
    exported = export_result(folder, 1000.0, 3, problem=problem)
    export_dir = write_export(exported, work / "export3")
    recording = noisy_csv(export_dir, work / "recording.csv")
    imp = ikopt.improve(recording, "planar3r", space="position", ibgkp=SMALL)
    return {"problem": problem, "result": result, "export": export_dir, "recording": recording,
            "improvement": imp, "work": work}  # fmt: skip


def test_recording_is_read_in_the_robots_joint_order(planar):
    robot = planar["problem"].robot
    rec = read_recording(planar["recording"], robot)
    assert rec.rate == pytest.approx(1000.0)
    assert rec.q.shape == (1001, robot.nq)
    reference = planar["result"].optima[2]
    # the recording passes through the optimum's nodes (every 10th sample) within the noise
    assert np.max(np.abs(rec.q[::10] - reference.q)) <= NOISE * (1 + 1e-9)


def test_fitted_path_matches_the_original_task(planar):
    imp = planar["improvement"]
    gap = task_gap(imp.problem.task, planar["problem"].task, 1.0)
    assert gap["position_m"] < 2e-5
    fit = imp.fit
    assert fit.position_m < fit.tolerance[0]


def test_reported_fit_deviation_is_the_recordings_distance_to_its_path(planar):
    """The reported deviation is the largest distance [m] of the recorded tool positions
    (Pinocchio forward kinematics) from the fitted path at the recorded times."""
    imp = planar["improvement"]
    rec, robot = imp.recording, imp.problem.robot
    p = np.array([robot.frame_placement(q).translation[:2] for q in rec.q])
    ref = imp.problem.task.reference(rec.t).value
    assert imp.fit.position_m == pytest.approx(np.max(np.linalg.norm(p - ref, axis=1)), rel=1e-9)


def test_global_optimum_equals_ibgkps_best_on_the_original_problem(planar):
    imp, best = planar["improvement"], planar["result"].evaluation.objective
    assert imp.best.success
    assert imp.best.evaluation.objective == pytest.approx(best, rel=5e-3)


def test_nearest_local_optimum_lies_between_global_and_recorded(planar):
    imp = planar["improvement"]
    assert imp.nearest.success
    near = imp.nearest.evaluation.objective
    assert imp.best.evaluation.objective * (1 - 1e-6) <= near
    assert near <= imp.recorded.objective * (1 + 1e-3)
    # the recording is IBGKP's third optimum: the nearest optimum is that one (0.0427 J s)
    third = planar["result"].details["optima"][2]["objective"]
    assert near == pytest.approx(third, rel=5e-3)
    assert imp.rows[2]["saving_kinetic_energy"] == pytest.approx(
        1 - imp.best.evaluation.kinetic_energy_integral / imp.recorded.kinetic_energy_integral)


def test_joint_trajectory_json_reads_as_the_csv(planar):
    robot = planar["problem"].robot
    a = read_recording(planar["export"] / "joint_trajectory.json", robot)
    b = read_recording(planar["export"] / "trajectory.csv", robot)
    assert np.allclose(a.t, b.t, atol=1e-9) and np.allclose(a.q, b.q, atol=1e-12)


def test_rosbag2_joint_states_read_as_the_csv(planar, tmp_path):
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    robot = planar["problem"].robot
    rec = read_recording(planar["recording"], robot)
    store = get_typestore(Stores.ROS2_HUMBLE)
    JointState = store.types["sensor_msgs/msg/JointState"]
    Header, Time = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    names = [*reversed(robot.joint_names), "gripper"]  # another order, and an extra joint
    bag = tmp_path / "bag"
    start = 1_700_000_000 * 10**9  # [ns] a wall-clock stamp: the recording starts there
    with Writer(bag, version=9) as writer:
        conn = writer.add_connection("/joint_states", JointState.__msgtype__, typestore=store)
        for t, q in zip(rec.t, rec.q):
            ns = start + round(t * 1e9)
            msg = JointState(
                header=Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=""),
                name=names, position=np.array([*q[::-1], 0.01]),
                velocity=np.zeros(0), effort=np.zeros(0),
            )  # fmt: skip
            writer.write(conn, ns, store.serialize_cdr(msg, JointState.__msgtype__))
    got = read_recording(bag, robot)
    assert np.allclose(got.t, rec.t, atol=2e-9)
    assert np.allclose(got.q, rec.q, atol=1e-12)


def test_command_writes_the_audit_and_the_exports(planar, tmp_path, capsys):
    """``ikopt improve`` on the exported JointTrajectory JSON: the savings table, the figure,
    and both improved plans exported at the recording's rate."""
    out = tmp_path / "audit"
    code = main(["improve", str(planar["export"] / "joint_trajectory.json"), "--robot",
                 "planar3r", "--space", "position", "--runs", "4", "--out", str(out)])  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    assert "| global optimum (IBGKP) | success |" in text
    summary = json.loads((out / "improve.json").read_text())
    assert summary["path_fit"]["max_deviation_m"] < 1e-4
    for name in ("nearest", "global"):
        assert summary["exports"][name]["ok"]
        assert (out / name / "export" / "joint_trajectory.json").is_file()
    assert (out / "savings.png").stat().st_size > 1000
    assert "kinetic-energy integral [J s]" in (out / "savings.md").read_text()


def test_run_config_form(planar, tmp_path):
    config = tmp_path / "improve.yaml"
    config.write_text(
        f"improve:\n  recording: {planar['recording']}\n  robot: planar3r\n  space: position\n"
        f"  ibgkp: {{n_runs: 4, initial_configurations: 4}}\n  rate: 100\n  out: audit\n"
    )
    assert main(["improve", str(config)]) == 0
    out = tmp_path / "audit"
    rows = json.loads((out / "improve.json").read_text())["savings"]
    # the recorded motion evaluated as in the Python audit of the same file
    imp = planar["improvement"]
    assert rows[0]["objective"] == pytest.approx(imp.recorded.objective, rel=1e-9)
    export = json.loads((out / "global" / "export" / "report.json").read_text())
    assert export["rate_hz"] == 100


def test_lsv_recording_reports_its_distance_from_the_fitted_path(tmp_path):
    """LSV's open-loop plan drifts off the line; the audit fits the path it really drew and
    says how far the recording is from that fit (within the tolerance) - and from the line it
    was meant to follow, further (the fit follows the drift)."""
    problem = ikopt.load_problem(ROOT / "problems" / "validation_line.yaml")
    lsv = ikopt.plan(problem, "local", method="lsv", dt=0.002)
    rec = ikopt.JointTrajectory(lsv.trajectory.t, lsv.trajectory.q, lsv.trajectory.qd,
                                lsv.trajectory.qdd)  # fmt: skip
    from ikopt.results.improve import Recording, fit_task

    recording = Recording(rec.t, rec.q, 1 / rec.dt, "lsv")
    fit = fit_task(problem.robot, recording, space="position")
    drift = lsv.evaluation.summary()["max_tracking_error_m"]
    assert 0 < fit.position_m < 1e-4
    assert drift > 3 * fit.position_m


def test_unknown_joint_names_fail_in_one_line(tmp_path, capsys):
    path = tmp_path / "r.csv"
    path.write_text("t,a,b\n0,0,0\n0.1,0,0\n0.2,0,0\n0.3,0,0\n")
    with pytest.raises(ConfigError, match="joint names"):
        read_recording(path, ikopt.load_robot("planar3r"))
    assert main(["improve", str(path)]) == 2  # no --robot
    out = str(tmp_path / "audit")
    assert main(["improve", str(path), "--robot", "planar3r", "--tolerance", "-1", "1",
                 "--out", out]) == 2  # fmt: skip
    assert "tolerance" in capsys.readouterr().err.splitlines()[-1]


def test_existing_output_folder_is_refused_before_the_work(planar, tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    code = main(["improve", str(planar["recording"]), "--robot", "planar3r", "--out", str(mine)])
    assert code == 2
    assert "--out" in capsys.readouterr().err
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]


@pytest.mark.slow
def test_panda_pose_line_recording_of_the_third_optimum(tmp_path):
    """The Panda pose line's third IBGKP optimum (0.3252 J s), exported at 1 kHz, with
    +-1e-5 rad noise, through ``ikopt improve``: the fitted path within 2e-5 m and 2e-5 rad
    of the line, the global optimum IBGKP's best on the line (0.3212 J s) within 0.5 %, the
    nearest local optimum between the two."""
    from ikopt.config.loader import load_run

    run = load_run(ROOT / "configs" / "spatial" / "panda_pose_line.yaml")
    result = ikopt.plan(run.problem, ikopt.make_planner("ibgkp", run.settings, run.seed))
    folder = result.save(tmp_path / "ibgkp")
    export_dir = write_export(export_result(folder, 1000.0, 3, problem=run.problem),
                              tmp_path / "export3")  # fmt: skip
    recording = noisy_csv(export_dir, tmp_path / "recording.csv")
    out = tmp_path / "audit"
    assert main(["improve", str(recording), "--robot", "panda", "--out", str(out)]) == 0
    summary = json.loads((out / "improve.json").read_text())
    from ikopt.results.improve import fit_task

    robot = run.problem.robot
    fit = fit_task(robot, read_recording(recording, robot))  # the command's own fit
    assert summary["path_fit"]["max_deviation_m"] == pytest.approx(fit.position_m, rel=1e-9)
    gap = task_gap(fit.task, run.problem.task, 1.0)
    assert gap["position_m"] < 2e-5 and gap["orientation_rad"] < 2e-5
    best = result.evaluation.objective
    rows = {r["motion"]: r for r in summary["savings"]}
    glob = rows["global optimum (IBGKP)"]["objective"]
    near = rows["nearest local optimum"]["objective"]
    assert glob == pytest.approx(best, rel=5e-3)
    assert glob * (1 - 1e-6) <= near <= rows["recorded"]["objective"] * (1 + 1e-3)


def test_electrical_energy_column_with_an_actuator_model(planar):
    """With the robot's actuators (a problem YAML as --robot), the table gains the electrical
    energy [J] of each motion, the exact non-smooth integral of ikopt.costs.ElectricalEnergy."""
    from ikopt.costs import ElectricalEnergy

    robot_file = ROOT / "problems" / "electrical" / "validation_line.yaml"
    imp = ikopt.improve(planar["recording"], robot_file, space="position",
                        ibgkp={"n_runs": 4, "initial_configurations": 4})  # fmt: skip
    assert imp.problem.robot.actuators is not None
    for row, ev in zip(imp.rows, (imp.recorded, imp.nearest.evaluation, imp.best.evaluation)):
        assert row["electrical_energy_J"] == pytest.approx(
            ElectricalEnergy().integral(ev.series, ev.weights), rel=1e-12)
    assert "electrical energy [J]" in imp.table()
    e0, e2 = imp.rows[0]["electrical_energy_J"], imp.rows[2]["electrical_energy_J"]
    assert imp.rows[2]["saving_electrical"] == pytest.approx(1 - e2 / e0)


def test_a_time_column_in_another_unit_is_refused(tmp_path):
    """ikopt's export writes "t [s]"; a recording in milliseconds is refused, not read as
    seconds (a motion 1000x slower)."""
    path = tmp_path / "r.csv"
    path.write_text("t [ms],q_joint1 [rad],q_joint2 [rad],q_joint3 [rad]\n"
                    + "".join(f"{10 * k},0,0,0\n" for k in range(5)))  # fmt: skip
    with pytest.raises(ConfigError, match=r"t \[ms\].*seconds"):
        read_recording(path, ikopt.load_robot("planar3r"))
