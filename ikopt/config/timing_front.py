"""Energy against cycle-time front configs (:mod:`ikopt.studies.timing_front`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ikopt import shipped
from ikopt.config.execution import read_executor
from ikopt.config.pareto import _smoothing
from ikopt.config.parse import Reader, field, non_negative, positive, read_yaml
from ikopt.config.problem import load_named_problem
from ikopt.config.registry import make_cost
from ikopt.config.run import check_planner, read_settings
from ikopt.config.schema import ExecutorYaml, OutputYaml, Smoothing
from ikopt.execution import ExecutorSpec
from ikopt.planners import IbgkpPlanner, IbgkpSettings
from ikopt.problem.timing import FreeTiming
from ikopt.studies.timing_front import FrontContext, with_duration


@dataclass(frozen=True)
class DurationsYaml:
    points: int = field(10, check=lambda v: v >= 2, reason="at least 2 durations",
                        doc="durations from T_min to max_factor T_min")  # fmt: skip
    max_factor: float = field(3.0, check=lambda v: v > 1, reason="must be above 1",
                              doc="the longest duration over T_min [-]")  # fmt: skip
    minimum: float | None = field(None, unit="[s]", check=positive, reason="must be positive",
                                  doc="T_min given (absent: the search)")  # fmt: skip
    search: tuple[float, float] | None = field(
        None, unit="[s]", doc="[low, high]: T_min bisected between them (high feasible)"
    )
    bisections: int = field(5, check=positive, reason="must be positive",
                            doc="bisection steps of the search")  # fmt: skip
    minimum_time_from: float | None = field(
        None, unit="[s]", check=positive, reason="must be positive",
        doc="T_min the minimum time (redundancy free) from IBGKP's plan at this duration",
    )


@dataclass(frozen=True)
class FreeTimingYaml:
    rest: bool | None = field(None, doc="path speed zero at both ends (default: unless cyclic)")
    max_speed: float | None = field(None, unit="[m/s]", check=positive, reason="must be positive")
    max_acceleration: float | None = field(None, unit="[m/s^2]", check=positive,
                                           reason="must be positive")  # fmt: skip


@dataclass(frozen=True)
class TimingFrontYaml:
    problem: Path = field(doc="problem YAML, relative to this file (its cost and duration are "
                          "replaced; a line or circle)")  # fmt: skip
    costs: tuple[str, ...] = field(doc="the objectives, each traced with both timings")
    durations: DurationsYaml = field(DurationsYaml())
    free_timing: FreeTimingYaml = field(FreeTimingYaml(), doc="the free timing's options")
    smoothing: Smoothing | None = field(None, doc="widths of the motor costs' smoothings")
    planner: dict[str, Any] | None = field(None, doc="IBGKP settings of every plan")
    seed_intervals: int = field(40, check=positive, reason="must be positive",
                                doc="grid of the unoptimised (seed) motion")  # fmt: skip
    processes: int = field(1, check=non_negative, reason="cannot be negative",
                           doc="plans in parallel (0 = all cores)")  # fmt: skip
    executor: ExecutorYaml = field(ExecutorYaml(), doc="where the plans run")
    output: OutputYaml = field(OutputYaml())
    seed: int = field(0)
    description: str = field("")


@dataclass(frozen=True)
class TimingFrontConfig:
    """A front study: the context of every plan, the grid's options, output."""

    source: str
    context: FrontContext
    points: int
    max_factor: float
    minimum: float | None
    search: tuple[float, float] | None
    bisections: int
    minimum_time_from: float | None
    seed_intervals: int
    processes: int
    out_dir: Path
    figures: bool
    executor: ExecutorSpec

    def options(self) -> dict:
        """The grid's options (the records depend on them)."""
        options = {"points": self.points, "max_factor": self.max_factor,
                   "minimum": self.minimum, "search": self.search, "bisections": self.bisections}
        if self.minimum_time_from is not None:  # absent otherwise: earlier records stay valid
            options["minimum_time_from"] = self.minimum_time_from
        return options


def load_timing_front(path: str | Path, out_dir: Path | None = None,
                      scheduler: str | None = None) -> TimingFrontConfig:  # fmt: skip
    """Read and check a front config: ``FILE: KEY = VALUE: reason`` for bad input;
    ``scheduler`` (a Dask scheduler address) overrides its executor."""
    path = shipped.resolve(path)
    reader = Reader(str(path))
    spec = reader.dataclass(TimingFrontYaml, read_yaml(path), "")
    problem = load_named_problem(spec.problem, path, reader)
    if not spec.costs or len(set(spec.costs)) != len(spec.costs):
        reader.fail("costs", list(spec.costs), "give one or more different costs")
    costs = tuple(make_cost(name, reader, f"costs[{k}]", _smoothing(name, spec.smoothing))
                  for k, name in enumerate(spec.costs))  # fmt: skip
    needing = [c.name for c in costs if c.requires_actuators]
    if needing and problem.robot.actuators is None:
        reader.fail("costs", needing, f"need the actuators of robot {problem.robot.name}")
    try:
        with_duration(problem, problem.task.duration)
    except Exception as exc:  # a waypoint path: its times are its own
        reader.fail("problem", str(spec.problem), str(exc).split(": ", 2)[-1])
    d = spec.durations
    given = {"minimum": d.minimum, "search": d.search, "minimum_time_from": d.minimum_time_from}
    if sum(v is not None for v in given.values()) != 1:
        reader.fail("durations", given, "give one of minimum (T_min [s]), search ([low, high] "
                    "[s]) or minimum_time_from ([s])")  # fmt: skip
    if d.search is not None and not 0 < d.search[0] < d.search[1]:
        reader.fail("durations.search", list(d.search), "expected 0 < low < high [s]")
    raw = dict(spec.planner or {})
    if raw.pop("kind", "ibgkp") != "ibgkp":
        reader.fail("planner.kind", (spec.planner or {}).get("kind"), "front studies use ibgkp")
    settings = read_settings(IbgkpSettings, raw, reader, "planner", path.parent)
    check_planner(IbgkpPlanner(settings), problem, reader, "planner")
    ft = spec.free_timing
    timing = FreeTiming(rest=ft.rest, max_speed=ft.max_speed, max_acceleration=ft.max_acceleration)
    context = FrontContext(problem=problem, objectives=costs, settings=settings, seed=spec.seed,
                           timing=timing)  # fmt: skip
    return TimingFrontConfig(
        source=str(path), context=context, points=d.points, max_factor=d.max_factor,
        minimum=d.minimum, search=d.search, bisections=d.bisections,
        minimum_time_from=d.minimum_time_from,
        seed_intervals=spec.seed_intervals, processes=spec.processes,
        out_dir=Path(out_dir or spec.output.dir or Path("results") / path.stem),
        figures=spec.output.figures,
        executor=read_executor(spec.executor, spec.processes, reader, scheduler),
    )  # fmt: skip
