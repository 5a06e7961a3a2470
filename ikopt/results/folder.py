"""Reading a result folder back: its trajectories and the problem it was solved for.

``result.json`` records the problem's source path only as it was given on the command line
(often relative to the working directory of the run), so it cannot be trusted to rebuild the
problem later. The writer therefore also stores, beside ``result.json``:

* ``problem.yaml``: a byte copy of the problem file the run read;
* ``rebuild.json``: the absolute path of that file, its folder (relative URDF paths in the copy
  resolve against it), its SHA-256 and the absolute path of the run config.

:func:`load_result_folder` rebuilds the problem from the copy (so later edits of the original do
not change it) and checks that the rebuilt problem describes itself exactly as ``result.json``
recorded; result folders written before the copy existed fall back to ``problem.source`` when
that path still exists, with the same check.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ikopt.errors import ConfigError
from ikopt.evaluation import JointTrajectory
from ikopt.problem.problem import Problem

log = logging.getLogger(__name__)

from ikopt.report.problem_copy import PROBLEM_COPY, REBUILD_FILE, REBUILD_FORMAT  # noqa: E402, F401


@dataclass(frozen=True)
class ResultFolder:
    """A result folder read back.

    path: the folder; document: ``result.json``; trajectories: every optimum of ``optima.npz``
    best first (t [s], q [rad], qd [rad/s], qdd [rad/s^2]), or the one of ``trajectory.npz`` when
    the planner reported no optima; objectives: the objective of each (in the problem's cost
    unit, ``None`` when not recorded); problem: the problem rebuilt (``None`` unless asked);
    from_optima: whether the trajectories came from ``optima.npz``.
    """

    path: Path
    document: dict
    trajectories: tuple[JointTrajectory, ...]
    objectives: tuple[float | None, ...]
    problem: Problem | None = None
    from_optima: bool = True

    @property
    def name(self) -> str:
        return str(self.document.get("problem", {}).get("name", self.path.name))

    @property
    def planner(self) -> str:
        return str(self.document.get("planner", ""))


def load_result_folder(path: str | Path, rebuild: bool = True) -> ResultFolder:
    """Read ``path`` (``result.json`` and the trajectories), rebuilding the problem if asked.

    Raises :class:`ConfigError` naming the folder or file, the key and the value when ``path`` is
    not a result folder, a file is missing or unreadable, or the problem cannot be rebuilt.
    """
    folder = Path(path)
    if not folder.is_dir():
        raise ConfigError(str(folder), "<folder>", str(folder), "no such folder")
    doc_path = folder / "result.json"
    if not doc_path.is_file():
        raise ConfigError(
            str(folder), "<folder>", str(folder), "not an ikopt result folder (no result.json)"
        )
    try:
        document = json.loads(doc_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError(
            str(doc_path), "<json>", doc_path.name, f"not readable JSON ({exc})"
        ) from None
    if not isinstance(document, dict) or "problem" not in document:
        raise ConfigError(str(doc_path), "problem", None, "missing: not an ikopt result.json")
    trajectories, objectives, from_optima = _read_trajectories(folder, document)
    problem = _rebuild_problem(folder, document) if rebuild else None
    if problem is not None:
        for k, traj in enumerate(trajectories, start=1):
            if traj.q.shape[1] != problem.robot.nq:
                raise ConfigError(
                    str(folder / "optima.npz"), f"q_{k}", list(traj.q.shape),
                    f"robot {problem.robot.name} has {problem.robot.nq} joints",
                )  # fmt: skip
    return ResultFolder(folder, document, trajectories, objectives, problem, from_optima)


def _read_trajectories(folder: Path, document: dict):
    optima_path = folder / "optima.npz"
    reports = document.get("details", {}).get("optima") or []
    if optima_path.is_file():
        arrays = _read_npz(optima_path)
        if "t" not in arrays:
            raise ConfigError(str(optima_path), "t", None, "missing time array")
        count = sum(1 for k in arrays if k.startswith("q_"))
        trajectories = []
        for k in range(1, count + 1):
            keys = (f"q_{k}", f"qd_{k}", f"qdd_{k}")
            for key in keys:
                if key not in arrays:
                    raise ConfigError(str(optima_path), key, None, "missing array")
            trajectories.append(JointTrajectory(arrays["t"], *(arrays[key] for key in keys),
                                                path_parameter=arrays.get(f"s_{k}")))  # fmt: skip
        objectives = [
            reports[k].get("objective") if k < len(reports) else None for k in range(count)
        ]
        if count:
            return tuple(trajectories), tuple(objectives), True
    traj_path = folder / "trajectory.npz"
    if not traj_path.is_file():
        raise ConfigError(str(folder), "trajectory.npz", str(traj_path), "missing file")
    arrays = _read_npz(traj_path)
    for key in ("t", "q", "qd", "qdd"):
        if key not in arrays:
            raise ConfigError(str(traj_path), key, None, "missing array")
    traj = JointTrajectory(arrays["t"], arrays["q"], arrays["qd"], arrays["qdd"],
                           path_parameter=arrays.get("s"))  # fmt: skip
    objective = document.get("metrics", {}).get("objective")
    return (traj,), (objective,), False


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path) as data:
            return {k: np.asarray(data[k], dtype=float) for k in data.files}
    except (OSError, ValueError) as exc:
        raise ConfigError(
            str(path), "<npz>", path.name, f"not a readable .npz file ({exc})"
        ) from None


def _rebuild_problem(folder: Path, document: dict) -> Problem:
    from ikopt.config import schema
    from ikopt.config.loader import build_problem, load_problem
    from ikopt.config.parse import Reader, read_yaml

    copy, info_path = folder / PROBLEM_COPY, folder / REBUILD_FILE
    recorded = document["problem"]
    if copy.is_file() and info_path.is_file():
        try:
            info = json.loads(info_path.read_text(encoding="utf-8"))
            base_dir = Path(info["problem_dir"])
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ConfigError(
                str(info_path), "problem_dir", None, f"not readable ({exc})"
            ) from None
        reader = Reader(str(copy))
        spec = reader.dataclass(schema.ProblemYaml, read_yaml(copy), "")
        problem = build_problem(spec, reader, base_dir)
        origin = str(copy)
    else:
        source = recorded.get("source") or ""
        if not source or not Path(source).is_file():
            raise ConfigError(
                str(folder / "result.json"), "problem.source", source,
                f"cannot rebuild the problem: no {PROBLEM_COPY} in the folder and no such file",
            )  # fmt: skip
        problem = load_problem(source)
        origin = source
    _check_same(problem, recorded, folder, origin)
    return problem


def _check_same(problem: Problem, recorded: dict, folder: Path, origin: str) -> None:
    """The rebuilt problem must describe itself as result.json recorded (the task, the limits,
    the cost, the initial condition and a free timing), else exports would check against
    another problem."""
    from ikopt.report.writer import jsonable

    now = jsonable(problem.describe())
    for key in ("robot", "task", "cost", "limits", "initial", "timing"):
        if not _same(now.get(key), recorded.get(key)):
            raise ConfigError(
                str(folder / "result.json"), f"problem.{key}", recorded.get(key),
                f"the problem rebuilt from {origin} differs ({now.get(key)!r})",
            )  # fmt: skip


def _same(a, b, rtol: float = 1e-9) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k], rtol) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y, rtol) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return abs(a - b) <= rtol * max(1.0, abs(a), abs(b))
    return a == b


def write_folder_view(folder: str | Path, meshes: str = "visual") -> Path:
    """(Re)build ``view.html`` of an existing result folder from its files (the problem rebuilt
    as :func:`load_result_folder` does), drawing the URDF's ``meshes``."""
    from ikopt.files import add_entry
    from ikopt.report.view import VIEW_FILE, _labels, _unit, build_view
    from ikopt.report.writer import atomic_write_text

    loaded = load_result_folder(folder)
    problem = loaded.problem
    title = f"{loaded.name} - {loaded.planner}"
    labels = _labels(loaded.objectives, _unit(problem), loaded.from_optima)
    text = build_view(problem, loaded.trajectories, labels, title, meshes)
    path = loaded.path / VIEW_FILE
    atomic_write_text(path, text)
    path.chmod(0o644)
    add_entry(loaded.path, VIEW_FILE)
    return path
