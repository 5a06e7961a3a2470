"""``ikopt simulate``: the MuJoCo model written from the Pinocchio model has Pinocchio's M(q) and
inverse dynamics (every built-in robot, a user URDF); a replayed plan draws the kinetic-energy
integral it planned (within 0.1 % at 1 ms); the M(q)-scaled PD tracks where textbook fixed
gains diverge; the simulation/ folder, the model-error study and bad input (no MuJoCo, bad
options) as the CLI and the Python API meet them. The independent source is MuJoCo itself."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

mujoco = pytest.importorskip("mujoco")

from ikopt.cli import main  # noqa: E402
from ikopt.errors import IkoptError  # noqa: E402
from ikopt.model.builtin import BUILTIN, EXAMPLE_ARMS, SPACECRAFT  # noqa: E402
from ikopt.model.urdf import load_urdf  # noqa: E402
from ikopt.results import export  # noqa: E402
from ikopt.results.folder import load_result_folder  # noqa: E402
from ikopt.simulation.controllers import FixedGainPD  # noqa: E402
from ikopt.simulation.mjcf import build_mujoco_model, full_mass_matrix  # noqa: E402
from ikopt.simulation.replay import PlantError, replay  # noqa: E402
from ikopt.simulation.study import model_error_study  # noqa: E402
from tests.helpers import CONFIGS, PROBLEMS, get_robot  # noqa: E402

DYNAMICS_TOL = 1e-10  # [kg m^2] for M(q), [N m] for the inverse dynamics
ENERGY_TOL = 1e-3  # relative, kinetic-energy integral simulated vs planned
RATE = 1000.0  # [Hz]

#: A small user URDF: unaligned joint axes, rotated joint origins, off-diagonal inertias,
#: damping, gravity (the default -9.81 m/s^2 along z).
USER_URDF = """<?xml version="1.0"?>
<robot name="user3">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.01 0.02 0.1" rpy="0.1 0.2 0.3"/><mass value="1.2"/>
    <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.015"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.2 0 0.01" rpy="0 0 0"/><mass value="0.8"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.012" iyz="0.0007" izz="0.011"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.05 0.01 0" rpy="0.3 0 0"/><mass value="0.3"/>
    <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.002" iyz="0" izz="0.0025"/></inertial></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/><dynamics damping="0.3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.05 0.2" rpy="0.4 -0.2 0.1"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/><dynamics damping="0.2"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 0 0" rpy="0 0.5 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.1" effort="50" velocity="1"/><dynamics damping="1.5"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/></joint>
</robot>
"""


def _user_robot(tmp_path):
    path = tmp_path / "user3.urdf"
    path.write_text(USER_URDF, encoding="utf-8")
    return load_urdf(path, "tool")


def _compare_dynamics(robot, seed: int = 0, states: int = 10) -> tuple[float, float]:
    """Largest |M_mujoco - M_pinocchio| and |qfrc_inverse - (rnea + friction qd)| over random
    states (positions within the limits where finite, velocities and accelerations in [-2, 2])."""
    model = build_mujoco_model(robot)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    lower = np.where(np.isfinite(robot.limits.lower), robot.limits.lower, -np.pi)
    upper = np.where(np.isfinite(robot.limits.upper), robot.limits.upper, np.pi)
    worst_m = worst_tau = 0.0
    for _ in range(states):
        q = rng.uniform(lower, upper)
        qd, qdd = rng.uniform(-2, 2, robot.nv), rng.uniform(-2, 2, robot.nv)
        data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(model, data)
        worst_m = max(worst_m, float(np.abs(full_mass_matrix(model, data)
                                            - robot.mass_matrix(q)).max()))  # fmt: skip
        # qfrc_inverse = M qdd + bias - passive: the damping enters as + friction qd
        tau = robot.inverse_dynamics(q, qd, qdd, friction=True)
        worst_tau = max(worst_tau, float(np.abs(data.qfrc_inverse - tau).max()))
    return worst_m, worst_tau


# the spacecraft's free joint has MuJoCo's own velocity convention (tests/test_spacecraft_mujoco.py)
@pytest.mark.parametrize("name", [*(n for n in BUILTIN if n not in SPACECRAFT), *EXAMPLE_ARMS,
                                  "planar3r_vertical"])  # fmt: skip
def test_builtin_robot_dynamics_equal_pinocchio(name):
    """M(q) (mj_fullM) and the inverse dynamics (mj_inverse, joint damping included) equal
    Pinocchio's crba and rnea + friction qd to 1e-10 at random states."""
    robot = get_robot(name)
    worst_m, worst_tau = _compare_dynamics(robot)
    assert worst_m <= DYNAMICS_TOL, f"{name}: M(q) differs by {worst_m:.3g}"
    assert worst_tau <= DYNAMICS_TOL, f"{name}: inverse dynamics differ by {worst_tau:.3g} N m"


