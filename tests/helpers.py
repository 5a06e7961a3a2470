"""Shared helpers of the test suite: the repository root, cached robots, tolerance checks."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import scipy.linalg

from ikopt.model import build_chain, load_builtin
from ikopt.model.builtin import planar3r_spec
from ikopt.task import Line, PoseTask, PositionTask, SmoothProfile

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
CONFIGS = ROOT / "configs"

_ROBOTS: dict[str, object] = {}


def get_robot(name: str):
    """A robot by name, built once per test session (its CasADi functions are cached on it).

    ``planar3r_vertical`` is the Table 3-1 arm in a vertical plane (gravity -9.81 m/s^2 along y),
    so that gravity terms of a planar arm are exercised too.
    """
    if name not in _ROBOTS:
        if name == "planar3r_vertical":
            spec = dataclasses.replace(planar3r_spec(), gravity=(0.0, -9.81, 0.0))
            _ROBOTS[name] = build_chain(spec, source="test: planar3r with gravity")
        else:
            _ROBOTS[name] = load_builtin(name)
    return _ROBOTS[name]


def assert_close(actual, expected, tol: float, what: str = "") -> None:
    """Element-wise |actual - expected| <= tol * max(1, |expected|) (relative above 1)."""
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    err = np.abs(actual - expected)
    bound = tol * np.maximum(1.0, np.abs(expected))
    worst = float(np.max(err - bound, initial=-np.inf))
    assert np.all(err <= bound), (
        f"{what}: max error {float(err.max()):.3g} exceeds tolerance {tol:g} (by {worst:.3g})"
    )


def random_states(robot, samples: int, seed: int):
    """Seeded random (q, qd, qdd) of ``samples`` rows: q uniform within finite joint limits,
    else [-pi, pi] [rad]; qd in [-2, 2] [rad/s]; qdd in [-5, 5] [rad/s^2]."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.limits.lower), robot.limits.lower, -np.pi)
    hi = np.where(np.isfinite(robot.limits.upper), robot.limits.upper, np.pi)
    q = rng.uniform(lo, hi, size=(samples, robot.nq))
    qd = rng.uniform(-2.0, 2.0, size=(samples, robot.nv))
    qdd = rng.uniform(-5.0, 5.0, size=(samples, robot.nv))
    return q, qd, qdd


def position_task(robot, trajectory=None):
    """A :class:`~ikopt.task.PositionTask` of ``robot``'s end-effector frame on its default task
    space (``robot.task_space.rows``). Without ``trajectory`` the reference is a placeholder
    0.1 m rest-to-rest line from the origin along x, for evaluations that do not depend on the
    reference (value, Jacobian, drift)."""
    axes = tuple(robot.task_space.rows)
    if trajectory is None:
        direction = np.zeros(len(axes))
        direction[0] = 1.0
        trajectory = Line(np.zeros(len(axes)), direction, SmoothProfile(0.1, 1.0))
    return PositionTask(trajectory, axes=axes)


def node_errors(p, traj) -> tuple[float, float]:
    """Largest position [m] and orientation [rad] errors over the nodes, by Pinocchio alone:
    |p - p_ref| and |log3(R_ref^T R)| (pose), or the angle between the tool axis and its
    reference direction (position_axis)."""
    model = p.robot.model
    data = model.createData()
    fid = p.robot.frame_id(p.task.frame)
    ref = p.task.reference(traj.t).value
    pos, ang = 0.0, 0.0
    for q, x in zip(traj.q, ref):
        pin.framesForwardKinematics(model, data, q)
        M = data.oMf[fid]
        pos = max(pos, float(np.linalg.norm(M.translation - x[:3])))
        if isinstance(p.task, PoseTask):
            R_ref = x[3:12].reshape(3, 3)
            ang = max(ang, float(np.linalg.norm(pin.log3(R_ref.T @ M.rotation))))
        else:
            d = M.rotation @ np.asarray(p.task.axis)
            ang = max(ang, float(np.arctan2(np.linalg.norm(np.cross(x[3:6], d)), x[3:6] @ d)))
    return pos, ang


def null_torque_ratio(robot, task, zero_gravity, traj, nodes) -> np.ndarray:
    """|z^T tau| / (|M qdd| + |n|) at the given nodes, tau = M qdd + n from Pinocchio's RNEA
    (gravity zero) and z the unit null vector of J from scipy (not from ikopt)."""
    model, data = zero_gravity
    out = []
    for k in nodes:
        q, qd, qdd = traj.q[k], traj.qd[k], traj.qdd[k]
        tau = pin.rnea(model, data, q, qd, qdd)
        n = pin.rnea(model, data, q, qd, np.zeros_like(qd))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        z = scipy.linalg.null_space(task.jacobian(robot, q))[:, 0]
        out.append(abs(z @ tau) / (np.linalg.norm(M @ qdd) + np.linalg.norm(n)))
    return np.array(out)
