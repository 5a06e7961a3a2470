"""Waypoint files and their C2 splines (ikopt.task.waypoints); bad waypoint input from the CLI."""

from __future__ import annotations

import subprocess
import sys

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from ikopt.cli import main
from ikopt.errors import ConfigError
from ikopt.task import SplineOrientation, SplinePath, read_waypoints
from tests.helpers import PROBLEMS, ROOT, assert_close

SHIPPED = PROBLEMS / "spatial" / "data" / "xarm7_waypoints.csv"


@pytest.fixture(scope="module")
def spline():
    w = read_waypoints(SHIPPED)
    return w, SplinePath(w), SplineOrientation(w)


def test_spline_passes_every_waypoint(spline):
    w, path, orientation = spline
    s, o = path.sample(w.t), orientation.sample(w.t)
    assert np.max(np.linalg.norm(s.x - w.p, axis=1)) <= 1e-9
    angles = [np.linalg.norm(pin.log3(Rw.T @ R)) for Rw, R in zip(w.R, o.R)]
    assert max(angles) <= 1e-9


def test_spline_derivatives_match_finite_differences(spline):
    w, path, orientation = spline
    t = np.linspace(0.05, w.t[-1] - 0.05, 23)
    h = 1e-6
    lo, mid, hi = path.sample(t - h), path.sample(t), path.sample(t + h)
    assert_close(mid.xd, (hi.x - lo.x) / (2 * h), 1e-7, "velocity")
    assert_close(mid.xdd, (hi.xd - lo.xd) / (2 * h), 1e-6, "acceleration")
    olo, omid, ohi = orientation.sample(t - h), orientation.sample(t), orientation.sample(t + h)
    # world angular velocity: log3(R(t + h) R(t - h)^T) / 2h
    fd = np.array([pin.log3(b @ a.T) for a, b in zip(olo.R, ohi.R)]) / (2 * h)
    assert_close(omid.omega, fd, 1e-7, "angular velocity")
    assert_close(omid.omega_dot, (ohi.omega - olo.omega) / (2 * h), 1e-6, "angular acceleration")


def test_spline_starts_and_ends_at_rest(spline):
    w, path, orientation = spline
    s, o = path.sample([0.0, w.t[-1]]), orientation.sample([0.0, w.t[-1]])
    assert np.max(np.abs(s.xd)) < 1e-12 and np.max(np.abs(o.omega)) < 1e-12


def test_orientation_is_continuous(spline):
    """Consecutive samples 1 ms apart turn by at most max|omega| dt (plus 1 %): no jump, also
    where the file's quaternions change sign."""
    w, _, orientation = spline
    t = np.linspace(0.0, w.t[-1], 2001)
    o = orientation.sample(t)
    steps = np.array([np.linalg.norm(pin.log3(b @ a.T)) for a, b in zip(o.R[:-1], o.R[1:])])
    bound = np.max(np.linalg.norm(o.omega, axis=1)) * (t[1] - t[0]) * 1.01
    assert np.max(steps) <= bound


def test_symbolic_spline_equals_numeric(spline):
    w, path, orientation = spline
    t = ca.SX.sym("t")
    f = ca.Function("wp", [t], [*path.symbolic(t), *orientation.symbolic(t)])
    for ti in (0.0, 0.2, 1.0, 1.7, w.t[-1]):
        s, o = path.sample(ti), orientation.sample(ti)
        want = (s.x[0], s.xd[0], s.xdd[0], o.R[0], o.omega[0], o.omega_dot[0])
        for got, exp in zip(f(ti), want):
            assert_close(np.asarray(got).reshape(exp.shape), exp, 1e-12, f"t = {ti}")


def test_shipped_file_reproduces():
    out = subprocess.run(
        [sys.executable, "-m", "scripts.generate.make_spatial_waypoints", "--check"],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert out.returncode == 0 and "reproduces" in out.stdout, out.stdout + out.stderr


def _csv(tmp_path, rows, header="t,x,y,z,qx,qy,qz,qw"):
    path = tmp_path / "w.csv"
    path.write_text(header + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
    return path


GOOD = ["0,0.36,0,0.44,1,0,0,0", "0.5,0.36,0.02,0.43,1,0,0,0", "1,0.36,0.04,0.42,1,0,0,0"]


@pytest.mark.parametrize(
    "rows, key, reason",
    [
        ([GOOD[0], GOOD[2], GOOD[1]], "row 3.t", "times must increase"),
        ([GOOD[0], "0.5,0.36,0.02,0.43,1,0,0,0.5", GOOD[2]], "row 2.quaternion",
         "not a unit quaternion"),
        ([GOOD[0], "0.5,nan,0.02,0.43,1,0,0,0", GOOD[2]], "row 2.x", "not a finite number"),
        (GOOD[:2], "<rows>", "at least 3 waypoints"),
    ],
)  # fmt: skip
def test_bad_waypoint_files_are_refused(tmp_path, rows, key, reason):
    with pytest.raises(ConfigError) as info:
        read_waypoints(_csv(tmp_path, rows))
    assert info.value.key == key and reason in info.value.reason
    assert str(info.value).startswith(str(tmp_path / "w.csv") + ": ")


def _problem(tmp_path, task_lines: str) -> str:
    text = (
        "name: bad\nrobot: xarm7\ntask:\n" + task_lines + "cost: kinetic_energy\n"
        "constraints: {joint_position: true}\n"
    )
    path = tmp_path / "problem.yaml"
    path.write_text(text, encoding="utf-8")
    return str(path)


@pytest.mark.parametrize(
    "rows, task_extra, expected",
    [
        ([GOOD[0], GOOD[2], GOOD[1]], "", "row 3.t = 0.5: times must increase"),
        ([GOOD[0], "0.5,0.36,0.02,0.43,1,0,0,0.5", GOOD[2]], "", "not a unit quaternion"),
        ([GOOD[0], "0.5,nan,0.02,0.43,1,0,0,0", GOOD[2]], "", "row 2.x = 'nan'"),
        (GOOD[:2], "", "at least 3 waypoints"),
        ([GOOD[0], "0.5,3.0,0.0,0.4,1,0,0,0", GOOD[2]], "", "row 2 = [3.0, 0.0, 0.4]: out of reach"),
        (GOOD, "  frame: no_such_frame\n", "task.frame = 'no_such_frame': no frame named"),
    ],
)  # fmt: skip
def test_cli_refuses_bad_waypoint_problems(tmp_path, capsys, rows, task_extra, expected):
    """One line ``FILE: KEY = VALUE: reason``, exit status 2, nothing written."""
    _csv(tmp_path, rows)
    problem = _problem(
        tmp_path, "  kind: waypoints\n  space: pose\n  waypoints: w.csv\n" + task_extra
    )
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["validate", problem]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_waypoint_problem_describes_its_file_the_same_from_any_path_to_it():
    """A run config names its problem through ../ (configs/spatial/../../problems/...); a result
    folder rebuilds it from the problem's resolved folder. Both must describe the same task, or
    ikopt export and ikopt simulate refuse the folder (its problem 'differs')."""
    from pathlib import Path

    from ikopt import load_problem

    root = Path(__file__).resolve().parent.parent
    through = load_problem(root / "configs/spatial/../../problems/spatial/xarm7_waypoints.yaml")
    direct = load_problem((root / "problems/spatial/xarm7_waypoints.yaml").resolve())
    assert through.describe()["task"] == direct.describe()["task"]
