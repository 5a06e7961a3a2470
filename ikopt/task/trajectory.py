"""End-effector task trajectories: position x [m], velocity xd [m/s], acceleration xdd [m/s^2] at
any time, in 2-D (planar tasks) or 3-D (spatial position tasks)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.task.profile import Profile


@dataclass(frozen=True)
class TaskSample:
    """A trajectory sampled at times ``t`` (N,) [s]: ``x`` [m], ``xd`` [m/s], ``xdd`` [m/s^2],
    each (N, m)."""

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray


class Trajectory(ABC):
    """A path with a timing law. ``start`` is x(0) [m], ``duration`` T [s], ``dim`` is m."""

    start: np.ndarray
    profile: Profile
    closed: bool = False

    @property
    def duration(self) -> float:
        return self.profile.duration

    @property
    def dim(self) -> int:
        return len(self.start)

    @property
    def length(self) -> float:
        """Path length [m]."""
        return self.profile.length

    @abstractmethod
    def sample(self, t) -> TaskSample:
        """Position, velocity and acceleration at times ``t`` [s] (scalar or array)."""

    @abstractmethod
    def symbolic(self, t) -> tuple:
        """x, xd, xdd as CasADi column expressions of a symbolic time ``t`` [s]."""

    def grid(self, intervals: int) -> TaskSample:
        """Sample on the uniform grid of ``intervals`` steps over [0, T] (intervals + 1 nodes)."""
        return self.sample(np.linspace(0.0, self.duration, intervals + 1))

    def describe(self) -> dict:
        return {"kind": type(self).__name__, "start": self.start.tolist(), "length": self.length}


@dataclass(frozen=True)
class Line(Trajectory):
    """Straight segment from ``start`` along the unit vector ``direction`` with the arc-length law
    ``profile`` (the smooth profile for lines, the constant-speed one for the workspace study)."""

    start: np.ndarray
    direction: np.ndarray
    profile: Profile

    def sample(self, t) -> TaskSample:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s, sd, sdd = self.profile(t)
        u = self.direction
        return TaskSample(
            t=t,
            x=self.start + s[:, None] * u,
            xd=sd[:, None] * u,
            xdd=sdd[:, None] * u,
        )

    def symbolic(self, t):
        s, sd, sdd = self.profile.symbolic(t)
        u = ca.DM(self.direction)
        return ca.DM(self.start) + s * u, sd * u, sdd * u

    @property
    def end(self) -> np.ndarray:
        return self.start + self.length * self.direction

    def describe(self) -> dict:
        return {
            **super().describe(),
            "direction": self.direction.tolist(),
            "end": self.end.tolist(),
        }


@dataclass(frozen=True)
class Circle(Trajectory):
    """Closed circle through ``start`` with centre ``centre``, run counter-clockwise about
    ``normal`` (the plane's normal; (0, 0, 1) for planar tasks); ``profile`` gives the arc length,
    its length is pi * diameter."""

    start: np.ndarray
    centre: np.ndarray
    profile: Profile
    normal: np.ndarray = None  # type: ignore[assignment]
    closed: bool = True

    @property
    def radius(self) -> float:
        return float(np.linalg.norm(self.start - self.centre))

    def _basis(self) -> tuple[np.ndarray, np.ndarray]:
        u = (self.start - self.centre) / self.radius
        if self.dim == 2:
            return u, np.array([-u[1], u[0]])
        n = np.asarray(self.normal if self.normal is not None else (0.0, 0.0, 1.0), dtype=float)
        return u, np.cross(n / np.linalg.norm(n), u)

    def sample(self, t) -> TaskSample:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s, sd, sdd = self.profile(t)
        r = self.radius
        th, thd, thdd = s / r, sd / r, sdd / r
        u, v = self._basis()
        c, sn = np.cos(th)[:, None], np.sin(th)[:, None]
        radial = c * u + sn * v
        tangent = -sn * u + c * v
        return TaskSample(
            t=t,
            x=self.centre + r * radial,
            xd=r * thd[:, None] * tangent,
            xdd=r * thdd[:, None] * tangent - r * (thd**2)[:, None] * radial,
        )

    def symbolic(self, t):
        s, sd, sdd = self.profile.symbolic(t)
        r = self.radius
        th, thd, thdd = s / r, sd / r, sdd / r
        u, v = (ca.DM(b) for b in self._basis())
        radial = ca.cos(th) * u + ca.sin(th) * v
        tangent = -ca.sin(th) * u + ca.cos(th) * v
        x = ca.DM(self.centre) + r * radial
        return x, r * thd * tangent, r * thdd * tangent - r * thd**2 * radial

    def describe(self) -> dict:
        return {**super().describe(), "centre": self.centre.tolist(), "diameter": 2 * self.radius}
