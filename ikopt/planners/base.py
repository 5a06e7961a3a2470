"""The :class:`Planner` interface and the :class:`Result` every planner returns."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

from ikopt.errors import IkoptError
from ikopt.evaluation import Evaluation, JointTrajectory
from ikopt.problem.problem import InitialKind, Problem


class Status(Enum):
    """Outcome of a planner run. A failure is a result, never an exception."""

    SUCCESS = "success"
    INFEASIBLE = "infeasible"  # best point found violates constraints
    MAX_ITERATIONS = "max_iterations"
    SINGULAR = "singular"  # a local method hit a singularity rule (thesis §6.3.3)
    # the nodes may track the task, but the motion between them does not: a joint steps more
    # than its velocity bound allows, or the spline through the nodes leaves the task
    # (ikopt.evaluation.Continuity); never a success
    DISCONTINUOUS = "discontinuous"
    FAILED = "failed"


@dataclass
class Result:
    """A planner's answer: the best trajectory, its evaluation, and how the solver went.

    timings [s] per phase; ``details`` holds planner-specific, JSON-serialisable findings
    (for example every distinct optimum of a multi-start); ``optima`` holds the trajectories of
    every reported optimum, best first (written to ``optima.npz``).
    """

    planner: str
    status: Status
    trajectory: JointTrajectory
    evaluation: Evaluation
    iterations: int | None = None
    message: str = ""
    timings: dict[str, float] = field(default_factory=dict)
    details: dict[str, Any] = field(default_factory=dict)
    optima: list[JointTrajectory] = field(default_factory=list)

    problem: Problem | None = field(default=None, repr=False, compare=False)

    @property
    def success(self) -> bool:
        return self.status is Status.SUCCESS

    @property
    def solutions(self) -> list[Solution]:
        """Every reported optimum, best first, typed: its trajectory and, where the planner
        reports them (IBGKP), objective, solver status, iterations and constraint violation."""
        records = self.details.get("optima") or []
        trajectories = self.optima or [self.trajectory]
        out = []
        for k, traj in enumerate(trajectories):
            rec = records[k] if k < len(records) else {}
            out.append(
                Solution(
                    trajectory=traj,
                    objective=float(rec.get("objective", self.evaluation.objective))
                    if k < len(records) or k == 0 else float("nan"),
                    status=str(rec.get("status", self.status.value)),
                    iterations=rec.get("iterations"),
                    violation=rec.get("max_constraint_violation"),
                )
            )  # fmt: skip
        return out

    def save(self, folder, overwrite: bool = False) -> Path:
        """Write the result folder (``result.json``, ``trajectory.{npz,csv}``, ``optima.npz``)
        atomically into ``folder``; returns its path. (``ikopt run`` and
        :func:`ikopt.report.writer.write_result` add the figures.) ``folder`` must be new,
        empty or an older run result; ``overwrite`` replaces another folder (the rules of
        :mod:`ikopt.files`)."""
        from ikopt.planners.storage import write_result_folder

        if self.problem is None:
            raise IkoptError(
                "Result.save: this result carries no problem (make it with Planner.solve)"
            )
        return write_result_folder(
            Path(folder), self, self.problem, {"api": True}, overwrite=overwrite
        )


@dataclass(frozen=True)
class Solution:
    """One optimum of a result: its joint trajectory, objective (the problem's units), the solver
    status, iterations and largest constraint violation (None where the planner has none)."""

    trajectory: JointTrajectory
    objective: float
    status: str
    iterations: int | None = None
    violation: float | None = None


class Planner(ABC):
    """Solves a :class:`~ikopt.problem.Problem`. ``settings`` is the planner's frozen settings
    dataclass (``settings_class``, whose defaults are used when it is None).

    :meth:`solve` first calls :meth:`check`, which raises the one-line
    :class:`~ikopt.errors.ProblemError` for a problem the planner cannot take (the YAML loader
    calls it too, so both paths give the same message); then :meth:`plan` does the work.
    """

    kind: str = ""
    settings_class: type = type(None)
    #: Whether the planner's work is a set of tasks an :class:`~ikopt.execution.Executor` can
    #: run (then its constructor takes ``executor=``; IBGKP's multi-start).
    distributed: bool = False

    def __init__(self, settings: Any = None, seed: int = 0) -> None:
        self.settings = self.settings_class() if settings is None else settings
        if not isinstance(self.settings, self.settings_class):
            raise IkoptError(
                f"planner {self.kind}: settings = {type(self.settings).__name__}: expected "
                f"{self.settings_class.__name__}"
            )
        self.seed = seed

    #: Whether the planner optimises a problem's free timing (:mod:`ikopt.problem.timing`).
    free_timing: bool = False
    #: Whether the planner takes a floating base (the free-floating kinematics).
    floating_base: bool = False

    def check(self, problem: Problem) -> None:  # noqa: B027 - optional hook
        """Raise :class:`~ikopt.errors.ProblemError` if the planner cannot solve ``problem``."""

    def check_problem(self, problem: Problem) -> None:
        """:meth:`check`, after refusing a free timing the planner would not optimise."""
        if problem.timing.free and not self.free_timing:
            problem.fail("timing.kind", "free", f"planner {self.kind} follows the task's own "
                         "time law; free timing is planned by ibgkp and nlp")  # fmt: skip
        frozen = problem.timing.free and problem.timing.redundancy == "frozen"
        if frozen and problem.initial.kind is InitialKind.CYCLIC:
            problem.fail("timing.redundancy", "frozen", "a closed path has no frozen minimum "
                         "time (no ends to start and stop at): use redundancy: free")  # fmt: skip
        if problem.robot.floating_base and not self.floating_base:
            problem.fail("robot", problem.robot.name, f"robot {problem.robot.name} has a floating "
                         f"base; planner {self.kind} needs a fixed one (the local planner and "
                         "the planner kind ibgkp, FloatingIbgkpPlanner, take a floating base)")  # fmt: skip
        self.check(problem)

    def solve(self, problem: Problem, progress=None) -> Result:
        """Check ``problem`` (:meth:`check_problem`), then plan for it; ``progress``, if given,
        is called as ``progress(done, total)``."""
        self.check_problem(problem)
        result = self.plan(problem, progress)
        result.problem = problem
        return result

    @abstractmethod
    def plan(self, problem: Problem, progress=None) -> Result:
        """Plan for a checked ``problem``."""

    def one_step_result(self, progress, status: Status, trajectory: JointTrajectory,
                        evaluation: Evaluation, message: str, timings: dict[str, float],
                        details: dict[str, Any], iterations: int | None = None) -> Result:
        """The :class:`Result` of a plan made in one step (one solve, or one evaluation), by
        this planner; ``progress`` (if given) is told the one step is done: ``progress(1, 1)``.
        ``timings`` [s] per phase."""
        if progress is not None:
            progress(1, 1)
        return Result(planner=self.kind, status=status, trajectory=trajectory,
                      evaluation=evaluation, iterations=iterations, message=message,
                      timings=timings, details=details)  # fmt: skip
