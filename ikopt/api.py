"""Small conveniences of the Python API that sit above the model layer."""

from __future__ import annotations

from pathlib import Path

from ikopt.errors import ModelError
from ikopt.model.robot import Robot, TaskSpace


def load_robot(
    name: str | Path,
    ee_frame: str | None = None,
    task_space: TaskSpace | str = TaskSpace.XYZ,
    locked_joints: tuple[str, ...] = (),
) -> Robot:
    """A robot by name (built-in ``planar3r``, ``planar3r_floating``, the spacecraft
    ``panda_spacecraft`` and ``panda_spacecraft_wheels``; example-robot-data arms
    ``panda``, ``ur5``, ``ur10``, ``z1``) or from a URDF file (``ee_frame`` required; the
    default task space of its tasks is ``task_space``)."""
    from ikopt.model.builtin import load_builtin
    from ikopt.model.urdf import load_urdf

    path = Path(name)
    if path.suffix.lower() == ".urdf":
        if not path.is_file():
            raise ModelError(f"robot = {str(name)!r}: no such URDF file")
        if ee_frame is None:
            raise ModelError(f"robot = {str(name)!r}: a URDF robot needs its ee_frame")
        return load_urdf(path, ee_frame, TaskSpace(task_space), locked=tuple(locked_joints))
    return load_builtin(str(name))
