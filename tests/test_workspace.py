"""The workspace study (ikopt.studies.workspace, ikopt.report.workspace, ``ikopt workspace``) on a
reduced set: a few dozen short lines, run end to end through the CLI, checked against the
engine run one line at a time and against independent stop-rule detection."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest
import yaml

from ikopt.cli import main
from ikopt.config.loader import load_run, load_workspace
from ikopt.local.engine import EngineSettings, run_batch
from ikopt.local.methods import METHODS
from ikopt.studies.workspace import engine_settings, line_directions, line_tasks, run_workspaces
from tests.helpers import CONFIGS

X0 = [0.4678, 0.0]
CONFIG_1 = [0.4021229176, -0.6236483796, 0]
CONFIG_4 = [-0.2014, 0.6027588142, -0.6478515673]
REDUCED = {
    "start": X0,
    "configurations": {"1": CONFIG_1, "4": CONFIG_4},
    "methods": ["lmke", "lse"],
    "directions": 24,
    "max_duration": 1.5,
    "log_every": 10,
    "lines_per_batch": 8,
    "save_points": True,
    "processes": 2,
}
RULES = {"joint_speed", "tracking_error", "solver", "max_duration"}


def ee_position(robot, q) -> np.ndarray:
    """Pinocchio's world position [m] of the end-effector frame on the robot's task axes."""
    return robot.frame_placement(q).translation[list(robot.task_space.rows)]


def _write(tmp_path, data: dict, name: str = "ws.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("workspace")
    path = _write(tmp, REDUCED)
    out = tmp / "out"
    assert main(["workspace", str(path), "--out", str(out)]) == 0
    with (out / "lines.csv").open(encoding="utf-8") as stream:
        lines = list(csv.DictReader(stream))
    return path, out, lines


def test_cli_writes_every_file(study):
    """Tables, summaries, KI file, JSON, points and 3 contour maps per workspace are written."""
    _, out, _ = study
    for name in ("lines.csv", "workspaces.csv", "correlation.csv", "canonical.csv", "tables.md",
                 "ki.yaml", "workspace.json"):  # fmt: skip
        assert (out / name).stat().st_size > 0, name
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert len(figures) == 4 * 3
    assert all((out / "figures" / f).read_bytes()[:4] == b"\x89PNG" for f in figures)
    assert len(list((out / "points").glob("*.npz"))) == 4
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".out")]


def test_every_line_is_recorded_with_its_rule(study):
    """24 lines per workspace, each with a known rule; the outward line (angle 0, at full
    reach) stops on joint speed, and a line that no rule stopped ran the whole 1.5 s."""
    _, _, lines = study
    assert len(lines) == 4 * 24
    assert {r["rule"] for r in lines} <= RULES
    outward = [r for r in lines if int(r["line"]) == 0]
    assert all(r["rule"] == "joint_speed" for r in outward)
    for r in lines:
        if r["rule"] == "max_duration":
            assert abs(float(r["duration"]) - 1.5) < 1e-9
            assert abs(float(r["length"]) - 0.05 * 1.5) < 1e-9
    assert any(r["rule"] == "max_duration" for r in lines)


def _single(method: str, q0, angle_index: int, duration: float, rules=None):
    """One line of the reduced study alone on the engine (the study's rules, or ``rules``
    logged at every node)."""
    cfg = load_workspace(CONFIGS / "workspace.yaml", lines=24)
    u = line_directions(24, 2).vectors
    axes = cfg.robot.task_space.rows
    task = line_tasks(np.array(X0), u[angle_index : angle_index + 1], 0.05, duration, axes)
    settings = engine_settings(cfg) if rules is None else EngineSettings(log_every=1, rules=rules)
    return run_batch(cfg.robot, METHODS[method](), task, np.array(q0)[None], settings)


@pytest.mark.parametrize("method, config, line", [("lmke", "1", 5), ("lse", "4", 13),
                                                  ("lmke", "4", 0)])  # fmt: skip
def test_batched_lines_equal_one_line_alone(study, method, config, line):
    """A line of a parallel, batched study has the same nodes, rule, total energy and
    kinetic-energy integral as the engine run on that line alone (1e-12)."""
    _, _, lines = study
    rec = next(r for r in lines if r["method"] == method and r["configuration"] == config
               and int(r["line"]) == line)  # fmt: skip
    q0 = CONFIG_1 if config == "1" else CONFIG_4
    run = _single(method, q0, line, 1.5)
    fired = run.fired[0]
    assert int(rec["nodes"]) == int(run.nodes[0])
    assert rec["rule"] == ("max_duration" if fired is None else fired[0].value)
    assert abs(float(rec["total_energy"]) - run.integrals["total_energy"][0]) < 1e-12
    ke = run.integrals["kinetic_energy_integral"][0]
    assert abs(float(rec["kinetic_energy_integral"]) - ke) < 1e-12


def test_joint_speed_stop_is_where_the_speed_first_exceeds_2_rad_s(study):
    """LMKE lines of configuration 1 stopped on joint speed: the same line run without stop
    rules first exceeds 2 rad/s at the recorded rule time, one step after the recorded end."""
    _, _, lines = study
    stopped = [r for r in lines if r["method"] == "lmke" and r["configuration"] == "1"
               and r["rule"] == "joint_speed"]  # fmt: skip
    assert stopped
    for rec in stopped[:4]:
        free = _single("lmke", CONFIG_1, int(rec["line"]), 1.5, rules=())
        speed = np.max(np.abs(free.qd[0]), axis=1)  # every node
        assert np.any(speed > 2.0)
        t_cross = free.t[np.argmax(speed > 2.0)]
        assert abs(float(rec["rule_time"]) - t_cross) < 1e-12
        assert abs(float(rec["duration"]) - (t_cross - 0.001)) < 1e-12


def test_reach_boundary_points_follow_the_logged_end_effector(study):
    """Each line's last logged end-effector point lies within the tracking limit plus one
    logging interval of the line's end point (reach boundary)."""
    _, out, lines = study
    data = np.load(out / "points" / "c4_lmke.npz")
    ends = {int(r["line"]): np.array([float(r["end_x"]), float(r["end_y"])])
            for r in lines if r["method"] == "lmke" and r["configuration"] == "4"}  # fmt: skip
    for line, end in ends.items():
        sel = data["line"] == line
        if not sel.any():
            continue
        last = data["x"][sel][np.argmax(data["t"][sel])]
        assert np.linalg.norm(last - end) <= 0.03 + 0.05 * 0.01 + 1e-9


