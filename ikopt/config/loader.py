"""Every kind of YAML config, and :func:`load_any` that tells them apart. The readers live one
per config kind: :mod:`~ikopt.config.problem`, :mod:`~ikopt.config.run`,
:mod:`~ikopt.config.pareto`, :mod:`~ikopt.config.campaign`, :mod:`~ikopt.config.workspace`."""

from __future__ import annotations

from pathlib import Path

from ikopt import shipped
from ikopt.config import schema
from ikopt.config.campaign import CampaignConfig, load_campaign
from ikopt.config.pareto import ParetoConfig, load_pareto
from ikopt.config.parse import Reader, read_yaml
from ikopt.config.problem import build_problem, load_problem, read_robot
from ikopt.config.run import RunConfig, load_ki, load_run, read_settings
from ikopt.config.workspace import WorkspaceConfig, load_workspace
from ikopt.errors import ConfigError
from ikopt.model.robot import Robot, TaskSpace


def load_any(path: str | Path):
    """Load ``path`` (a file or a built-in name) as a run config if it names a ``problem``,
    else as a problem."""
    path = shipped.resolve(path)
    data = read_yaml(path)
    if "problems" in data and "methods" in data:
        return load_campaign(path)
    if "configurations" in data and "methods" in data:
        return load_workspace(path)
    if "problem" in data and "durations" in data:
        from ikopt.config.timing_front import load_timing_front

        return load_timing_front(path)
    if "problem" in data and "objectives" in data:
        return load_pareto(path)
    if "problem" in data and "planner" in data:
        return load_run(path)
    return load_problem(path)


def load_robot_argument(text: str, ee_frame: str | None = None, task_space: str = "xyz") -> Robot:
    """A robot from what a problem's ``robot:`` takes, given as one argument: a built-in or
    example-robot-data name, a URDF file (with ``ee_frame``), a robot YAML (the keys of a
    problem's ``robot:`` section, or a chain's ``links``), or a problem/run/study YAML (its
    robot)."""
    path = Path(text)
    reader = Reader("command line")
    if path.suffix.lower() == ".urdf":
        spec = schema.RobotYaml(urdf=path.resolve(), ee_frame=ee_frame,
                                task_space=TaskSpace(task_space))  # fmt: skip
        return read_robot(spec, reader, Path.cwd())
    if path.suffix.lower() not in (".yaml", ".yml"):
        return read_robot(text, reader, Path.cwd())
    data = read_yaml(path)
    file_reader = Reader(str(path))
    if "links" in data:
        return read_robot(schema.RobotYaml(chain=file_reader.dataclass(schema.ChainYaml, data,
                                                                         "")),
                          file_reader, path.parent)  # fmt: skip
    if set(data) & {"builtin", "chain", "urdf"}:
        return read_robot(file_reader.dataclass(schema.RobotYaml, data, ""), file_reader,
                          path.parent)  # fmt: skip
    loaded = load_any(path)
    if hasattr(loaded, "robot"):  # a workspace config
        return loaded.robot
    if hasattr(loaded, "problems"):
        loaded = loaded.problems[0]
    return getattr(loaded, "problem", loaded).robot


__all__ = [
    "CampaignConfig",
    "ConfigError",
    "ParetoConfig",
    "RunConfig",
    "WorkspaceConfig",
    "build_problem",
    "load_any",
    "load_campaign",
    "load_ki",
    "load_pareto",
    "load_problem",
    "load_robot_argument",
    "load_run",
    "load_workspace",
    "read_robot",
    "read_settings",
]
