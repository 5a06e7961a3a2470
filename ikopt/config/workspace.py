"""Workspace study configs."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ikopt import shipped
from ikopt.config import schema
from ikopt.config.execution import read_executor
from ikopt.config.parse import Reader, read_yaml
from ikopt.config.problem import read_robot
from ikopt.errors import ConfigError
from ikopt.execution import ExecutorSpec
from ikopt.model.robot import Robot
from ikopt.problem.problem import START_TOLERANCE


@dataclass(frozen=True)
class WorkspaceConfig:
    """A straight-path workspace study (see :class:`schema.WorkspaceYaml` for units): the robot,
    start point [m], label -> q0 [rad], method names, D directions, speed [m/s], dt and
    max_duration [s], stop-rule thresholds, logging and batching, output."""

    source: str
    robot: Robot
    start: np.ndarray | None  # [m] the common start point (None: each configuration's own)
    configurations: dict[str, np.ndarray]
    methods: tuple[str, ...]
    directions: int
    speed: float
    dt: float
    max_duration: float
    joint_speed_limit: float
    tracking_error_limit: float
    log_every: int
    lines_per_batch: int
    damping: float
    feedback_gain: float
    ki_method: str
    save_points: bool
    processes: int
    out_dir: Path
    figures: bool
    description: str = ""
    starts: dict[str, np.ndarray] = field(default_factory=dict)  # [m] label -> line start
    executor: ExecutorSpec = field(default_factory=ExecutorSpec)


def load_workspace(
    path: str | Path,
    out_dir: Path | None = None,
    lines: int | None = None,
    scheduler: str | None = None,
) -> WorkspaceConfig:
    """Read and check a workspace study config; ``lines`` overrides its number of directions,
    ``scheduler`` (a Dask scheduler address) its executor."""
    from ikopt.local.methods import METHODS
    from ikopt.studies.workspace import FLOATING_METHODS

    path = shipped.resolve(path)
    reader = Reader(str(path))
    spec = reader.dataclass(schema.WorkspaceYaml, read_yaml(path), "")
    if lines is not None and lines < 1:
        raise ConfigError("command line", "--lines", lines, "at least one line")
    robot = read_robot(spec.robot, reader, path.parent)
    axes = list(robot.task_space.rows)
    if len(axes) not in (2, 3):
        reader.fail(
            "robot", robot.name, f"a workspace study needs a 2- or 3-axis task, got {len(axes)}"
        )
    if spec.start is not None and len(spec.start) != len(axes):
        reader.fail("start", list(spec.start), f"expected {len(axes)} coordinates")
    start = None if spec.start is None else np.array(spec.start, dtype=float)
    if not spec.configurations:
        reader.fail("configurations", {}, "give at least one configuration")
    configurations, starts = {}, {}
    for label, values in spec.configurations.items():
        key = f"configurations.{label}"
        if not label.replace("_", "").replace("-", "").isalnum():
            reader.fail(key, label, "a label is letters, digits, '_' and '-' (it names files)")
        if len(values) != robot.nq:
            reader.fail(key, list(values), f"expected {robot.nq} values")
        q0 = np.array(values, dtype=float)
        if robot.limits.lower.shape == q0.shape and (
            np.any(q0 < robot.limits.lower) or np.any(q0 > robot.limits.upper)
        ):
            reader.fail(key, list(values), "outside the robot's joint limits")
        x0 = robot.frame_placement(q0).translation[axes]
        starts[label] = x0 if start is None else start
        off = 0.0 if start is None else float(np.linalg.norm(x0 - start))
        if off > START_TOLERANCE:
            reader.fail(
                key, list(values),
                f"its end effector is {off:.4g} m off the start point {start.tolist()}",
            )  # fmt: skip
        configurations[label] = q0
    floating = robot.floating_base
    known = FLOATING_METHODS if floating else tuple(METHODS)
    if not spec.methods:
        reader.fail("methods", [], "give at least one method")
    for k, name in enumerate(spec.methods):
        if name not in known:
            base = "a floating" if floating else "a fixed"
            reader.fail(
                f"methods[{k}]", name, f"unknown for {base} base (known: {', '.join(known)})"
            )
    if len(set(spec.methods)) != len(spec.methods):
        reader.fail("methods", list(spec.methods), "a method is listed twice")
    if spec.ki_method not in spec.methods:
        reader.fail(
            "ki_method", spec.ki_method, f"not one of the methods ({', '.join(spec.methods)})"
        )
    if spec.max_duration < 2 * spec.dt:
        reader.fail("max_duration", spec.max_duration, f"shorter than two steps of {spec.dt} s")
    return WorkspaceConfig(
        source=str(path),
        robot=robot,
        start=start,
        configurations=configurations,
        methods=spec.methods,
        directions=spec.directions if lines is None else lines,
        speed=spec.speed,
        dt=spec.dt,
        max_duration=spec.max_duration,
        joint_speed_limit=spec.joint_speed_limit,
        tracking_error_limit=spec.tracking_error_limit,
        log_every=spec.log_every,
        lines_per_batch=spec.lines_per_batch,
        damping=spec.damping,
        feedback_gain=spec.feedback_gain,
        ki_method=spec.ki_method,
        save_points=spec.save_points,
        processes=spec.processes,
        out_dir=Path(out_dir or spec.output.dir or Path("results") / path.stem),
        figures=spec.output.figures,
        description=spec.description,
        starts=starts,
        executor=read_executor(spec.executor, spec.processes, reader, scheduler),
    )
