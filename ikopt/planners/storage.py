"""Result data on disk, written atomically: everything goes to a hidden sibling folder that
replaces the target in one rename, so an interrupted run never leaves a result that looks whole.
``result.json`` (problem, planner, status, metrics, details, versions), ``trajectory.{npz,csv}``
(the best trajectory) and ``optima.npz`` (every optimum). The report layer adds figures."""

from __future__ import annotations

import csv
import json
import platform
from collections.abc import Callable
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from ikopt.files import atomic_write, staged_folder
from ikopt.model.symbolic import active_backend_name
from ikopt.problem.problem import Problem


def versions() -> dict[str, str]:
    import casadi
    import pinocchio
    import scipy

    import ikopt

    return {
        "ikopt": ikopt.__version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "casadi": casadi.__version__,
        "pinocchio": pinocchio.__version__,
    }


def jsonable(value: Any):
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if np.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Enum):
        return value.value
    return value


def result_document(result, problem: Problem, inputs: dict[str, Any]) -> dict:
    """The content of ``result.json``."""
    return jsonable(
        {
            "inputs": inputs,
            "problem": problem.describe(),
            "planner": result.planner,
            "status": result.status.value,
            "success": result.success,
            "message": result.message,
            "iterations": result.iterations,
            "timings_s": result.timings,
            "metrics": result.evaluation.summary(),
            "details": result.details,
            "symbolic_backend": active_backend_name(),
            "versions": versions(),
        }
    )


def write_trajectory(folder: Path, result, problem: Problem) -> None:
    traj = result.trajectory
    names = problem.robot.joint_names
    timed = {} if traj.path_parameter is None else {"s": traj.path_parameter}  # free timing
    np.savez(folder / "trajectory.npz", t=traj.t, q=traj.q, qd=traj.qd, qdd=traj.qdd, **timed)
    if result.optima:
        arrays = {"t": result.optima[0].t}
        for k, opt in enumerate(result.optima, start=1):
            arrays.update({f"q_{k}": opt.q, f"qd_{k}": opt.qd, f"qdd_{k}": opt.qdd})
            if opt.path_parameter is not None:
                arrays[f"s_{k}"] = opt.path_parameter
        np.savez(folder / "optima.npz", **arrays)
    vnames = names if len(names) == traj.qd.shape[1] else [f"v{k}" for k in range(traj.qd.shape[1])]
    header = ["t", *[f"q_{n}" for n in names], *[f"qd_{n}" for n in vnames]]
    header += [f"qdd_{n}" for n in vnames]
    with (folder / "trajectory.csv").open("w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        for row in np.column_stack([traj.t, traj.q, traj.qd, traj.qdd]):
            writer.writerow([repr(float(v)) for v in row])


def write_result_folder(
    out_dir: Path,
    result,
    problem: Problem,
    inputs: dict[str, Any],
    extra: Callable[[Path], None] | None = None,
    overwrite: bool = False,
    protect: tuple[Path, ...] = (),
) -> Path:
    """Write the result's data into ``out_dir`` atomically; ``extra(staging)`` may add files
    (figures, views) to the staging folder before it is swapped in. ``out_dir`` must be new,
    empty or an older run result (else :class:`~ikopt.errors.OutputError`; ``overwrite``
    replaces another folder, never one holding ``protect``: see :mod:`ikopt.files`)."""
    out_dir = Path(out_dir)
    with staged_folder(out_dir, "run", overwrite, protect) as staging:
        write_trajectory(staging, result, problem)
        if extra is not None:
            extra(staging)
        doc = result_document(result, problem, inputs)
        (staging / "result.json").write_text(json.dumps(doc, indent=2), encoding="utf-8")
    return out_dir


def atomic_write_text(path: Path, text: str) -> None:
    """Write a UTF-8 text file atomically (:func:`ikopt.files.atomic_write`), its folder made."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, text.encode("utf-8"))