def test_ki_file_is_read_by_pmci(study, tmp_path):
    """The study's ki.yaml, named by a PMCI run config's ki_file, sets its KI coefficients."""
    _, out, _ = study
    ki = yaml.safe_load((out / "ki.yaml").read_text())
    run = _write(tmp_path, {"problem": str(CONFIGS.parent / "problems/chapter6/c1_line_pi_010.yaml"),
                            "planner": {"kind": "local", "method": "pmci",
                                        "ki_file": str(out / "ki.yaml")}}, "run.yaml")  # fmt: skip
    settings = load_run(run).settings
    assert settings.ki_coefficients == (ki["dynamic_manipulability"], ki["condition_number"])
    doc = json.loads((out / "workspace.json").read_text())
    assert doc["ki"]["dynamic_manipulability"] == ki["dynamic_manipulability"]


def test_parallel_and_serial_studies_agree(tmp_path):
    """2 processes and 1 process, batches of 3 and of all lines: identical line records."""
    cfg = load_workspace(_write(tmp_path, {**REDUCED, "directions": 6, "max_duration": 0.3,
                                           "methods": ["lmke"]}))  # fmt: skip
    a = run_workspaces(dataclasses.replace(cfg, lines_per_batch=3), processes=2)
    b = run_workspaces(dataclasses.replace(cfg, lines_per_batch=0), processes=1)
    for wa, wb in zip(a.workspaces, b.workspaces):
        assert [dataclasses.asdict(r) for r in wa.lines] == [
            dataclasses.asdict(r) for r in wb.lines
        ]
        np.testing.assert_array_equal(wa.points["kinetic_energy"], wb.points["kinetic_energy"])


