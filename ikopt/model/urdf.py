"""Robots from URDF files: limits and viscous damping come from the file."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

from ikopt.errors import ModelError
from ikopt.model.robot import JointLimits, LinkInfo, Robot, TaskSpace


@contextlib.contextmanager
def _captured_stderr(out: list[str]):
    """Capture what the C++ URDF parser writes to file descriptor 2 (ikopt reports it itself)."""
    with contextlib.suppress(AttributeError, OSError, ValueError):
        sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode(errors="replace"))


def load_urdf(
    path: str | Path,
    ee_frame: str,
    task_space: TaskSpace = TaskSpace.XYZ,
    locked: tuple[str, ...] = (),
    name: str | None = None,
    gravity: tuple[float, float, float] | None = None,
) -> Robot:
    """Load a fixed-base arm from ``path``; ``locked`` joints are frozen at their neutral value.

    Position limits [rad or m], velocity limits [rad/s] and effort limits [N m] are read from the
    URDF (absent ones are unbounded); the URDF's ``damping`` is the viscous friction [N m s/rad].
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"URDF file {path} does not exist")
    parser_output: list[str] = []
    try:
        with _captured_stderr(parser_output):
            model = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as exc:
        lines = "".join(parser_output).splitlines()
        detail = "; ".join(x.strip()[6:].strip() for x in lines if x.strip().startswith("Error:"))
        extra = f" ({detail})" if detail else ""
        raise ModelError(f"URDF file {path} cannot be parsed: {exc}{extra}") from exc
    if locked:
        missing = [j for j in locked if not model.existJointName(j)]
        if missing:
            raise ModelError(f"URDF file {path}: no joint named {missing[0]!r} to lock")
        ids = [model.getJointId(j) for j in locked]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    if gravity is not None:
        model.gravity = pin.Motion(np.array(gravity, dtype=float), np.zeros(3))
    big = 1e9

    def bounded(values: np.ndarray, fill: float) -> np.ndarray:
        values = np.asarray(values, dtype=float).copy()
        values[np.abs(values) >= big] = fill
        return values

    lower = bounded(model.lowerPositionLimit, -np.inf)
    upper = bounded(model.upperPositionLimit, np.inf)
    velocity = bounded(model.velocityLimit, np.inf)
    torque = bounded(model.effortLimit, np.inf)
    velocity[velocity <= 0] = np.inf
    torque[torque <= 0] = np.inf
    limits = JointLimits(lower, upper, velocity, torque, np.full(model.nv, np.inf))
    links = tuple(
        LinkInfo(
            name=model.names[i],
            mass=float(model.inertias[i].mass),
            com=tuple(float(c) for c in model.inertias[i].lever),
            inertia=tuple(tuple(float(v) for v in r) for r in model.inertias[i].inertia),
        )
        for i in range(1, model.njoints)
    )
    return Robot(
        model=model,
        ee_frame=ee_frame,
        task_space=task_space,
        limits=limits,
        friction=np.asarray(model.damping, dtype=float),
        name=name or path.stem,
        source=str(path),
        links=links,
    )
