"""A task's reference as a geometric path p(s) of a path parameter s, apart from its time law.

Every reference of the tasks is driven by one time law: lines and circles (and the slerp or yaw
that follows them) by the arc-length profile s(t) [m] of their trajectory, waypoint splines by
their own time. :class:`GeometricPath` separates the two: the same task with the profile
replaced by the identity law s(t) = t over [0, L] (:class:`~ikopt.task.profile.ConstantSpeedProfile`
of speed 1) gives the path as a function of its arc length, numerically and as a CasADi
expression with exact derivatives; :meth:`GeometricPath.fixed_law` is the task's own law
s(t). For waypoint splines the parameter is the spline's time [s] (their fixed law is s = t).

The free-timing transcription (:mod:`ikopt.transcription.timed`) tracks p(s_k) with the s_k
as decision variables.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.errors import TaskError
from ikopt.task.base import Task
from ikopt.task.orientation import SlerpOrientation
from ikopt.task.profile import ConstantSpeedProfile
from ikopt.task.trajectory import Circle, Line
from ikopt.task.waypoints import SplinePath


def _identity_law(traj, length: float):
    """``traj`` with its profile replaced by s(t) = t over [0, ``length``]."""
    return dataclasses.replace(traj, profile=ConstantSpeedProfile(1.0, length))


@dataclass(frozen=True)
class GeometricPath:
    """The path of ``task``: parameter range [0, ``length``] (arc length [m] for lines and
    circles, the spline's time [s] for waypoints; ``unit`` says which)."""

    task: Task
    geometric: Task = dataclasses.field(init=False, repr=False)
    length: float = dataclasses.field(init=False)
    unit: str = dataclasses.field(init=False)
    function: ca.Function = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        task = self.task
        traj = task.trajectory
        if isinstance(traj, SplinePath):
            geometric, length, unit = task, traj.duration, "s"
        elif isinstance(traj, Line | Circle):
            length, unit = float(traj.length), "m"
            changes = {"trajectory": _identity_law(traj, length)}
            orientation = getattr(task, "orientation", None)
            if isinstance(orientation, SlerpOrientation):
                if orientation.profile != traj.profile:
                    raise TaskError(
                        "free timing: the orientation's law differs from the path's: one path "
                        "parameter cannot drive both"
                    )
                changes["orientation"] = _identity_law(orientation, length)
            geometric = dataclasses.replace(task, **changes)
        else:
            raise TaskError(f"free timing: path kind {type(traj).__name__} has no geometric form")
        if not length > 0:
            raise TaskError(f"free timing: the path has length {length}: nothing to time")
        s = ca.SX.sym("s")
        value = geometric.symbolic_reference(s)[0]
        object.__setattr__(self, "geometric", geometric)
        object.__setattr__(self, "length", float(length))
        object.__setattr__(self, "unit", unit)
        object.__setattr__(
            self, "function", ca.Function("path_value", [s], [value], ["s"], ["x"], {"cse": True})
        )

    def values(self, s) -> np.ndarray:
        """Task values p(s) (N, value_size) at path parameters ``s`` (N,)."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        return self.geometric.reference(s).value

    def fixed_law(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The task's own law: s [m or s], ds/dt and d2s/dt2 at times ``t`` [s]."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        traj = self.task.trajectory
        if isinstance(traj, SplinePath):
            t = np.clip(t, 0.0, self.length)
            return t, np.ones_like(t), np.zeros_like(t)
        return traj.profile(t)
