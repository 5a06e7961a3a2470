"""Run configs (a problem and a planner with its settings) and the planner settings every
config kind reads."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ikopt import shipped
from ikopt.config import schema
from ikopt.config.execution import read_executor
from ikopt.config.parse import Reader, read_yaml
from ikopt.config.problem import load_named_problem
from ikopt.errors import ConfigError
from ikopt.execution import ExecutorSpec
from ikopt.planners import (
    PLANNERS,
    LocalSettings,
    ReplaySettings,
    planner_class,
)
from ikopt.planners.local_methods import LOCAL_METHODS
from ikopt.problem.problem import Problem
from ikopt.settings import SettingsError


@dataclass(frozen=True)
class RunConfig:
    """A run: a problem, a planner with its settings, where to write, a seed, and where IBGKP's
    multi-start runs (``executor``; None: the planner's own local processes)."""

    source: str
    problem: Problem
    planner: str
    settings: Any
    out_dir: Path
    figures: bool
    seed: int
    description: str = ""
    executor: ExecutorSpec | None = None


def load_run(
    path: str | Path,
    out_dir: Path | None = None,
    seed: int | None = None,
    scheduler: str | None = None,
) -> RunConfig:
    """Read, check and build the run config in ``path`` (and the problem it names);
    ``scheduler`` (a Dask scheduler address, ``--scheduler``) runs IBGKP's multi-start there."""
    path = shipped.resolve(path)
    reader = Reader(str(path))
    spec = reader.dataclass(schema.RunYaml, read_yaml(path), "")
    problem = load_named_problem(spec.problem, path, reader)
    kind = spec.planner.get("kind")
    if not isinstance(kind, str) or kind not in PLANNERS:
        known = ", ".join(sorted(PLANNERS))
        reader.fail("planner.kind", kind, f"unknown planner (known: {known})")
    raw = {k: v for k, v in spec.planner.items() if k != "kind"}
    cls = planner_class(kind, problem)  # ibgkp on a floating base: the floating planner
    settings = read_settings(cls.settings_class, raw, reader, "planner", path.parent)
    check_planner(cls(settings), problem, reader, "planner")
    executor = _run_executor(spec.executor, cls.kind, settings, reader, scheduler)
    out = out_dir or spec.output.dir or Path("results") / path.stem
    return RunConfig(
        source=str(path),
        problem=problem,
        planner=kind,
        settings=settings,
        out_dir=Path(out),
        figures=spec.output.figures,
        seed=spec.seed if seed is None else seed,
        description=spec.description,
        executor=executor,
    )


def _run_executor(spec, kind: str, settings, reader: Reader, scheduler: str | None):
    """The executor of a run's multi-start, None without an ``executor`` section or
    ``--scheduler``; refused for a planner without tasks."""
    if spec is None and scheduler is None:
        return None
    if not PLANNERS[kind].distributed:
        known = ", ".join(k for k, c in PLANNERS.items() if c.distributed)
        reason = f"planner {kind} has no multi-start to distribute (only {known})"
        if scheduler is not None:
            raise ConfigError("command line", "--scheduler", scheduler, reason)
        reader.fail("executor.kind", spec.kind.value, reason)
    return read_executor(spec or schema.ExecutorYaml(), settings.processes, reader, scheduler)


def check_planner(planner, problem: Problem, reader: Reader, key: str) -> None:
    """``planner.check_problem(problem)``; a setting too large for the problem is named as the key
    under ``key`` in this file (a mismatch of the problem itself names the problem's file)."""
    try:
        planner.check_problem(problem)
    except SettingsError as exc:
        reader.fail(f"{key}.{exc.key}", exc.value, exc.reason)


def read_settings(cls: type, raw: dict, reader: Reader, key: str, base_dir: Path):
    """A planner's settings dataclass from its YAML section ``key``: relative paths are taken
    from the config's folder; a local planner's ``ki_file`` is read into ``ki_coefficients``
    and its ``options`` into its method's own settings class."""
    options = raw.get("options") if cls is LocalSettings else None
    if options is not None:
        raw = {k: v for k, v in raw.items() if k != "options"}
    settings = reader.dataclass(cls, raw, key)
    if options is not None:
        settings = _method_options(settings, options, reader, key)
    paths = {}
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        if isinstance(value, Path) and not value.is_absolute():
            paths[f.name] = base_dir / value
    if paths:
        settings = dataclasses.replace(settings, **paths)
    if isinstance(settings, LocalSettings) and settings.ki_file is not None:
        if not settings.ki_file.is_file():
            reader.fail(
                f"{key}.ki_file", str(raw.get("ki_file")), f"no such file ({settings.ki_file})"
            )
        settings = dataclasses.replace(settings, ki_coefficients=load_ki(settings.ki_file))
    if isinstance(settings, ReplaySettings) and not settings.trajectory.is_file():
        # a key of this (run) file: name it here, not in the problem's file
        reader.fail(
            f"{key}.trajectory", str(raw.get("trajectory")),
            f"no such file ({settings.trajectory})",
        )  # fmt: skip
    return settings


def _method_options(settings: LocalSettings, raw, reader: Reader, key: str) -> LocalSettings:
    """``settings`` with its method's own settings read from the YAML mapping ``options``."""
    cls = LOCAL_METHODS[settings.method].settings_class
    options = reader.dataclass(cls, raw, f"{key}.options")
    try:
        return dataclasses.replace(settings, options=options)
    except SettingsError as exc:
        reader.fail(f"{key}.{exc.key}", exc.value, exc.reason)


def load_ki(path: str | Path) -> tuple[float, float]:
    """The coefficients (a, b) of KI = a w_d + b k (eq. 5-15) from a KI file (``ki.yaml``)."""
    path = Path(path)
    reader = Reader(str(path))
    spec = reader.dataclass(schema.KiYaml, read_yaml(path), "")
    for key in ("dynamic_manipulability", "condition_number"):
        if not np.isfinite(getattr(spec, key)):
            reader.fail(key, getattr(spec, key), "must be finite")
    return (spec.dynamic_manipulability, spec.condition_number)
