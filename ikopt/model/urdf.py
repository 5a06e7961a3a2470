"""Robots from URDF files: limits and viscous damping come from the file."""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

from ikopt.errors import ModelError
from ikopt.model.robot import JointLimits, LinkInfo, Robot, TaskSpace

log = logging.getLogger(__name__)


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


#: A continuous joint's position bounds once made revolute [rad]: beyond the 1e9 that reads
#: as unbounded.
UNBOUNDED = 1e12


def _modelled_urdf(path: Path, locked: tuple[str, ...]) -> str | None:
    """The URDF's XML to build the model from when it must differ from the file (None: the
    file as it is), or a :class:`ModelError` for what ikopt does not model:

    * a ``continuous`` joint becomes a ``revolute`` one without position limits: the same
      joint, its angle one unbounded coordinate [rad] (Pinocchio's continuous joint is a
      (cos, sin) pair, nq = 2 for nv = 1, which ikopt's grids and differences do not take);
      its effort and velocity limits are kept;
    * a ``mimic`` joint is refused (ikopt would move it on its own) unless it is locked;
    * a ``floating`` or ``planar`` joint is refused: URDF robots are fixed-base arms.

    A file that is not XML is left to Pinocchio's parser (its message is reported)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return None
    changed = False
    for joint in root.iter("joint"):
        name, kind = joint.get("name", "?"), joint.get("type", "")
        mimic = joint.find("mimic")
        if mimic is not None and name not in locked:
            raise ModelError(
                f"URDF file {path}: joint {name!r} mimics joint {mimic.get('joint')!r}; ikopt "
                "does not model mimic joints (it would move the joint on its own): lock it "
                "(robot.locked_joints) or remove the mimic tag"
            )
        if kind in ("floating", "planar") and name not in locked:
            raise ModelError(
                f"URDF file {path}: joint {name!r} is {kind}; ikopt loads URDF robots as "
                "fixed-base arms (a mobile base is not modelled)"
            )
        if kind == "continuous":
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = ET.SubElement(joint, "limit", {"effort": "0", "velocity": "0"})
            limit.set("lower", f"{-UNBOUNDED:g}")
            limit.set("upper", f"{UNBOUNDED:g}")
            changed = True
    return ET.tostring(root, encoding="unicode") if changed else None


#: A revolute joint's limit beyond this [rad] (two turns either way) is warned of as degrees.
PLAUSIBLE_ANGLE = 4 * np.pi


def _warn_implausible(path: Path, model, lower: np.ndarray, upper: np.ndarray) -> None:
    """One warning line for the first revolute joint whose finite position limit is more than
    two turns: URDF limits are radians, and ±90 there is almost surely degrees."""
    for k in range(1, model.njoints):
        joint = model.joints[k]
        if not joint.shortname().startswith("JointModelR") or joint.nq != 1:
            continue
        lo, hi = float(lower[joint.idx_q]), float(upper[joint.idx_q])
        if any(np.isfinite(x) and abs(x) > PLAUSIBLE_ANGLE for x in (lo, hi)):
            log.warning(
                "URDF file %s: joint %r limits = [%g, %g] rad: more than two turns, in degrees? "
                "(taken as radians)", path, model.names[k], lo, hi,
            )  # fmt: skip
            return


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
    xml = _modelled_urdf(path, locked)
    parser_output: list[str] = []
    try:
        with _captured_stderr(parser_output):
            model = (pin.buildModelFromUrdf(str(path)) if xml is None
                     else pin.buildModelFromXML(xml))  # fmt: skip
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
    _warn_implausible(path, model, lower, upper)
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
