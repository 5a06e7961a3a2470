"""Pareto study configs."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ikopt import shipped
from ikopt.config import schema
from ikopt.config.execution import read_executor
from ikopt.config.parse import Reader, read_yaml
from ikopt.config.problem import load_named_problem
from ikopt.config.registry import COSTS, make_cost
from ikopt.config.run import check_planner, read_settings
from ikopt.costs import Cost, MotorCost
from ikopt.errors import ConfigError
from ikopt.execution import ExecutorSpec
from ikopt.planners import (
    IbgkpPlanner,
    IbgkpSettings,
)
from ikopt.problem.problem import Problem


@dataclass(frozen=True)
class ParetoConfig:
    """A Pareto study: the problem, two objectives, k, the method, IBGKP settings, output."""

    source: str
    problem: Problem
    objectives: tuple[Cost, Cost]
    points: int
    method: str
    settings: Any
    reference: tuple[float, float] | None
    processes: int
    out_dir: Path
    figures: bool
    seed: int
    executor: ExecutorSpec = field(default_factory=ExecutorSpec)


def load_pareto(
    path: str | Path,
    out_dir: Path | None = None,
    seed: int | None = None,
    points: int | None = None,
    scheduler: str | None = None,
) -> ParetoConfig:
    """Read and check a Pareto study config; ``scheduler`` (a Dask scheduler address)
    overrides its executor."""
    path = shipped.resolve(path)
    reader = Reader(str(path))
    spec = reader.dataclass(schema.ParetoYaml, read_yaml(path), "")
    problem = load_named_problem(spec.problem, path, reader)
    if spec.objectives[0] == spec.objectives[1]:
        reader.fail("objectives", list(spec.objectives), "give two different costs")
    objectives = tuple(
        make_cost(name, reader, f"objectives[{k}]", _smoothing(name, spec.smoothing))
        for k, name in enumerate(spec.objectives)
    )
    needing = [c.name for c in objectives if c.requires_actuators]
    if needing and problem.robot.actuators is None:
        reader.fail("objectives", needing, f"need the actuators of robot {problem.robot.name}")
    if points is not None and points < 2:
        raise ConfigError("command line", "--points", points, "at least 2 levels per direction")
    k = spec.points if points is None else points
    if k < 2:
        reader.fail("points", k, "at least 2 levels per direction")
    raw = dict(spec.planner or {})
    if raw.pop("kind", "ibgkp") != "ibgkp":
        reader.fail("planner.kind", spec.planner.get("kind"), "Pareto studies use ibgkp")
    settings = read_settings(IbgkpSettings, raw, reader, "planner", path.parent)
    check_planner(IbgkpPlanner(settings), problem, reader, "planner")
    if spec.reference_point is not None and not all(np.isfinite(spec.reference_point)):
        reader.fail("reference_point", list(spec.reference_point), "must be finite")
    return ParetoConfig(
        source=str(path),
        problem=problem,
        objectives=objectives,
        points=k,
        method=spec.method.value,
        settings=settings,
        reference=spec.reference_point,
        processes=spec.processes,
        out_dir=Path(out_dir or spec.output.dir or Path("results") / path.stem),
        figures=spec.output.figures,
        seed=spec.seed if seed is None else seed,
        executor=read_executor(spec.executor, spec.processes, reader, scheduler),
    )


def _smoothing(name: str, smoothing):
    """The study's smoothing for a motor cost, None for the others."""
    cls = COSTS.get(name)
    return smoothing if cls is not None and issubclass(cls, MotorCost) else None
