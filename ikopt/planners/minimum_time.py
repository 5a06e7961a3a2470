"""Minimum time along a plan's path: with its joint path frozen (only the timing free, TOPP-RA's
problem) or with the redundancy free as well, under the problem's joint velocity, torque, power
and motor limits.

:func:`minimum_time` takes a problem and a start motion (a plan's trajectory: its nodes and, for
a free-timing plan, their path parameters; else the task's own law gives them). Frozen: the
joint path q(sigma) is the cubic spline through the start's nodes at their path parameters
(:class:`~ikopt.transcription.frozen.JointPath`), and T is minimised over the timing along it
(:class:`~ikopt.transcription.frozen.FrozenTimeTranscription`). Free: the frozen optimum is the
warm start of the free-timing transcription with the duration free and the objective T
(:class:`~ikopt.transcription.timed.TimedTranscription`), every node on the task's path and the
joints free in its redundancy. Both on the same grid and the same differences, so the free
minimum is at most the frozen one up to how far the spline strays from the path between the
start's nodes. In a problem file: ``timing: {kind: free, duration: free, objective: time,
redundancy: frozen | free}``, planned by ``ibgkp`` (its final optima are the start).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ikopt.errors import ProblemError
from ikopt.evaluation import Evaluation, JointTrajectory, evaluate
from ikopt.problem.problem import InitialKind, Problem
from ikopt.problem.timing import FreeTiming
from ikopt.task.path import GeometricPath
from ikopt.transcription.frozen import FrozenOutcome, FrozenTimeTranscription, JointPath
from ikopt.transcription.nlp import IpoptOptions, SolveOutcome
from ikopt.transcription.timed import TimedTranscription

#: The redundancy modes of :func:`minimum_time`.
REDUNDANCY = ("frozen", "free")


@dataclass(frozen=True)
class MinimumTime:
    """A minimum-time solve: ``duration`` T [s]; ``redundancy`` "frozen" or "free"; the
    ``trajectory`` on its own node times (with the path parameter of every node) and its
    ``evaluation`` (the limits checked on the optimised timing); Ipopt's ``status``,
    ``iterations``, largest constraint ``violation``; ``frozen_duration`` [s] of the frozen
    optimum (for "free": its warm start; None on a cyclic problem, which has no frozen
    minimum: its free one starts from the start motion); ``time`` [s] of the solves."""

    duration: float
    redundancy: str
    trajectory: JointTrajectory
    evaluation: Evaluation
    status: str
    iterations: int
    violation: float
    frozen_duration: float | None
    time: float

    @property
    def converged(self) -> bool:
        return self.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def start_path(problem: Problem, start: JointTrajectory) -> JointPath:
    """The joint path of a start motion: its nodes at their path parameters (its own, else the
    task's law at its times)."""
    sigma = start.path_parameter
    if sigma is None:
        sigma = GeometricPath(problem.task).fixed_law(start.t)[0]
    return JointPath.through(sigma, start.q)


def frozen_solve(
    problem: Problem,
    start: JointTrajectory,
    intervals: int,
    timing: FreeTiming,
    options: IpoptOptions | None = None,
) -> FrozenOutcome:
    """The frozen-path minimum time of ``start``'s joint path on ``intervals`` steps, at rest
    at the end and within the jerk and path bounds as ``timing`` says, from the task's
    duration."""
    path = start_path(problem, start)
    rest = timing.at_rest(False)
    frozen = FrozenTimeTranscription(problem, path, intervals, rest, timing.max_jerk, options,
                                     timing.max_speed, timing.max_acceleration)  # fmt: skip
    return frozen.solve(problem.task.duration)


def as_outcome(problem: Problem, frozen: FrozenOutcome) -> SolveOutcome:
    """A frozen solve as a transcription's outcome: objective T [s]; the tracking error the
    largest of the task's tracking norm at the nodes against p(sigma_k) (the spline's distance
    from the path between the start's nodes)."""
    task = problem.task
    ref = GeometricPath(task).values(frozen.sigma)
    err = np.array([task.error(problem.robot, q, r) for q, r in zip(frozen.Q, ref, strict=True)])
    return SolveOutcome(Q=frozen.Q, objective=frozen.duration, status=frozen.status,
                        iterations=frozen.iterations, violation=frozen.violation,
                        tracking_error=float(np.max(task.tracking_norm(err))), time=frozen.time,
                        timing=frozen.sigma, duration=frozen.duration)  # fmt: skip


def minimum_time(
    problem: Problem,
    start: JointTrajectory,
    redundancy: str = "free",
    intervals: int | None = None,
    max_jerk: float | None = None,
    rest: bool | None = None,
    options: IpoptOptions | None = None,
) -> MinimumTime:
    """The minimum time T [s] of ``problem``'s path (module docstring), from the start motion
    ``start`` (a plan's :attr:`~ikopt.planners.Result.trajectory`), ``redundancy`` "frozen" or
    "free", on ``intervals`` uniform steps (None: the start's), at rest at the end (``rest``
    None: unless cyclic), within ``max_jerk`` [rad/s^3] if given."""
    if redundancy not in REDUNDANCY:
        raise ProblemError("minimum_time", "redundancy", redundancy,
                           f"expected one of {', '.join(REDUNDANCY)}")  # fmt: skip
    if not isinstance(start, JointTrajectory):
        raise ProblemError("minimum_time", "start", type(start).__name__,
                           "expected a JointTrajectory (a plan's result.trajectory)")  # fmt: skip
    n = len(start.t) - 1 if intervals is None else intervals
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
        raise ProblemError("minimum_time", "intervals", intervals, "expected an integer >= 3")
    timing = FreeTiming(rest=rest, duration="free", objective="time", max_jerk=max_jerk,
                        redundancy=redundancy)  # fmt: skip
    n, cyclic = int(n), problem.initial.kind is InitialKind.CYCLIC
    if cyclic and redundancy == "frozen":
        problem.fail("initial.kind", "cyclic", "minimum time along a frozen joint path needs a "
                     "path with two ends (redundancy: free times a closed one)")  # fmt: skip
    if cyclic:  # no frozen warm start: the start itself, on the grid at the task's law
        from ikopt.transcription.spline import interpolate

        frozen, elapsed, iterations = None, 0.0, 0
        timed = TimedTranscription(problem, n, options=options, timing=timing)
        Q0 = interpolate(np.asarray(start.q, dtype=float), np.asarray(start.t), timed.t, True)
        outcome = timed.solve(Q0)
    else:
        frozen = frozen_solve(problem, start, n, timing, options)
        outcome, elapsed, iterations = as_outcome(problem, frozen), frozen.time, frozen.iterations
        if redundancy == "free":
            timed = TimedTranscription(problem, n, options=options, timing=timing)
            outcome = timed.solve(frozen.Q, timing=frozen.sigma, duration=frozen.duration)
    if redundancy == "free":
        elapsed += outcome.time
        iterations += outcome.iterations
    t = np.linspace(0.0, outcome.duration, n + 1)
    traj = JointTrajectory.from_positions(t, outcome.Q, problem.initial.zero_velocity, cyclic)
    traj = dataclasses.replace(traj, path_parameter=outcome.timing)
    return MinimumTime(
        duration=float(outcome.duration),
        redundancy=redundancy,
        trajectory=traj,
        evaluation=evaluate(dataclasses.replace(problem, timing=timing), traj),
        status=outcome.status,
        iterations=iterations,
        violation=outcome.violation,
        frozen_duration=None if frozen is None else frozen.duration,
        time=elapsed,
    )