def test_user_urdf_dynamics_equal_pinocchio(tmp_path):
    """A user URDF (unaligned axes, a prismatic joint, off-diagonal inertias, damping, gravity):
    M(q) and the inverse dynamics equal Pinocchio's to 1e-10."""
    robot = _user_robot(tmp_path)
    assert np.any(robot.friction > 0) and np.linalg.norm(robot.model.gravity.linear) > 9
    worst_m, worst_tau = _compare_dynamics(robot)
    assert worst_m <= DYNAMICS_TOL and worst_tau <= DYNAMICS_TOL, (worst_m, worst_tau)


def test_tool_frames_are_sites_at_their_placement(tmp_path):
    """Every Pinocchio frame (the end effector included) is a MuJoCo site at the same world
    position as Pinocchio's forward kinematics (1e-12 m)."""
    robot = _user_robot(tmp_path)
    model = build_mujoco_model(robot)
    data = mujoco.MjData(model)
    q = np.array([0.3, -0.7, 0.05])
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    for frame in ("tool", "l2", robot.ee_frame):
        site = model.site(frame).id
        expected = robot.frame_placement(q, frame).translation
        assert np.abs(data.site_xpos[site] - expected).max() <= 1e-12, frame


# -- replays -----------------------------------------------------------------------------------
def _lsv_result(tmp_path: Path, problem: str) -> Path:
    """LSV (dt 10 ms, feedback 50 1/s) on ``problems/<problem>``: a cheap plan to replay."""
    config = tmp_path / "lsv.yaml"
    doc = {"problem": str(PROBLEMS / f"{problem}.yaml"),
           "planner": {"kind": "local", "method": "lsv", "dt": 0.01, "feedback_gain": 50.0},
           "output": {"figures": False}, "seed": 0}  # fmt: skip
    config.write_text(yaml.safe_dump(doc), encoding="utf-8")
    out = tmp_path / "result"
    assert main(["run", str(config), "--out", str(out), "--no-view"]) == 0
    return out


def _replay(folder: Path, controller="pd"):
    problem = load_result_folder(folder).problem
    plan = export.export_result(folder, RATE, 1, problem=problem)
    return problem, plan, replay(problem, plan, controller)


def _assert_energy(sim) -> None:
    ke = sim.metrics["kinetic_energy_integral_Js"]
    assert not sim.diverged
    assert abs(ke["relative_difference"]) <= ENERGY_TOL, ke
    # the plant's kinetic energy is MuJoCo's own (mj_energyVel), the plan's Pinocchio's
    assert ke["planned"] > 0


def test_validation_line_energy_is_replayed(planar_result):
    """The validation line's IBGKP optimum, replayed at 1 kHz under the scaled PD and open
    loop: its kinetic-energy integral within 0.1 % of the plan's."""
    for controller in ("pd", "feedforward"):
        _, _, sim = _replay(planar_result, controller)
        _assert_energy(sim)


@pytest.mark.parametrize("problem", ["spatial/panda_pose_line", "spatial/ur5_torch"])
def test_spatial_plan_energy_is_replayed(tmp_path, problem):
    """An LSV plan of the Panda pose line and of the UR5 torch, replayed at 1 kHz under the
    scaled PD: kinetic-energy integral within 0.1 %, the pose tracked within 1e-4 m and rad."""
    _, _, sim = _replay(_lsv_result(tmp_path, problem))
    _assert_energy(sim)
    assert sim.metrics["task_position_m"]["max"] <= 1e-4
    assert sim.metrics["task_orientation_rad"]["max"] <= 1e-4


@pytest.mark.slow
@pytest.mark.parametrize("config", ["quickstart", "spatial/panda_pose_line", "spatial/ur5_torch"])
def test_shipped_ibgkp_plan_energy_is_replayed(tmp_path, config):
    """The shipped IBGKP configs' best optima, every controller: kinetic-energy integral within
    0.1 % of the plan's at 1 ms."""
    out = tmp_path / "result"
    assert main(["run", str(CONFIGS / f"{config}.yaml"), "--out", str(out), "--no-figures",
                 "--no-view"]) == 0  # fmt: skip
    for controller in ("feedforward", "pd", "computed_torque"):
        _, _, sim = _replay(out, controller)
        _assert_energy(sim)


