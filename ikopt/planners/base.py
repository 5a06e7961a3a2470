"""The :class:`Planner` interface and the :class:`Result` every planner returns."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from ikopt.evaluation import Evaluation, JointTrajectory
from ikopt.problem.problem import Problem


class Status(Enum):
    """Outcome of a planner run. A failure is a result, never an exception."""

    SUCCESS = "success"
    INFEASIBLE = "infeasible"  # best point found violates constraints
    MAX_ITERATIONS = "max_iterations"
    SINGULAR = "singular"  # a local method hit a singularity rule (thesis §6.3.3)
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

    @property
    def success(self) -> bool:
        return self.status is Status.SUCCESS


class Planner(ABC):
    """Solves a :class:`~ikopt.problem.Problem`. ``settings`` is the planner's frozen dataclass."""

    kind: str = ""

    def __init__(self, settings: Any, seed: int = 0) -> None:
        self.settings = settings
        self.seed = seed

    @abstractmethod
    def solve(self, problem: Problem, progress=None) -> Result:
        """Plan for ``problem``; ``progress``, if given, is called as ``progress(done, total)``."""
