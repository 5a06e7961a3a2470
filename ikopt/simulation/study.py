"""The model-error study: the same plan and controller replayed on perturbed plants (masses and
inertias, joint friction; :class:`~ikopt.simulation.replay.PlantError`), one task per plant run
through ikopt's executors (in process, local processes or Dask), each plant drawn from a seed
derived from its key (:func:`ikopt.execution.task_seed`), so the draws depend neither on the
executor nor on the order tasks finish."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ikopt.errors import ConfigError
from ikopt.execution import Executor, InProcessExecutor, run_tasks, task_seed
from ikopt.simulation.replay import PlantError, PlantFactors, replay

#: The numbers kept per plant.
FIELDS = ("kinetic_energy_integral_Js", "mechanical_work_J", "positive_work_J",
          "electrical_energy_J", "task_position_m", "task_orientation_rad", "joint_rad",
          "diverged_at_s")  # fmt: skip


@dataclass(frozen=True)
class StudyContext:
    """What every plant's replay shares: the problem, the plan, the controller, the errors."""

    problem: object
    plan: object
    controller: object
    error: PlantError
    seed: int


def plant_task(context: StudyContext, key: str) -> dict:
    """Replay the plan on the plant of ``key`` (a module-level task: it pickles by name)."""
    robot = context.problem.robot
    # one MuJoCo body per Pinocchio joint, the world first (ikopt.simulation.mjcf)
    factors = PlantFactors.draw(context.error, robot.model.njoints, robot.nv,
                                task_seed(context.seed, key))  # fmt: skip
    sim = replay(context.problem, context.plan, context.controller, factors=factors)
    m = sim.metrics
    row: dict = {"key": key}
    for name in FIELDS:
        value = m.get(name)
        if isinstance(value, dict):
            row[name] = value.get("simulated", value.get("max"))
        else:
            row[name] = value
    return row


def model_error_study(problem, plan, controller, error: PlantError, samples: int,
                      seed: int = 0, executor: Executor | None = None) -> list[dict]:  # fmt: skip
    """One row (:data:`FIELDS`) per perturbed plant, in key order."""
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ConfigError("command line", "--samples", samples, "must be a positive integer")
    context = StudyContext(problem, plan, controller, error, int(seed))
    keys = {f"plant{k:05d}": f"plant{k:05d}" for k in range(samples)}
    run = run_tasks(executor or InProcessExecutor(), plant_task, context, keys)
    return [run.values[k] for k in sorted(run.values)]


def distribution(rows: list[dict], name: str) -> dict:
    """Min, quartiles, max and mean of column ``name`` over the rows (None values skipped)."""
    values = np.array([r[name] for r in rows if r.get(name) is not None], dtype=float)
    if values.size == 0:
        return {}
    q = np.percentile(values, [0, 25, 50, 75, 100])
    return {"min": q[0], "p25": q[1], "median": q[2], "p75": q[3], "max": q[4],
            "mean": float(values.mean()), "count": int(values.size)}  # fmt: skip


def rows_csv(rows: list[dict]) -> str:
    """``model_error.csv``: one line per plant (key, then :data:`FIELDS`; empty = not defined)."""
    import csv
    import io

    stream = io.StringIO()
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(["key", *FIELDS])
    for r in rows:
        writer.writerow([r["key"], *("" if r.get(f) is None else repr(float(r[f]))
                                     for f in FIELDS)])  # fmt: skip
    return stream.getvalue()
