"""How a problem's reference is timed along its path.

* :class:`FixedTiming` (the default): the task's own time law (the smooth rest-to-rest profile
  of lines and circles, the waypoint times of a spline): the reference at t_k is given.
* :class:`FreeTiming`: the path parameter s_k at every node is a decision variable (:class:`~ikopt.task.path.GeometricPath`, the transcription in
  :mod:`ikopt.transcription.timed`): s_0 at the path's start, s_N at its end, monotone
  (s_k >= s_{k-1}), optionally at rest at both ends and within a path speed and acceleration;
  the planner then minimises the cost over the redundancy and the timing together.

Three duration modes (:class:`FreeTiming` ``duration``, ``max_duration``, ``objective``):

* duration fixed (the default): T is the task's; the objective is the cost;
* duration bounded: ``duration="free"``, ``max_duration=T_max``: T a variable within (0, T_max],
  the objective the cost;
* duration free: ``duration="free"`` and ``objective="time"`` (minimum time, T alone) or
  ``"cost_plus_time"`` (cost + w T, ``time_weight`` w in the cost's unit per second).

With the duration free the node times scale with T: t_k = k T / N on the problem's N intervals
(the task's duration only sets the first guess), so every difference, the path speed and every
limit are evaluated at the optimised step T / N. An optional joint-jerk bound ``max_jerk``
[rad/s^3] applies in every mode.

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
from ikopt.task.profile import MIN_DURATION

#: The longest bound on a free duration [s] (a task's own rule: a day).
MAX_DURATION = 86_400.0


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


#: FreeTiming's objectives: the problem's cost, the duration T [s], or cost + time_weight T.
OBJECTIVES = ("cost", "time", "cost_plus_time")
#: FreeTiming's duration modes: the task's own (fixed) or a decision variable (free).
DURATIONS = ("fixed", "free")
#: FreeTiming's redundancy: optimised with the timing, or the plan's joint path frozen.
REDUNDANCIES = ("free", "frozen")


class Timing:
    """Base of the timing kinds; ``kind`` names it in YAML and reports."""

    kind: str = ""

    @property
    def free(self) -> bool:
        return False

    @property
    def free_duration(self) -> bool:
        """Whether the duration T is a decision variable."""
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
        duration: "fixed" (T the task's duration) or "free" (T a decision variable, the node
            times t_k = k T / N; the task's duration is the first guess).
        max_duration: T <= max_duration [s] (only with duration "free"; with the objective
            "cost" it is required: the duration bounded mode).
        objective: "cost" (the problem's objective), "time" (T [s]: minimum time) or
            "cost_plus_time" (cost + time_weight T); the last two need duration "free".
        time_weight: w of "cost_plus_time", in the cost's unit per second (e.g. [J] for a
            kinetic-energy integral in [J s]).
        max_jerk: bound on every joint's jerk [rad/s^3] (the third difference of the positions,
            :mod:`ikopt.transcription.timed`), None for none.
        redundancy: "free" (the joints optimised with the timing) or "frozen" (only with the
            objective "time": the plan's fixed-law joint path kept, only its timing free:
            :mod:`ikopt.transcription.frozen`, TOPP-RA's problem).
    """

    rest: bool | None = None
    max_speed: float | None = None
    max_acceleration: float | None = None
    duration: str = "fixed"
    max_duration: float | None = None
    objective: str = "cost"
    time_weight: float | None = None
    max_jerk: float | None = None
    redundancy: str = "free"
    kind: str = "free"

    def __post_init__(self) -> None:
        if self.rest is not None and not isinstance(self.rest, bool):
            raise ProblemError("FreeTiming", "rest", self.rest, "expected true, false or None")
        if self.duration not in DURATIONS:
            raise ProblemError("FreeTiming", "duration", self.duration,
                               f"expected one of {', '.join(DURATIONS)}")  # fmt: skip
        if self.objective not in OBJECTIVES:
            raise ProblemError("FreeTiming", "objective", self.objective,
                               f"expected one of {', '.join(OBJECTIVES)}")  # fmt: skip
        for key in ("max_speed", "max_acceleration", "max_duration", "time_weight", "max_jerk"):
            v = getattr(self, key)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v <= 0:  # fmt: skip
                raise ProblemError("FreeTiming", key, v, "must be a positive number or None")
            object.__setattr__(self, key, float(v))
        if self.max_duration is not None and not MIN_DURATION <= self.max_duration <= MAX_DURATION:
            raise ProblemError("FreeTiming", "max_duration", self.max_duration,
                               f"must be at least {MIN_DURATION:g} s and at most "
                               f"{MAX_DURATION:g} s")  # fmt: skip
        fixed = self.duration == "fixed"
        if fixed and self.max_duration is not None:
            raise ProblemError("FreeTiming", "max_duration", self.max_duration,
                               "only with duration: free")  # fmt: skip
        if fixed and self.objective != "cost":
            raise ProblemError("FreeTiming", "objective", self.objective,
                               "needs duration: free (with the duration fixed, T is no "
                               "objective)")  # fmt: skip
        if not fixed and self.objective == "cost" and self.max_duration is None:
            raise ProblemError("FreeTiming", "max_duration", None,
                               "duration: free with objective: cost needs max_duration (the "
                               "bounded mode; a cost alone may always gain from a slower "
                               "motion), or objective: time or cost_plus_time")  # fmt: skip
        if self.redundancy not in REDUNDANCIES:
            raise ProblemError("FreeTiming", "redundancy", self.redundancy,
                               f"expected one of {', '.join(REDUNDANCIES)}")  # fmt: skip
        if self.redundancy == "frozen" and self.objective != "time":
            raise ProblemError("FreeTiming", "redundancy", self.redundancy,
                               "frozen only with objective: time (minimum time along the "
                               "plan's joint path)")  # fmt: skip
        if self.objective == "cost_plus_time" and self.time_weight is None:
            raise ProblemError("FreeTiming", "time_weight", None, "objective: cost_plus_time "
                               "needs the weight w of cost + w T [cost unit/s]")  # fmt: skip
        if self.objective != "cost_plus_time" and self.time_weight is not None:
            raise ProblemError("FreeTiming", "time_weight", self.time_weight,
                               "only with objective: cost_plus_time")  # fmt: skip

    @property
    def free(self) -> bool:
        return True

    @property
    def free_duration(self) -> bool:
        return self.duration == "free"

    @property
    def mode(self) -> str:
        """The duration mode: fixed, bounded (free duration, the cost within max_duration) or
        free."""
        if self.duration == "fixed":
            return "fixed"
        return "bounded" if self.objective == "cost" else "free"

    def at_rest(self, cyclic: bool) -> bool:
        """Whether the path speed is zero at both ends on a problem that is (not) cyclic."""
        return (not cyclic) if self.rest is None else self.rest

    def describe(self) -> dict:
        out = {"kind": self.kind, "rest": self.rest, "max_speed": self.max_speed,
               "max_acceleration": self.max_acceleration}  # fmt: skip
        # the new keys only when not at their defaults: earlier result folders' descriptions
        # of a free timing stay what they recorded
        for key, default in (("duration", "fixed"), ("max_duration", None), ("objective", "cost"),
                             ("time_weight", None), ("max_jerk", None),
                             ("redundancy", "free")):  # fmt: skip
            if getattr(self, key) != default:
                out[key] = getattr(self, key)
        return out