BAD = [
    ({"configurations": {"1": [0.4, -0.6, 0.0]}}, "configurations.1"),
    ({"methods": ["lmke_wheel"]}, "methods[0]"),
    ({"methods": ["lsv", "lsv"]}, "methods"),
    ({"speed": -0.05}, "speed"),
    ({"directions": 0}, "directions"),
    ({"configurations": {"1": [0.1, 0.2]}}, "configurations.1"),
    ({"ki_method": "pmci", "methods": ["lsv"]}, "ki_method"),
    ({"colour": "red"}, "colour"),
    ({"start": [0.4678]}, "start"),
    ({"configurations": {"a/b": CONFIG_1}}, "configurations.a/b"),
]


@pytest.mark.parametrize("change, key", BAD)
def test_bad_config_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, change, key):
    """A bad workspace config: exit 2, one stderr line naming the file and key, no output."""
    path = _write(tmp_path, {**REDUCED, **change})
    out = tmp_path / "out"
    assert main(["workspace", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and key in err[0]
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["ws.yaml"]


def test_lines_override_must_be_positive(tmp_path, capsys):
    """--lines 0: exit 2, one line naming --lines, nothing written."""
    path = _write(tmp_path, REDUCED)
    assert main(["workspace", str(path), "--out", str(tmp_path / "o"), "--lines", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--lines" in err[0]
    assert not (tmp_path / "o").exists()


def test_floating_robot_takes_the_floating_method_names_only(tmp_path):
    """planar3r_floating accepts lsv_attitude, lse_attitude, lmke_wheel and refuses lsv."""
    from ikopt.errors import ConfigError
    from tests.helpers import get_robot

    robot = get_robot("planar3r_floating")
    q0 = robot.neutral()
    base = {"robot": "planar3r_floating", "start": ee_position(robot, q0).tolist(),
            "configurations": {"4": q0.tolist()}, "ki_method": "lmke_wheel"}  # fmt: skip
    ok = {**base, "methods": ["lsv_attitude", "lse_attitude", "lmke_wheel"]}
    cfg = load_workspace(_write(tmp_path, ok, "ok.yaml"))
    assert cfg.methods == ("lsv_attitude", "lse_attitude", "lmke_wheel")
    with pytest.raises(ConfigError, match="methods"):
        load_workspace(_write(tmp_path, {**base, "methods": ["lmke_wheel", "lsv"]}, "bad.yaml"))


def test_thesis_config_loads_with_15_workspaces():
    """configs/workspace.yaml: 5 configurations on x0 (1e-6 m), 3 methods, 512 lines."""
    cfg = load_workspace(CONFIGS / "workspace.yaml")
    assert len(cfg.configurations) * len(cfg.methods) == 15 and cfg.directions == 512
    for q0 in cfg.configurations.values():
        assert np.linalg.norm(ee_position(cfg.robot, q0) - np.array(X0)) < 1e-6


def test_running_total_energy_series_is_the_cumulative_energy_change():
    """The engine's total_energy series at every node equals the cumulative sum of |dE| of its
    own kinetic-energy series (1e-12 J) and ends at the total_energy integral."""
    run = _single("lse", CONFIG_4, 3, 0.5, rules=())
    ke, te = run.series["kinetic_energy"][0], run.series["total_energy"][0]
    expected = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(ke)))])
    np.testing.assert_allclose(te, expected, rtol=0, atol=1e-12)
    assert abs(te[-1] - run.integrals["total_energy"][0]) < 1e-12


