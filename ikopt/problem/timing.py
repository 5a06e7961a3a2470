"""How a problem's reference is timed along its path.

* :class:`FixedTiming` (the default): the task's own time law (the smooth rest-to-rest profile
  of lines and circles, the waypoint times of a spline): the reference at t_k is given.
* :class:`FreeTiming`: the duration T stays the task's, but the path parameter s_k at every node
  is a decision variable (:class:`~ikopt.task.path.GeometricPath`, the transcription in
  :mod:`ikopt.transcription.timed`): s_0 at the path's start, s_N at its end, monotone
  (s_k >= s_{k-1}), optionally at rest at both ends and within a path speed and acceleration;
  the planner then minimises the cost over the redundancy and the timing together.

Path speed and acceleration are the backward differences of s on the node grid (the joints'
scheme, :mod:`ikopt.transcription.differences`): rate r_k = (s_k - s_{k-1}) / dt for k >= 1, r_0
= 0 for a start at rest (the problem's qd(0) = 0), acceleration (r_k - r_{k-1}) / dt. Rest at
the end is r_N = 0 (s_{N-1} = s_N): the last node's joint velocity is then self-motion only.
Units: the path parameter's ([m] of arc length for lines and circles, [s] for waypoint splines).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ikopt.errors import ProblemError


def path_rates(s, dt: float, cyclic: bool = False, rest_start: bool = True):
    """Path speed r (nodes,) [m/s] of path parameters s (nodes,) on a grid of step ``dt`` [s]
    (numpy or a CasADi column): backward differences, r_0 = 0 at a start at rest, r_N for a
    cyclic problem (the step across the seam), r_1 otherwise."""
    r = (s[1:] - s[:-1]) / dt
    if cyclic:
        first = r[-1]
    elif rest_start:
        first = 0 * s[0]
    else:
        first = r[0]
    if isinstance(s, np.ndarray):
        return np.concatenate([[first], r])
    import casadi as ca

    return ca.vertcat(first, r)


class Timing:
    """Base of the timing kinds; ``kind`` names it in YAML and reports."""

    kind: str = ""

    @property
    def free(self) -> bool:
        return False

    def describe(self) -> dict:
        return {"kind": self.kind}


@dataclass(frozen=True)
class FixedTiming(Timing):
    """The task's own time law (every problem's default)."""

    kind: str = "fixed"


@dataclass(frozen=True)
class FreeTiming(Timing):
    """The path parameter free at every node, the duration fixed (module docstring).

    Args:
        rest: path speed zero at both ends (r_N = 0; r_0 = 0 is the start's own); None: at rest
            unless the problem is cyclic (a closed path run again has no ends).
        max_speed: bound on the path speed r_k [m/s] (arc length; [-] for waypoint splines,
            whose parameter is time), None for none.
        max_acceleration: bound on |(r_k - r_{k-1}) / dt| [m/s^2], None for none.
    """

    rest: bool | None = None
    max_speed: float | None = None
    max_acceleration: float | None = None
    kind: str = "free"

    def __post_init__(self) -> None:
        if self.rest is not None and not isinstance(self.rest, bool):
            raise ProblemError("FreeTiming", "rest", self.rest, "expected true, false or None")
        for key in ("max_speed", "max_acceleration"):
            v = getattr(self, key)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v <= 0:  # fmt: skip
                raise ProblemError("FreeTiming", key, v, "must be a positive number or None")
            object.__setattr__(self, key, float(v))

    @property
    def free(self) -> bool:
        return True

    def at_rest(self, cyclic: bool) -> bool:
        """Whether the path speed is zero at both ends on a problem that is (not) cyclic."""
        return (not cyclic) if self.rest is None else self.rest

    def describe(self) -> dict:
        return {"kind": self.kind, "rest": self.rest, "max_speed": self.max_speed,
                "max_acceleration": self.max_acceleration}  # fmt: skip