def test_fixed_gain_pd_diverges_scaled_pd_tracks(tmp_path):
    """On the Panda (light wrist: h Kd / M_77 > 2 for Kp 400, Kd 40 at 1 ms) the textbook PD
    diverges within 0.1 s; the M(q)-scaled PD and the computed torque track within 1e-4 m."""
    folder = _lsv_result(tmp_path, "spatial/panda_pose_line")
    problem, plan, _ = _replay(folder, "feedforward")
    robot = problem.robot
    assert 1e-3 * 40.0 / robot.mass_matrix(plan.q[0])[-1, -1] > 2.0  # the premise
    fixed = replay(problem, plan, FixedGainPD(kp=400.0, kd=40.0))
    assert fixed.diverged and fixed.diverged_at < 0.1
    for controller in ("pd", "computed_torque"):
        sim = replay(problem, plan, controller)
        assert not sim.diverged
        assert sim.metrics["task_position_m"]["max"] <= 1e-4, controller


def test_model_error_plants_differ_and_repeat(planar_result):
    """Perturbed plants: the energy drawn spreads (masses ±10 %), the draws repeat for the same
    seed, and zero error gives the nominal replay."""
    problem = load_result_folder(planar_result).problem
    plan = export.export_result(planar_result, RATE, 1, problem=problem)
    nominal = replay(problem, plan, "pd").metrics["kinetic_energy_integral_Js"]["simulated"]
    rows = model_error_study(problem, plan, "pd", PlantError(masses=0.1, friction=0.5), 4, seed=3)
    again = model_error_study(problem, plan, "pd", PlantError(masses=0.1, friction=0.5), 4, seed=3)
    energies = [r["kinetic_energy_integral_Js"] for r in rows]
    assert energies == [r["kinetic_energy_integral_Js"] for r in again]
    assert max(abs(e / nominal - 1) for e in energies) > 1e-3
    assert all(abs(e / nominal - 1) < 0.15 for e in energies)
    zero = model_error_study(problem, plan, "pd", PlantError(), 1)
    assert zero[0]["kinetic_energy_integral_Js"] == pytest.approx(nominal, rel=1e-12)


