"""Arc-length profiles s(t) [m] of a path, with their first and second time derivatives."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ikopt.errors import TaskError

#: The shortest profile [s]: below it T^2 underflows (5e-324 s gave a division by zero).
MIN_DURATION = 1e-6


def _check(name: str, duration: float, size_name: str, size: float) -> None:
    """A profile's duration [s] finite and at least :data:`MIN_DURATION`, its size finite."""
    if not (np.isfinite(duration) and duration >= MIN_DURATION):
        raise TaskError(f"{name}: duration = {duration!r}: must be a finite time of at least "
                        f"{MIN_DURATION:g} s")  # fmt: skip
    if not np.isfinite(size):
        raise TaskError(f"{name}: {size_name} = {size!r}: must be finite")


class Profile(ABC):
    """Arc length along a path as a function of time; ``length`` [m], ``duration`` [s]."""

    length: float
    duration: float

    @abstractmethod
    def __call__(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length s [m], speed ds/dt [m/s] and acceleration d2s/dt2 [m/s^2] at times t [s]."""

    @abstractmethod
    def symbolic(self, t):
        """The same three as CasADi expressions of a symbolic time ``t`` (within [0, T])."""


@dataclass(frozen=True)
class SmoothProfile(Profile):
    """The thesis's smooth rest-to-rest profile, eq. 3-34 as corrected in ERRATA.md.

    With beta = 2 pi / T and K = 4 L / T^2, h(u) = K (u^2/2 + cos(2 beta u)/(2 beta)^2
    - 1/(2 beta)^2); s = h(t) for t <= T/2 and s = L - h(T - t) after. The speed peaks at 2L/T
    at T/2; speed and acceleration are continuous and zero at both ends.
    """

    length: float
    duration: float

    def __post_init__(self) -> None:
        _check("SmoothProfile", self.duration, "length", self.length)

    def __call__(self, t):
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        return self._formula(t, np, np.where)

    def symbolic(self, t):
        return self._formula(t, ca, ca.if_else)

    def _formula(self, t, m, where):
        """s [m], ds/dt [m/s], d2s/dt2 [m/s^2] at t [s], written once for numpy (``m = np``,
        ``where = np.where``) and CasADi (``m = ca``, ``where = ca.if_else``)."""
        T, L = self.duration, self.length
        b2 = 2.0 * (2.0 * np.pi / T)
        K = 4.0 * L / T**2
        first = t <= T / 2
        u = where(first, t, T - t)
        h = K * (u**2 / 2 + m.cos(b2 * u) / b2**2 - 1 / b2**2)
        hd = K * (u - m.sin(b2 * u) / b2)
        hdd = K * (1 - m.cos(b2 * u))
        return where(first, h, L - h), hd, where(first, hdd, -hdd)


@dataclass(frozen=True)
class ConstantSpeedProfile(Profile):
    """Constant speed ds/dt = K (eq. 3-35): s = K t, used by the workspace study."""

    speed: float
    duration: float

    def __post_init__(self) -> None:
        _check("ConstantSpeedProfile", self.duration, "speed", self.speed)

    @property
    def length(self) -> float:
        return self.speed * self.duration

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        s = self.speed * np.clip(t, 0.0, self.duration)
        inside = (t >= 0.0) & (t <= self.duration)
        return s, np.where(inside, self.speed, 0.0), np.zeros_like(t)

    def symbolic(self, t):
        return self.speed * t, self.speed + 0 * t, 0 * t
