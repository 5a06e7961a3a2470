"""Numeric regression snapshot of ikopt's results, taken through the public command line only.

The script runs ``python -m ikopt.cli`` (``run``, ``pareto``, ``campaign``, ``workspace``) in
subprocesses, reads the files they write (``result.json``, ``trajectory.npz``, ``optima.npz``,
``pareto.json``, ``campaign.json``, ``workspace.json``, ``lines.csv``) and flattens every number,
status and flag into one JSON document: ``{"meta": ..., "sections": {section: {key: value}}}``.
It does not import ikopt, so it measures whichever ikopt the interpreter resolves (PYTHONPATH or
the installed package): an internal refactor can be checked against a snapshot of the code before
it.

Sections (their names carry the size parameters, so a section means the same command in every mode):

* ``run/<config>``: ``ikopt run CONFIG --no-figures --seed 0`` for each run config (found with
  ``ikopt validate``): the whole ``result.json`` (metrics, every optimum, details, inputs) and a
  fingerprint of ``trajectory.npz`` and ``optima.npz``;
* ``pareto/points=K``: ``ikopt pareto configs/pareto_ke_torque.yaml --points K``;
* ``campaign/chapter6``: ``ikopt campaign configs/chapter6.yaml`` (tables, gaps, global optima,
  every record);
* ``workspace/lines=D`` and ``workspace_floating/lines=D``: ``ikopt workspace`` on
  ``configs/workspace.yaml`` and ``configs/workspace_floating.yaml`` with ``--lines D``
  (``workspace.json`` and every line of ``lines.csv``).

Modes: ``--quick`` (a dozen run configs, the smallest studies; about 2.5 min on 2 cores), default
(every run config except those in ``FULL_ONLY_RUNS``, plus the medium studies; about 6 min) and
``--full`` (everything, the full-size workspace studies too; about 11 min). Each mode's sections
contain the smaller mode's, so a snapshot of a larger mode is a baseline for every smaller one.

Not recorded: timings (``timings_s``, ``time_s``, ``cpu_s``, ``median_s``, ``p99_s``,
``update_median_s``, ``first_prediction_median_s``), library versions, the machine's process count and the free-text
``message`` (it restates the objective and round-off-level residuals as text). Solver iteration
counts are recorded but compared for information only.

``--compare BASELINE.json`` checks every value of the sections both snapshots hold: numbers agree
when ``|a - b| <= rtol * max(|a|, |b|) + atol`` (``--rtol`` 1e-9, ``--atol`` 1e-15 for exact
zeros against round-off); residuals that are zero up to the solver tolerance (keys naming a
violation, a tracking error or ``final_speed``) get ``--residual-atol`` (1e-9) instead of
``--atol``; strings, flags and missing values must be equal. It prints every difference, the
missing and new keys and sections, and exits 1 when a value differs, a key is missing or a section
the new snapshot should hold is absent.

Usage:
    python -m scripts.bench.regression_snapshot [--quick | --full] --out snapshot.json
    python -m scripts.bench.regression_snapshot --quick --compare baseline.json
    python -m scripts.bench.regression_snapshot --snapshot new.json --compare baseline.json
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
CONFIG_DIRS = ("configs", "configs/global")
QUICK_RUNS = (
    "configs/quickstart.yaml",
    "configs/replay_lsv.yaml",
    "configs/local_lsv.yaml",
    "configs/local_lmke.yaml",
    "configs/local_lse.yaml",
    "configs/local_pmke.yaml",
    "configs/local_pmci.yaml",
    "configs/validation_ibgkp.yaml",
    "configs/variational_validation.yaml",
    "configs/global/case_1c.yaml",
    "configs/global/case_2e.yaml",
    "configs/global/case_3d.yaml",
)
FULL_ONLY_RUNS = {"configs/global/panda_line.yaml": "IBGKP on the Panda takes about 85 s"}
PARETO_CONFIG = "configs/pareto_ke_torque.yaml"
CAMPAIGN_CONFIG = "configs/chapter6.yaml"
WORKSPACE_CONFIGS = {
    "workspace": "configs/workspace.yaml",
    "workspace_floating": "configs/workspace_floating.yaml",
}
MODES = ("quick", "default", "full")
# Study sizes per mode; each mode repeats the smaller modes' sizes so its sections contain theirs.
PARETO_POINTS = {"quick": (3,), "default": (3, 10), "full": (3, 10)}
WORKSPACE_LINES = {
    "workspace": {"quick": (16,), "default": (16, 64), "full": (16, 64, 512)},
    "workspace_floating": {"quick": (8,), "default": (8, 32), "full": (8, 32, 128)},
}
DROPPED_KEYS = {
    "timings_s": "timing",
    "time_s": "timing",
    "cpu_s": "timing",
    "median_s": "timing",
    "p99_s": "timing",
    "update_median_s": "timing",
    "first_prediction_median_s": "timing",
    "versions": "library versions",
    "processes": "process count of the machine",
    "message": "restates the numbers in text, with round-off-level residuals",
}
INFO_KEYS = ("iterations",)  # compared for information, never a failure
RESIDUAL_MARKERS = ("violation", "tracking_error", "final_speed")
# Fields that identify an element of a list of records, tried in order.
IDENTITY_FIELDS = (
    ("workspace",),
    ("problem", "method"),
    ("sweep", "level"),
    ("configuration", "method"),
    ("rank",),
    ("shape",),
    ("size_m",),
    ("method",),
    ("intervals",),
)
TRAJECTORY_SAMPLES = 5  # evenly spaced nodes of q recorded from trajectory.npz


# --------------------------------------------------------------------------------------------
# Running the command line


@dataclass
class Task:
    """One section: the ikopt command that produces it and the reader of its output folder."""

    section: str
    args: list[str]
    collect: Callable[[Path], dict]


@dataclass
class Plan:
    tasks: list[Task] = field(default_factory=list)
    excluded: dict[str, str] = field(default_factory=dict)  # section -> why this mode skips it


def ikopt(args: list[str]) -> subprocess.CompletedProcess:
    """``python -m ikopt.cli ARGS`` from the repository root, output captured."""
    return subprocess.run(
        [sys.executable, "-m", "ikopt.cli", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )


def describe_ikopt() -> str:
    """Where the interpreter's ``ikopt`` package lives (which code the snapshot measures)."""
    proc = subprocess.run(
        [sys.executable, "-c", "import ikopt; print(ikopt.__file__)"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    return proc.stdout.strip() or proc.stderr.strip()


def git_commit() -> str:
    proc = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=False
    )
    return proc.stdout.strip() or "unknown"


def all_configs() -> list[str]:
    """Every YAML file of the config folders, as paths relative to the repository root."""
    return sorted(
        str(path.relative_to(ROOT)) for d in CONFIG_DIRS for path in (ROOT / d).glob("*.yaml")
    )


def classify_config(config: str) -> str | None:
    """None when ``ikopt validate`` calls ``config`` a run config, else what it said instead."""
    proc = ikopt(["validate", config])
    said = (proc.stdout or proc.stderr).strip()
    return None if proc.returncode == 0 and "valid run config" in said else said


def run_section(config: str) -> str:
    return f"run/{Path(config).relative_to('configs').with_suffix('')}"


# --------------------------------------------------------------------------------------------
# Flattening the written files


def identity(items: list) -> tuple[str, ...] | None:
    """The first field tuple of ``IDENTITY_FIELDS`` that names every record of ``items`` uniquely."""
    if not items or not all(isinstance(item, dict) for item in items):
        return None
    for fields in IDENTITY_FIELDS:
        if all(all(f in item for f in fields) for item in items):
            names = [":".join(str(item[f]) for f in fields) for item in items]
            if len(set(names)) == len(names):
                return fields
    return None


def scalar(value):
    """A JSON-safe scalar: non-finite floats become their name, numpy scalars Python ones."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    return value


def flatten(value, prefix: str, out: dict) -> dict:
    """Flatten nested dicts and lists into ``out`` as ``prefix/key/...`` -> scalar.

    Lists of records are keyed by their identity fields when they have some (so that a diff names
    the record), otherwise by position; every list also gets a ``#len`` entry."""
    if isinstance(value, dict):
        for key, item in value.items():
            if str(key) not in DROPPED_KEYS:
                flatten(item, f"{prefix}/{key}" if prefix else str(key), out)
    elif isinstance(value, (list, tuple)):
        out[f"{prefix}/#len"] = len(value)
        fields = identity(list(value))
        for pos, item in enumerate(value):
            name = ":".join(str(item[f]) for f in fields) if fields else str(pos)
            flatten(item, f"{prefix}/{name}", out)
    else:
        out[prefix] = scalar(value)
    return out


def read_json(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def parse_cell(text: str):
    """A CSV cell as int, float, bool, None (empty) or the text itself."""
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    for kind in (int, float):
        try:
            return scalar(kind(text))
        except ValueError:
            pass
    return text


def read_csv_rows(path: Path) -> list[dict]:
    with path.open(newline="", encoding="utf-8") as stream:
        return [{k: parse_cell(v) for k, v in row.items()} for row in csv.DictReader(stream)]


def array_fingerprint(name: str, array: np.ndarray, rows: bool, out: dict) -> None:
    """Shape, Frobenius norm and (with ``rows``) evenly spaced rows of one trajectory array."""
    out[f"{name}/shape"] = "x".join(str(n) for n in array.shape)
    out[f"{name}/norm"] = scalar(float(np.linalg.norm(array)))
    if rows and array.ndim == 2 and len(array):
        for i in np.unique(np.linspace(0, len(array) - 1, TRAJECTORY_SAMPLES).round().astype(int)):
            flatten(array[i].tolist(), f"{name}/node_{i}", out)


def trajectory_fingerprint(folder: Path) -> dict:
    """Fingerprint of the best trajectory (``trajectory.npz``) and of every optimum's arrays."""
    out: dict = {}
    path = folder / "trajectory.npz"
    if path.exists():
        with np.load(path) as data:
            for name in data.files:
                array_fingerprint(f"trajectory/{name}", data[name], name == "q", out)
    path = folder / "optima.npz"
    if path.exists():
        with np.load(path) as data:
            for name in sorted(data.files):
                array_fingerprint(f"optima/{name}", data[name], False, out)
    return out


def collect_run(folder: Path) -> dict:
    doc = read_json(folder / "result.json")
    out = flatten(doc, "", {})
    optima = doc.get("details", {}).get("optima")
    if isinstance(optima, list):
        out["n_optima"] = len(optima)
    out.update(trajectory_fingerprint(folder))
    return out


def collect_pareto(folder: Path) -> dict:
    doc = read_json(folder / "pareto.json")
    doc.pop("nondominated", None)  # the same points as ``points`` with nondominated = true
    return flatten(doc, "", {})


def collect_campaign(folder: Path) -> dict:
    return flatten(read_json(folder / "campaign.json"), "", {})


def collect_workspace(folder: Path) -> dict:
    out = flatten(read_json(folder / "workspace.json"), "", {})
    rows = read_csv_rows(folder / "lines.csv")
    out["lines/#len"] = len(rows)
    named = {f"c{r['configuration']}_{r['method']}:{r['line']}": r for r in rows}
    return flatten(named, "lines", out)


# --------------------------------------------------------------------------------------------
# Planning and taking a snapshot


def plan_runs(mode: str, log: Callable[[str], None]) -> Plan:
    plan = Plan()
    if mode == "quick":
        configs = list(QUICK_RUNS)
        plan.excluded.update(
            {run_section(c): "not in --quick" for c in all_configs() if c not in QUICK_RUNS}
        )
    else:
        configs = []
        for config in all_configs():
            said = classify_config(config)
            if said is not None:
                log(f"  {config}: not a run config ({said.splitlines()[0] if said else '?'})")
            elif mode != "full" and config in FULL_ONLY_RUNS:
                plan.excluded[run_section(config)] = f"--full only: {FULL_ONLY_RUNS[config]}"
            else:
                configs.append(config)
    for config in configs:
        args = ["run", config, "--no-figures", "--seed", "0"]
        plan.tasks.append(Task(run_section(config), args, collect_run))
    return plan


def plan_studies(mode: str) -> Plan:
    plan = Plan()
    for points in PARETO_POINTS["full"]:
        section = f"pareto/points={points}"
        if points in PARETO_POINTS[mode]:
            args = ["pareto", PARETO_CONFIG, "--no-figures", "--points", str(points)]
            plan.tasks.append(Task(section, args, collect_pareto))
        else:
            plan.excluded[section] = f"not in the {mode} mode"
    args = ["campaign", CAMPAIGN_CONFIG, "--no-figures"]
    plan.tasks.append(Task("campaign/chapter6", args, collect_campaign))
    for name, config in WORKSPACE_CONFIGS.items():
        for lines in WORKSPACE_LINES[name]["full"]:
            section = f"{name}/lines={lines}"
            if lines in WORKSPACE_LINES[name][mode]:
                args = ["workspace", config, "--no-figures", "--lines", str(lines)]
                plan.tasks.append(Task(section, args, collect_workspace))
            else:
                plan.excluded[section] = f"not in the {mode} mode"
    return plan


def run_task(task: Task, work: Path) -> tuple[dict, str | None]:
    """Run one task's command into its own folder under ``work``; (values, error or None)."""
    folder = work / task.section.replace("/", "__").replace("=", "_")
    proc = ikopt([*task.args, "--out", str(folder)])
    values: dict = {"exit_code": proc.returncode}
    if proc.returncode != 0:
        return values, (proc.stderr.strip() or proc.stdout.strip())[-2000:]
    try:
        values.update(task.collect(folder))
    except (OSError, ValueError, KeyError) as exc:
        return values, f"reading {folder}: {exc!r}"
    return values, None


def take_snapshot(mode: str, work: Path, log: Callable[[str], None]) -> dict:
    start = time.perf_counter()
    runs, studies = plan_runs(mode, log), plan_studies(mode)
    tasks = runs.tasks + studies.tasks
    meta = {
        "mode": mode,
        "commit": git_commit(),
        "ikopt": describe_ikopt(),
        "python": sys.version.split()[0],
        "created": time.strftime("%Y-%m-%d %H:%M:%S %z"),
        "excluded": {**runs.excluded, **studies.excluded},
        "wall_s": {},
        "errors": {},
    }
    sections = {}
    for k, task in enumerate(tasks, start=1):
        t0 = time.perf_counter()
        sections[task.section], error = run_task(task, work)
        meta["wall_s"][task.section] = round(time.perf_counter() - t0, 2)
        status = "ok" if error is None else "FAILED"
        log(f"[{k}/{len(tasks)}] {task.section}: {status} in {meta['wall_s'][task.section]:.1f} s")
        if error is not None:
            meta["errors"][task.section] = error
            log(f"  {error.splitlines()[-1] if error else ''}")
    meta["wall_s"]["total"] = round(time.perf_counter() - start, 2)
    return {"meta": meta, "sections": sections}


# --------------------------------------------------------------------------------------------
# Comparing two snapshots


@dataclass
class Tolerances:
    rtol: float
    atol: float
    residual_atol: float


@dataclass
class Comparison:
    failures: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    compared: int = 0


def is_residual(key: str) -> bool:
    return any(marker in part for part in key.split("/") for marker in RESIDUAL_MARKERS)


def is_info(key: str) -> bool:
    return key.split("/")[-1] in INFO_KEYS


def is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def value_difference(key: str, old, new, tol: Tolerances) -> str | None:
    """None when ``old`` and ``new`` agree, else a one-line description of the difference."""
    if is_number(old) and is_number(new):
        scale = max(abs(old), abs(new))
        atol = tol.residual_atol if is_residual(key) else tol.atol
        if abs(old - new) <= tol.rtol * scale + atol:
            return None
        rel = abs(old - new) / scale
        return f"{key}: baseline {old!r} new {new!r} (relative difference {rel:.3e})"
    if old == new and type(old) is type(new):
        return None
    return f"{key}: baseline {old!r} new {new!r}"


def compare_section(name: str, old: dict, new: dict, tol: Tolerances, result: Comparison) -> None:
    for key in sorted(old):
        full = f"{name}: {key}"
        if key not in new:
            result.failures.append(f"missing key {full} (baseline {old[key]!r})")
            continue
        result.compared += 1
        diff = value_difference(key, old[key], new[key], tol)
        if diff is not None:
            target = result.notes if is_info(key) else result.failures
            target.append(f"{name}: {diff}" + (" [information only]" if is_info(key) else ""))
    result.notes.extend(
        f"new key {name}: {key} = {new[key]!r}" for key in sorted(set(new) - set(old))
    )


def compare_snapshots(base: dict, new: dict, tol: Tolerances) -> Comparison:
    result = Comparison()
    old_sections, new_sections = base["sections"], new["sections"]
    new_excluded = new["meta"].get("excluded", {})
    old_excluded = base["meta"].get("excluded", {})
    for name in sorted(old_sections):
        if name in new_sections:
            compare_section(name, old_sections[name], new_sections[name], tol, result)
        elif name in new_excluded:
            result.notes.append(f"section {name} not compared: {new_excluded[name]}")
        else:
            result.failures.append(f"missing section {name}")
    for name in sorted(set(new_sections) - set(old_sections)):
        why = old_excluded.get(name, "absent from the baseline")
        result.notes.append(f"section {name} only in the new snapshot ({why})")
    return result


def report(result: Comparison, out: Callable[[str], None]) -> None:
    for line in result.notes:
        out(f"note: {line}")
    for line in result.failures:
        out(f"DIFF: {line}")
    out(f"{result.compared} values compared, {len(result.failures)} failures, "
        f"{len(result.notes)} notes")  # fmt: skip


# --------------------------------------------------------------------------------------------
# Command line


def parse_args(argv: Iterable[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    size = parser.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="the subset that runs in ~3 min")
    size.add_argument("--full", action="store_true", help="also the long runs and studies")
    parser.add_argument("--out", type=Path, help="write the snapshot to this JSON file")
    parser.add_argument("--compare", type=Path, help="baseline snapshot to compare against")
    parser.add_argument(
        "--snapshot", type=Path, help="compare this existing snapshot instead of taking one"
    )
    parser.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance (1e-9)")
    parser.add_argument("--atol", type=float, default=1e-15, help="absolute floor (1e-15)")
    parser.add_argument(
        "--residual-atol", type=float, default=1e-9,
        help="absolute floor of violations, tracking errors and final speeds (1e-9)",
    )  # fmt: skip
    parser.add_argument(
        "--work", type=Path, help="keep the ikopt output folders here (default: a temporary folder)"
    )
    args = parser.parse_args(argv)
    if args.snapshot and not args.compare:
        parser.error("--snapshot needs --compare")
    return args


def snapshot_from_args(args: argparse.Namespace, log: Callable[[str], None]) -> dict:
    if args.snapshot:
        return read_json(args.snapshot)
    mode = "quick" if args.quick else "full" if args.full else "default"
    if args.work:
        args.work.mkdir(parents=True, exist_ok=True)
        return take_snapshot(mode, args.work.resolve(), log)
    with tempfile.TemporaryDirectory(prefix="ikopt-snapshot-") as work:
        return take_snapshot(mode, Path(work), log)


def write_snapshot(snapshot: dict, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(snapshot, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def main(argv: Iterable[str] | None = None) -> int:
    args = parse_args(argv)

    def log(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    snapshot = snapshot_from_args(args, log)
    if args.out:
        write_snapshot(snapshot, args.out)
        log(f"snapshot written to {args.out} ({snapshot['meta']['wall_s']['total']:.0f} s)")
    failed = bool(snapshot["meta"]["errors"])
    if args.compare:
        tol = Tolerances(args.rtol, args.atol, args.residual_atol)
        result = compare_snapshots(read_json(args.compare), snapshot, tol)
        report(result, print)
        failed = failed or bool(result.failures)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