# -- the command -------------------------------------------------------------------------------
def test_simulate_writes_its_folder(planar_result, tmp_path, capsys):
    """``ikopt simulate`` writes simulation.json / .csv / .png and prints the summary; a second
    run replaces its own folder; a folder it did not write is refused (exit 2, untouched)."""
    out = tmp_path / "sim"
    assert main(["simulate", str(planar_result), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "kinetic-energy integral" in printed and "planned" in printed
    doc = json.loads((out / "simulation.json").read_text(encoding="utf-8"))
    assert doc["controller"]["kind"] == "pd" and not doc["diverged"]
    assert {"simulation.csv", "simulation.png"} <= {p.name for p in out.iterdir()}
    rows = (out / "simulation.csv").read_text(encoding="utf-8").splitlines()
    assert len(rows) == doc["samples"] + 1
    assert main(["simulate", str(planar_result), "--out", str(out), "--no-figures",
                 "--controller", "computed_torque"]) == 0  # fmt: skip
    assert json.loads((out / "simulation.json").read_text())["controller"]["kind"] == \
        "computed_torque"  # fmt: skip
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("mine", encoding="utf-8")
    assert main(["simulate", str(planar_result), "--out", str(foreign)]) == 2
    assert [p.name for p in foreign.iterdir()] == ["keep.txt"]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--rate", "0"], "--rate"),
        (["--optimum", "99"], "--optimum"),
        (["--model-error", "masses=2"], "--model-error masses"),
        (["--model-error", "inertia=0.1"], "--model-error"),
    ],
)
def test_bad_simulate_options_are_one_line(planar_result, tmp_path, capsys, args, needle):
    """Bad options: exit 2, one line on stderr naming the option, nothing written."""
    out = tmp_path / "sim"
    assert main(["simulate", str(planar_result), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]
    assert not out.exists()


def test_without_mujoco_the_command_says_how_to_install(planar_result, monkeypatch, capsys):
    """No MuJoCo: ``ikopt simulate`` exits 2 with one line naming the install command, and
    ``ikopt.simulate`` raises the IkoptError."""
    import ikopt

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco -> ImportError
    assert main(["simulate", str(planar_result)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'ikopt[sim]'" in err[0]
    with pytest.raises(IkoptError, match="pip install"):
        ikopt.simulate(planar_result)
    assert not (planar_result / "simulation").exists()


# -- contacts ----------------------------------------------------------------------------------
def _coal_first_penetration(problem, plan, geometry) -> tuple[float | None, tuple]:
    """First sample time [s] where coal finds the robot's ``geometry`` in an obstacle, and the
    pair."""
    from ikopt.scene.exact import ExactChecker

    checker = ExactChecker(problem.robot, problem.constraint("clearance").scene, geometry)
    for t, q in zip(plan.t, plan.q):
        d = checker.distances(q)
        if d.min() <= 0:
            return float(t), checker.pairs[int(np.argmin(d))]
    return None, ()


def test_colliding_plan_contacts_when_coal_says(tmp_path):
    """Plain LSV on the Panda box problem (no collision rule) drives a link into the box: MuJoCo
    reports the contact within 2 ms of the first sample where coal finds a penetration, between
    the same link and the box, with the URDF's collision meshes (0.7 s) and with the scene's
    fitted capsules (0.5 s: they bound the meshes)."""
    config = tmp_path / "lsv_box.yaml"
    doc = {"problem": str(PROBLEMS / "spatial/panda_box.yaml"),
           "planner": {"kind": "local", "method": "lsv", "dt": 0.01, "feedback_gain": 50.0,
                       "collision_rule": False},
           "output": {"figures": False}, "seed": 0}  # fmt: skip
    config.write_text(yaml.safe_dump(doc), encoding="utf-8")
    out = tmp_path / "result"
    main(["run", str(config), "--out", str(out), "--no-view"])  # status 3: it collides
    problem = load_result_folder(out).problem
    plan = export.export_result(out, RATE, 1, problem=problem)
    from ikopt.simulation.contacts import ContactModel

    firsts = []
    for geometry in ("meshes", "primitives"):
        t_coal, pair = _coal_first_penetration(problem, plan, geometry)
        assert t_coal is not None
        sim = replay(problem, plan, "pd", scene_mjcf=ContactModel.of(problem, geometry))
        assert sim.contacts, f"MuJoCo saw no contact ({geometry})"
        t_mj, robot_geom, obstacle, depth = sim.contacts[0]
        assert abs(t_mj - t_coal) <= 2e-3, (geometry, t_mj, t_coal)
        assert (robot_geom, obstacle) == pair and depth <= 0
        firsts.append(t_mj)
    assert firsts[1] < firsts[0] - 0.1  # the capsules touch first


@pytest.mark.slow
def test_ibgkp_box_plan_has_no_contact(tmp_path):
    """The IBGKP plan of the Panda box problem (configs/spatial/panda_box.yaml, about a minute)
    touches nothing in MuJoCo."""
    out = tmp_path / "result"
    assert main(["run", str(CONFIGS / "spatial/panda_box.yaml"), "--out", str(out),
                 "--no-figures", "--no-view"]) == 0  # fmt: skip
    problem = load_result_folder(out).problem
    plan = export.export_result(out, RATE, 1, problem=problem)
    from ikopt.simulation.contacts import ContactModel

    for geometry in ("meshes", "primitives"):
        sim = replay(problem, plan, "pd", scene_mjcf=ContactModel.of(problem, geometry))
        assert sim.contacts == () and not sim.diverged


def test_contacts_need_a_scene(planar_result, tmp_path, capsys):
    """--contacts on a problem without obstacles: exit 2, one line naming the option."""
    assert main(["simulate", str(planar_result), "--contacts", "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--contacts" in err[0] and "no obstacle scene" in err[0]


def test_simulate_takes_a_planner_result(tmp_path):
    """``ikopt.simulate`` on an in-memory Result (LSV on the validation line) replays the same
    samples as on its saved folder: identical simulated kinetic-energy integrals."""
    import ikopt

    problem = ikopt.load_problem(PROBLEMS / "validation_line.yaml")
    result = ikopt.plan(problem, "local", method="lsv", dt=0.01, feedback_gain=10.0)
    sim = ikopt.simulate(result, controller="computed_torque")
    folder = result.save(tmp_path / "saved")
    again = ikopt.simulate(folder, controller="computed_torque")
    key = "kinetic_energy_integral_Js"
    assert sim.metrics[key]["simulated"] == again.metrics[key]["simulated"]
    assert abs(sim.metrics[key]["relative_difference"]) <= ENERGY_TOL


def test_electrical_energy_with_an_actuator_model(tmp_path):
    """A robot with actuators (problems/electrical/validation_line.yaml, LSV): the simulated
    motion's electrical energy is reported, within 0.5 % of the plan's on the same samples,
    and it exceeds the positive mechanical work (copper losses, efficiency)."""
    import ikopt

    problem = ikopt.load_problem(PROBLEMS / "electrical" / "validation_line.yaml")
    result = ikopt.plan(problem, "local", method="lsv", dt=0.01, feedback_gain=10.0)
    m = ikopt.simulate(result, controller="pd").metrics
    e = m["electrical_energy_J"]
    assert e["planned"] > 0 and abs(e["relative_difference"]) <= 5e-3, e
    assert e["simulated"] > m["positive_work_J"]["simulated"]


def test_stiff_joint_damping_gets_substeps():
    """The xArm7's last joint (damping 2 N m s/rad on 1.4e-4 kg m^2) makes one RK4 step of 1 ms
    unstable (h b / M = 14 > 2.8); the replay's substeps (ceil(h max b / M)) keep it stable:
    from a velocity of 1 rad/s with no torque the kinetic energy decays, where one step per
    millisecond blows up."""
    from ikopt.simulation.mjcf import MjcfOptions
    from ikopt.simulation.replay import _warnings_logged, substeps_for

    robot = get_robot("xarm7")
    q0 = np.array([0.0, -0.5, 0.0, 0.9, 0.0, 1.3, 0.0])

    class Plan:  # the two fields substeps_for reads
        q, rate = q0[None, :], RATE

    n = substeps_for(robot, Plan)
    assert n >= 10

    def final_energy(steps: int) -> float:
        model = build_mujoco_model(robot, MjcfOptions(timestep=1.0 / (RATE * steps)))
        model.opt.gravity[:] = 0.0
        data = mujoco.MjData(model)
        data.qpos[:], data.qvel[:] = q0, 1.0
        with _warnings_logged(mujoco):  # no MUJOCO_LOG.TXT in the working folder
            for _ in range(100 * steps):  # 0.1 s
                mujoco.mj_step(model, data)
        unstable = data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)].number > 0
        mujoco.mj_forward(model, data)
        return np.inf if unstable or not np.all(np.isfinite(data.qvel)) else data.energy[1]

    start = robot.kinetic_energy(q0, np.ones(7))
    assert final_energy(n) < start
    assert not final_energy(1) < start


def test_model_error_command_writes_the_study(planar_result, tmp_path, capsys):
    """``--model-error masses=0.1,friction=0.5 --samples 3``: model_error.json holds the
    distributions over the 3 plants and model_error.csv one row per plant; the summary says so."""
    out = tmp_path / "sim"
    argv = ["simulate", str(planar_result), "--out", str(out), "--no-figures",
            "--model-error", "masses=0.1,friction=0.5", "--samples", "3"]  # fmt: skip
    assert main(argv) == 0
    assert "model error (masses ±0.1, friction ±0.5, 3 plants)" in capsys.readouterr().out
    doc = json.loads((out / "model_error.json").read_text(encoding="utf-8"))
    ke = doc["distributions"]["kinetic_energy_integral_Js"]
    assert ke["count"] == 3 and ke["min"] < ke["max"]
    assert len((out / "model_error.csv").read_text(encoding="utf-8").splitlines()) == 4


@pytest.mark.slow
def test_model_error_on_dask_equals_in_process(planar_result, tmp_path):
    """The model-error study on a real Dask cluster (one worker) gives the rows of the
    in-process run: each plant's draw depends on its key, not on the executor (slow: the
    cluster's start-up, 10-20 s on 2 loaded cores)."""
    pytest.importorskip("distributed")
    from ikopt.execution import ExecutorKind, ExecutorSpec, make_executor
    from tests.dask_cluster import local_cluster

    problem = load_result_folder(planar_result).problem
    plan = export.export_result(planar_result, RATE, 1, problem=problem)
    error = PlantError(masses=0.1, friction=0.5)
    serial = model_error_study(problem, plan, "pd", error, 2, seed=5)
    with local_cluster(1, tmp_path / "dask_logs") as cluster:
        spec = ExecutorSpec(ExecutorKind.DASK, address=cluster.address, timeout=120.0)
        with make_executor(spec) as executor:
            remote = model_error_study(problem, plan, "pd", error, 2, seed=5, executor=executor)
    assert remote == serial


def test_a_free_timing_plan_is_refused_in_one_line():
    """The replay measures tracking against the task's own law: a free-timing plan is refused,
    not reported off its path."""
    import dataclasses

    import ikopt
    from ikopt.errors import ConfigError
    from ikopt.simulation.api import exported_plan

    problem = ikopt.load_problem("validation_line")
    free = dataclasses.replace(problem, timing=ikopt.FreeTiming())

    class Planned:  # what exported_plan reads of a Result before any work
        problem = free

        def save(self, folder):
            raise AssertionError("nothing is written before the refusal")

    with pytest.raises(ConfigError, match=r"timing\.kind = 'free'"):
        exported_plan(Planned(), 1000.0)
