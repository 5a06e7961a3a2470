"""Result folders with figures: the data files of :mod:`ikopt.planners.storage` plus
``energy.png`` and ``joints.png``, all swapped in at once."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ikopt.planners.base import Result
from ikopt.planners.storage import (
    atomic_write_text,
    jsonable,
    result_document,
    versions,
    write_result_folder,
    write_trajectory,
)
from ikopt.problem.problem import Problem
from ikopt.report import view
from ikopt.report.problem_copy import save_problem_source

__all__ = [
    "atomic_write_text",
    "jsonable",
    "result_document",
    "versions",
    "write_result",
    "write_trajectory",
]


def write_result(
    out_dir: Path,
    result: Result,
    problem: Problem,
    inputs: dict[str, Any],
    with_figures: bool,
    with_view: bool = True,
    overwrite: bool = False,
    protect: tuple[Path, ...] = (),
) -> Path:
    """Write ``result.json``, ``trajectory.{npz,csv}``, ``optima.npz``, the figures,
    ``view.html`` (the 3-D view, see :mod:`ikopt.report.view`) and the problem's copy
    (``problem.yaml`` and ``rebuild.json``, see :mod:`ikopt.report.problem_copy`) into ``out_dir``
    (``overwrite``, ``protect``: what may be replaced, see :mod:`ikopt.files`)."""

    def add_figures(staging: Path) -> None:
        save_problem_source(staging, problem, inputs)
        if with_view:
            view.write_view(staging, result, problem)
        if with_figures:
            from ikopt.report import figures  # matplotlib is imported on use: start-up stays short

            title = f"{problem.name} - {result.planner}"
            figures.save(figures.energy_figure(result.evaluation, title), staging / "energy.png")
            figures.save(
                figures.joint_figure(problem, result.evaluation, title), staging / "joints.png"
            )
            if result.trajectory.path_parameter is not None:  # free timing
                figures.save(
                    figures.timing_figure(problem, result.evaluation, title), staging / "timing.png"
                )
            if problem.robot.actuators is not None:
                figures.save(
                    figures.motor_figure(problem, result.evaluation, title), staging / "motors.png"
                )

    return write_result_folder(out_dir, result, problem, inputs, add_figures, overwrite, protect)
