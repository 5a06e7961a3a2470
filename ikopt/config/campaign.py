"""Campaign configs: problem sets and local methods."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ikopt import shipped
from ikopt.config import schema
from ikopt.config.execution import read_executor
from ikopt.config.parse import Reader, read_yaml
from ikopt.config.problem import load_problem
from ikopt.config.run import check_planner, read_settings
from ikopt.execution import ExecutorSpec
from ikopt.planners import (
    IbgkpPlanner,
    IbgkpSettings,
    LocalPlanner,
    LocalSettings,
)
from ikopt.problem.problem import Problem


@dataclass(frozen=True)
class CampaignConfig:
    """A campaign: problems, local methods (label -> settings), the baseline label, optional
    IBGKP settings for the global comparison and the per-joint power limit [W] of the optional
    feasibility check (IBGKP with the singularity rule as a constraint), output."""

    source: str
    problems: tuple[Problem, ...]
    methods: dict[str, Any]
    baseline: str
    global_settings: Any
    processes: int
    out_dir: Path
    figures: bool
    seed: int
    executor: ExecutorSpec = field(default_factory=ExecutorSpec)
    power_limit: float | None = None  # [W] the feasibility check's power rule (None: no check)


def load_campaign(
    path: str | Path, out_dir: Path | None = None, scheduler: str | None = None
) -> CampaignConfig:
    """Read and check a campaign config (every problem and every method's settings);
    ``scheduler`` (a Dask scheduler address) overrides its executor."""
    path = shipped.resolve(path)
    reader = Reader(str(path))
    spec = reader.dataclass(schema.CampaignYaml, read_yaml(path), "")
    files: list[Path] = []
    for k, entry in enumerate(spec.problems):
        full = entry if entry.is_absolute() else path.parent / entry
        if full.is_dir():
            files += sorted(full.glob("*.yaml"))
        elif full.is_file():
            files.append(full)
        else:
            reader.fail(f"problems[{k}]", str(entry), f"no such file or folder ({full})")
    if not files:
        reader.fail("problems", [str(p) for p in spec.problems], "no problem files found")
    problems = tuple(load_problem(f) for f in files)
    if not spec.methods:
        reader.fail("methods", {}, "give at least one method")
    methods = {}
    for label, raw in spec.methods.items():
        if not isinstance(raw, dict):
            reader.fail(f"methods.{label}", raw, "expected a mapping of local planner settings")
        settings = read_settings(LocalSettings, raw, reader, f"methods.{label}", path.parent)
        check_planner(LocalPlanner(settings), problems[0], reader, f"methods.{label}")
        methods[label] = settings
    if spec.baseline not in methods:
        reader.fail("baseline", spec.baseline, f"not one of the methods ({', '.join(methods)})")
    global_settings = None
    if spec.global_optimum is not None:
        raw = dict(spec.global_optimum)
        global_settings = read_settings(IbgkpSettings, raw, reader, "global_optimum", path.parent)
        check_planner(IbgkpPlanner(global_settings), problems[0], reader, "global_optimum")
    if spec.feasibility is not None and global_settings is None:
        reader.fail("feasibility", {"power_limit": spec.feasibility.power_limit},
                    "needs global_optimum (its IBGKP settings)")  # fmt: skip
    return CampaignConfig(
        source=str(path),
        problems=problems,
        methods=methods,
        baseline=spec.baseline,
        global_settings=global_settings,
        processes=spec.processes,
        out_dir=Path(out_dir or spec.output.dir or Path("results") / path.stem),
        figures=spec.output.figures,
        seed=spec.seed,
        executor=read_executor(spec.executor, spec.processes, reader, scheduler),
        power_limit=None if spec.feasibility is None else spec.feasibility.power_limit,
    )