@pytest.mark.parametrize("content", [None, "dynamic_manipulability: 1.0\n", "a: 1\n"])
def test_bad_ki_file_is_refused(tmp_path, capsys, content):
    """A missing KI file, one without condition_number, or one with an unknown key: `ikopt
    validate` exits 2 with one line naming the file."""
    ki = tmp_path / "ki.yaml"
    if content is not None:
        ki.write_text(content, encoding="utf-8")
    problem = CONFIGS.parent / "problems/chapter6/c1_line_pi_010.yaml"
    run = _write(tmp_path, {"problem": str(problem), "planner": {"kind": "local", "method": "pmci",
                                                                 "ki_file": "ki.yaml"}}, "run.yaml")  # fmt: skip
    assert main(["validate", str(run)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ("ki_file" in err[0] or str(ki) in err[0])


# -- the reached area against an independent computation ----------------------------------------
def shoelace(points: np.ndarray) -> float:
    """Area [m^2] of the simple polygon through ``points`` (K, 2) [m] in order (Gauss's
    shoelace formula, the absolute value of half the summed cross products)."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))


def _run_with_lengths(lengths, start=(0.0, 0.0)):
    """A planar WorkspaceRun whose line k (of D) reaches ``lengths[k]`` [m] at angle 2 pi k / D,
    its lines listed out of angle order (reached_area must sort them)."""
    from ikopt.studies.workspace import LineRecord, WorkspaceRun

    D = len(lengths)
    dirs = line_directions(D, 2)
    x0 = np.asarray(start, dtype=float)
    lines = [
        LineRecord(configuration="1", method="lse", line=k, angle=float(dirs.azimuth[k]),
                   rule="max_duration", rule_time=None, duration=1.0, length=float(lengths[k]),
                   end=tuple(x0 + lengths[k] * dirs.vectors[k]), total_energy=0.0,
                   kinetic_energy_integral=0.0, max_kinetic_energy=0.0, nodes=1)
        for k in np.random.default_rng(3).permutation(D)
    ]  # fmt: skip
    return WorkspaceRun("1", "lse", np.zeros(3), lines, {}, start=x0)


def test_reached_area_is_the_shoelace_area_of_the_reach_points():
    """Uneven reaches on 24 lines: the area is the polygon of the end points by the shoelace
    formula (relative 1e-12)."""
    from ikopt.studies.workspace import reached_area

    lengths = np.random.default_rng(7).uniform(0.05, 0.6, 24)
    run = _run_with_lengths(lengths, start=(0.4678, 0.0))
    expected = shoelace(run.boundary())
    assert abs(reached_area(run) - expected) <= 1e-12 * expected


def test_reached_area_of_a_disc_is_the_inscribed_regular_polygon():
    """Every line reaching R = 0.3 m: the regular D-gon inscribed in the disc, D/2 R^2 sin(2 pi/D)
    exactly (1e-12), within 3e-5 of pi R^2 for D = 512."""
    from ikopt.studies.workspace import reached_area

    R, D = 0.3, 512
    area = reached_area(_run_with_lengths(np.full(D, R)))
    assert abs(area - 0.5 * D * R**2 * np.sin(2 * np.pi / D)) <= 1e-12 * R**2
    assert abs(area - np.pi * R**2) <= 3e-5 * np.pi * R**2


def test_workspaces_csv_area_is_the_shoelace_area_of_lines_csv_end_points(study):
    """The study's reached_area_m2 of each workspace is the shoelace area of the end points in
    lines.csv taken in angle order (relative 1e-9)."""
    _, out, lines = study
    with (out / "workspaces.csv").open(encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 4
    for row in rows:
        own = [r for r in lines if (r["configuration"], r["method"])
               == (row["configuration"], row["method"])]  # fmt: skip
        own.sort(key=lambda r: float(r["angle"]))
        points = np.array([[float(r["end_x"]), float(r["end_y"])] for r in own])
        expected = shoelace(points)
        assert abs(float(row["reached_area_m2"]) - expected) <= 1e-9 * expected, row["workspace"]


def test_fibonacci_sphere_is_the_lattice_of_unit_vectors():
    """50 lattice points: unit vectors (1e-12), z_k = 1 - (2k + 1)/50 (1e-15), azimuth
    advancing by the golden angle pi (3 - sqrt 5) from 0 at k = 0 (1e-9)."""
    from ikopt.studies.workspace import fibonacci_sphere

    u = fibonacci_sphere(50)
    k = np.arange(50)
    assert u.shape == (50, 3)
    assert np.max(np.abs(np.linalg.norm(u, axis=1) - 1.0)) <= 1e-12
    assert np.max(np.abs(u[:, 2] - (1.0 - (2 * k + 1) / 50))) <= 1e-15
    az = np.arctan2(u[:, 1], u[:, 0])
    want = np.angle(np.exp(1j * k * np.pi * (3.0 - np.sqrt(5.0))))
    assert np.max(np.abs(np.angle(np.exp(1j * (az - want))))) <= 1e-9


def test_spatial_line_directions_give_the_angles_of_their_vectors():
    """m = 3: the Fibonacci lattice, with azimuth in [0, 2 pi) and elevation such that
    (cos el cos az, cos el sin az, sin el) is each vector again (1e-12)."""
    from ikopt.studies.workspace import fibonacci_sphere

    dirs = line_directions(40, 3)
    assert dirs.spatial and len(dirs) == 40
    assert np.array_equal(dirs.vectors, fibonacci_sphere(40))
    assert np.all((dirs.azimuth >= 0.0) & (dirs.azimuth < 2 * np.pi))
    az, el = dirs.azimuth, dirs.elevation
    back = np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    assert np.max(np.abs(back - dirs.vectors)) <= 1e-12


def test_line_directions_refuse_a_task_space_that_is_neither_planar_nor_spatial():
    with pytest.raises(ValueError, match=r"planar or spatial position task, m = 4$"):
        line_directions(8, 4)


def test_planar_line_directions_are_the_equal_angles_from_x():
    """m = 2, D = 8: angles k pi / 4 from +x, vectors (cos, sin), elevations 0 (1e-15)."""
    dirs = line_directions(8, 2)
    angles = np.arange(8) * np.pi / 4
    assert not dirs.spatial
    assert np.max(np.abs(dirs.azimuth - angles)) <= 1e-15
    assert np.max(np.abs(dirs.vectors - np.column_stack([np.cos(angles), np.sin(angles)]))) <= 1e-15
    assert np.array_equal(dirs.elevation, np.zeros(8))


def test_reached_volume_is_the_sum_of_the_cones():
    """Lengths d_k on D = 6 directions: 4 pi / 6 * sum d_k^3 / 3 [m^3]; all equal to R: the
    ball's 4/3 pi R^3 (1e-12 relative); no lines: 0."""
    from ikopt.studies.workspace import WorkspaceRun, reached_volume

    lengths = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    run = _run_with_lengths(lengths)
    want = 4 * np.pi / 6 * sum(d**3 for d in lengths) / 3
    assert abs(reached_volume(run) - want) <= 1e-12 * want
    ball = reached_volume(_run_with_lengths(np.full(6, 0.3)))
    assert abs(ball - 4.0 / 3.0 * np.pi * 0.3**3) <= 1e-12 * ball
    assert reached_volume(WorkspaceRun("1", "lse", np.zeros(3), [], {})) == 0.0


def test_rule_counts_counts_the_lines_each_rule_ended():
    from ikopt.studies.workspace import rule_counts

    run = _run_with_lengths([0.1, 0.2, 0.3])
    for line, rule in zip(run.lines, ("joint_speed", "max_duration", "joint_speed")):
        line.rule = rule
    assert rule_counts(run) == {"joint_speed": 2, "max_duration": 1}


def test_reached_area_of_two_lines_or_fewer_is_zero():
    """Fewer than three reach points bound no region: 0 m^2."""
    from ikopt.studies.workspace import reached_area

    assert reached_area(_run_with_lengths([0.2, 0.3])) == 0.0


def test_reached_area_of_three_equal_lines_is_the_equilateral_triangle():
    """Three lines reaching R = 0.3 m: the inscribed equilateral triangle, 3 sqrt(3)/4 R^2
    (1e-12 relative)."""
    from ikopt.studies.workspace import reached_area

    want = 3.0 * np.sqrt(3.0) / 4.0 * 0.3**2
    assert abs(reached_area(_run_with_lengths(np.full(3, 0.3))) - want) <= 1e-12 * want
