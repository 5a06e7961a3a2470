"""Mutation testing of the numerical core with mutmut, one module at a time.

Each module of :data:`MODULES` is its source files and the fast test files that exercise them
(the default selection, ``-m 'not slow'``). For every module this script copies the source tree
into a scratch folder (the work tree is never written into), writes the module's mutmut settings
into that copy's ``pyproject.toml`` (the ``[tool.mutmut]`` section of the repository with
``only_mutate`` and the test files of the module), runs ``mutmut run`` there and reads back every
mutant's status. Mutants listed in ``tests/mutation_equivalents.txt`` (name, then the reason)
are counted as equivalent. The table by module goes into ``docs/mutation-testing.md`` and the
counts of every module run so far into ``scripts/bench/mutation_results.json`` (a module not run this
time keeps its last row).

    python -m scripts.bench.mutation                      # every module (hours on 2 cores)
    python -m scripts.bench.mutation costs constraints    # some modules
    python -m scripts.bench.mutation --ci                 # the fixed CI sample: fails on a survivor
    python -m scripts.bench.mutation --list               # the modules and their test files
    python -m scripts.bench.mutation --rerun costs        # costs' survivors again, on the current tests
    python -m scripts.bench.mutation --resume costs       # an interrupted costs run continued

Score = (killed + timeout) / (mutants - equivalent); mutants no selected test reaches ("no
tests") count as not killed. Exit status 1 when a module scores below ``--target`` (90 %) or,
with ``--ci``, when a sampled mutant survives.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from fnmatch import fnmatch
from pathlib import Path

from scripts.report import ROOT, commit, machine, write_section

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

EQUIVALENTS = ROOT / "tests" / "mutation_equivalents.txt"
RESULTS = ROOT / "scripts" / "bench" / "mutation_results.json"
COPY = ("ikopt", "tests", "problems", "configs", "examples", "pyproject.toml")


@dataclass(frozen=True)
class Module:
    """Source files to mutate (globs relative to the root) and the test files run on them;
    ``sample``: when not empty, only the mutants whose names match these patterns (a fixed
    sample of a module too large to run whole, said so in the table); ``note``: how the table
    describes a sample that is not a list of functions (:func:`every_fifth`)."""

    sources: tuple[str, ...]
    tests: tuple[str, ...]
    sample: tuple[str, ...] = ()
    note: str = ""


def every_fifth(module: str) -> tuple[str, ...]:
    """A deterministic sample of a module: every mutant whose number ends in 0 or 5 (a fifth of
    each function's mutants, so that every function of the module is sampled)."""
    return (f"{module}.*__mutmut_*0", f"{module}.*__mutmut_*5")


def every_tenth(module: str) -> tuple[str, ...]:
    """As :func:`every_fifth`, every mutant whose number ends in 0 (a tenth of each function's
    mutants; for modules whose tests build a solved plan per mutant)."""
    return (f"{module}.*__mutmut_*0",)


#: The evaluation's functions sampled (every fifth mutant of each). The mutants of evaluate,
#: continuity, clearance_report, timing_summary, boundary_violations, velocity_bound,
#: joint_steps and reference_between run most of the evaluation's tests (minutes per mutant on
#: the loaded 2-core machine, the first run judged 17 of evaluate's 24 sampled mutants in 45
#: min): they are left for a run on a free machine.
EVALUATION_SAMPLE = ("xǁJointTrajectoryǁfrom_positions", "x_check_uniform", "xǁEvaluationǁsummary",
                     "x_electrical_summary", "xǁContinuityǁok", "xǁContinuityǁmessage",
                     "xǁContinuityǁsummary", "x_path_parameter_spline")

#: How the table names those samples.
FIFTH = "sample: every mutant numbered 5 k, a fifth of each function's"
TENTH = "sample: every mutant numbered 10 k, a tenth of each function's"


MODULES: dict[str, Module] = {
    "costs": Module(("ikopt/costs/base.py", "ikopt/costs/kinetic_energy.py",
                     "ikopt/costs/squared_torque.py", "ikopt/costs/positive_work.py",
                     "ikopt/costs/copper_losses.py"),
                    ("tests/test_costs.py", "tests/test_actuators.py")),
    "motor-costs": Module(("ikopt/costs/motor.py", "ikopt/costs/electrical_energy.py"),
                          ("tests/test_costs.py", "tests/test_actuators.py")),
    "constraints": Module(("ikopt/constraints/*",),
                          ("tests/test_constraints.py", "tests/test_actuators.py",
                           "tests/test_obstacles.py")),
    "rotation": Module(("ikopt/task/rotation.py",),
                       ("tests/test_rotation.py", "tests/test_spatial_tasks.py")),
    "evaluation": Module(("ikopt/evaluation.py",),
                         ("tests/test_evaluation.py", "tests/test_obstacles.py",
                          "tests/test_actuators.py"),
                         tuple(f"ikopt.evaluation.{f}__mutmut_*{d}" for f in EVALUATION_SAMPLE
                               for d in "05"),
                         "sample: every mutant numbered 5 k of " + ", ".join(
                             f"`{f.lstrip('x_').replace('ǁ', '.').strip('.')}`"
                             for f in EVALUATION_SAMPLE)),
    "export": Module(("ikopt/results/export.py",),
                     ("tests/test_export.py", "tests/test_obstacles.py"),
                     every_tenth("ikopt.results.export"), TENTH),
    "workspace": Module(("ikopt/studies/workspace.py",), ("tests/test_workspace.py",),
                        tuple(f"ikopt.studies.workspace.x_{f}__mutmut_*" for f in (
                            "fibonacci_sphere", "line_directions", "rule_counts",
                            "reached_area", "reached_volume"))),
    "tasks": Module(("ikopt/task/base.py", "ikopt/task/orientation.py", "ikopt/task/planar_task.py",
                     "ikopt/task/pose_task.py", "ikopt/task/position_axis_task.py",
                     "ikopt/task/position_task.py", "ikopt/task/profile.py",
                     "ikopt/task/projection.py", "ikopt/task/trajectory.py",
                     "ikopt/task/waypoints.py"),
                    ("tests/test_spatial_tasks.py", "tests/test_trajectory.py",
                     "tests/test_waypoints.py", "tests/test_projection.py"),
                    every_fifth("ikopt.task"), FIFTH),
    "model": Module(("ikopt/model/*",),
                    ("tests/test_symbolic.py", "tests/test_actuators.py", "tests/test_batch.py",
                     "tests/test_cache.py", "tests/test_floating.py")),
    "transcription": Module(("ikopt/transcription/*",),
                            ("tests/test_transcription.py", "tests/test_spline.py",
                             "tests/test_final_condition.py")),
    "planners": Module(("ikopt/planners/*",),
                       ("tests/test_ibgkp.py", "tests/test_variational.py",
                        "tests/test_planner_local.py")),
    "studies": Module(("ikopt/studies/pareto.py", "ikopt/studies/campaign.py",
                       "ikopt/studies/correlation.py"),
                      ("tests/test_pareto.py", "tests/test_campaign.py",
                       "tests/test_correlation.py")),
}  # fmt: skip

#: The CI sample: every mutant of three functions of the rotation numerics (the right Jacobian
#: of exp3, exp3 and vee), tested by tests/test_rotation.py alone: 156 mutants (65 + 70 + 21),
#: 56 s of CPU time (user + system, /usr/bin/time) for the whole run, within 2 minutes on one
#: free core (with the symbolic exp3 too, 244 mutants took 247 s wall on the shared machine).
#: Any survivor not listed as equivalent fails it.
CI_MODULE = Module(("ikopt/task/rotation.py",), ("tests/test_rotation.py",))
CI_SAMPLE = ("ikopt.task.rotation.x_right_jacobian__mutmut_*", "ikopt.task.rotation.x_exp3__mutmut_*",
             "ikopt.task.rotation.x_vee__mutmut_*")


def mutmut_section(module: Module) -> str:
    """The ``[tool.mutmut]`` section of the repository with this module's files and tests."""
    base = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    cfg = dict(base.get("tool", {}).get("mutmut", {}))
    cfg["only_mutate"] = list(module.sources)
    cfg["pytest_add_cli_args_test_selection"] = list(module.tests)
    lines = ["[tool.mutmut]"] + [f"{k} = {json.dumps(v)}" for k, v in cfg.items()]
    return "\n".join(lines) + "\n"


def prepare(name: str, module: Module, work: Path) -> Path:
    """A scratch copy of the tree for one module, its pyproject holding the module's section."""
    scratch = work / name
    if scratch.exists():
        shutil.rmtree(scratch)
    scratch.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for item in COPY:
        src = ROOT / item
        if src.is_dir():
            shutil.copytree(src, scratch / item, ignore=ignore)
        else:
            shutil.copy2(src, scratch / item)
    configure(scratch, module)
    return scratch


def configure(scratch: Path, module: Module) -> None:
    """The scratch copy's ``pyproject.toml`` with the repository's ``[tool.mutmut]`` section
    for this module (again on a rerun or a resume: a changed timeout reclassifies timeouts)."""
    shutil.copy2(ROOT / "pyproject.toml", scratch / "pyproject.toml")
    text = (scratch / "pyproject.toml").read_text(encoding="utf-8")
    text = re.sub(r"\n\[tool\.mutmut\]\n(?:(?!\n\[).)*", "\n", text, flags=re.S)
    (scratch / "pyproject.toml").write_text(text.rstrip() + "\n\n" + mutmut_section(module),
                                            encoding="utf-8")  # fmt: skip


def refresh_tests(scratch: Path) -> None:
    """The current tests copied into a kept scratch copy."""
    shutil.copytree(ROOT / "tests", scratch / "tests", dirs_exist_ok=True,
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))  # fmt: skip


def mutmut_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["OPENBLAS_NUM_THREADS"] = "1"
    return env


def mutmut(scratch: Path, *args: str, log: Path | None = None) -> subprocess.CompletedProcess:
    exe = [sys.executable, "-m", "mutmut", *args]
    if log is None:
        return subprocess.run(exe, cwd=scratch, env=mutmut_env(), capture_output=True, text=True)
    with log.open("w", encoding="utf-8") as out:
        return subprocess.run(exe, cwd=scratch, env=mutmut_env(), stdout=out,
                              stderr=subprocess.STDOUT, text=True)  # fmt: skip


def statuses(scratch: Path) -> dict[str, str]:
    """Every mutant's status (killed, survived, timeout, no tests, ...) from ``mutmut results``."""
    out = mutmut(scratch, "results", "--all", "true").stdout
    found = {}
    for line in out.splitlines():
        name, sep, status = line.strip().rpartition(": ")
        if sep and "__mutmut_" in name:
            found[name] = status
    return found


def equivalents() -> dict[str, str]:
    """Listed equivalent mutants: name -> reason (``name  # reason`` per line)."""
    out = {}
    if EQUIVALENTS.exists():
        for line in EQUIVALENTS.read_text(encoding="utf-8").splitlines():
            name, _, reason = line.partition("#")
            if name.strip():
                out[name.strip()] = reason.strip()
    return out


@dataclass
class Row:
    module: str
    mutants: int
    killed: int
    survived: int
    no_tests: int
    timeout: int
    equivalent: int
    score: float  # [%]
    seconds: float
    survivors: list[str]  # not killed and not listed as equivalent: "name: status"
    not_killed: list[str]  # every mutant not killed, equivalents too: "name: status"

    @staticmethod
    def of(name: str, found: dict[str, str], equiv: dict[str, str], seconds: float) -> Row:
        count = {}
        survivors = []
        not_killed = sorted(f"{m}: {v}" for m, v in found.items() if v != "killed")
        for mutant, status in found.items():
            key = "equivalent" if mutant in equiv and status != "killed" else status
            count[key] = count.get(key, 0) + 1
            if key in ("survived", "no tests", "suspicious"):
                survivors.append(f"{mutant}: {status}")
        killed, timeout = count.get("killed", 0), count.get("timeout", 0)
        eq = count.get("equivalent", 0)
        scored = len(found) - eq
        score = 100.0 * (killed + timeout) / scored if scored else 100.0
        return Row(name, len(found), killed, count.get("survived", 0) + count.get("suspicious", 0),
                   count.get("no tests", 0), timeout, eq, round(score, 1), round(seconds),
                   sorted(survivors), not_killed)  # fmt: skip


def run_module(name: str, work: Path, jobs: int, last: dict | None = None,
               module: Module | None = None, names: list[str] | None = None,
               resume: bool = False) -> Row:
    """One module's mutmut run in a fresh scratch copy (``names``: only the mutants matching
    these patterns). With ``last`` (the module's row of the previous run, whose scratch copy is
    kept): only the mutants that run did not kill, on the current tests copied in; the others
    keep their verdict (killed: tests are added to, not weakened), and the time adds up. With
    ``resume``: an interrupted run continued in its kept scratch copy, on the current tests and
    settings: the mutants it had not killed (not checked yet, survived, timeout, no tests) are
    run, the killed keep their verdict (mutmut itself would test again every mutant of a
    function that an edited test file reaches); the time adds up over the invocations
    (``seconds.txt`` in the copy)."""
    module = module or MODULES[name]
    scratch = work / name
    before, earlier = 0.0, None
    kept = (scratch / "mutants").is_dir()
    spent = scratch / "seconds.txt"
    if last is not None and kept:
        earlier = dict(s.rsplit(": ", 1) for s in last["not_killed"])
        names, before = list(earlier), last["seconds"]
    elif resume and kept:
        earlier = {m: v for m, v in statuses(scratch).items() if v != "killed"
                   and (not module.sample or any(fnmatch(m, p) for p in module.sample))}
        names = list(earlier)
        before = float(spent.read_text(encoding="utf-8")) if spent.exists() else 0.0
    else:
        scratch = prepare(name, module, work)
        names = names or list(module.sample) or None
    if earlier is not None:
        refresh_tests(scratch)
        configure(scratch, module)
    start = time.perf_counter()
    if names != []:
        log = "rerun.log" if last is not None else "resume.log" if resume else "run.log"
        mutmut(scratch, "run", "--max-children", str(jobs), *(names or ()), log=scratch / log)
    seconds = before + time.perf_counter() - start
    if last is None and module is MODULES.get(name):
        spent.write_text(f"{seconds:.1f}\n", encoding="utf-8")
    found = statuses(scratch)
    if earlier is not None:  # mutmut marks "not checked" what the changed tests reach
        found = {m: v if m in earlier else "killed" for m, v in found.items()}
    elif names:
        found = {m: v for m, v in found.items() if any(fnmatch(m, p) for p in names)}
    if module.sample:
        found = {m: v for m, v in found.items() if any(fnmatch(m, p) for p in module.sample)}
    if not found:
        raise SystemExit(f"{name}: mutmut produced no results; see {scratch / 'run.log'}")
    return Row.of(name, found, equivalents(), seconds)


def retabulate(name: str, work: Path, last: dict) -> Row:
    """A module's row again from its last verdicts (``last``, the module's row, and the names
    of its mutants in the kept scratch copy), restricted to the module's current ``sample``
    and with the current list of equivalents; no mutant is run. A mutant of the sample that the
    last run had not checked yet refuses the row (it would count as not killed)."""
    module = MODULES[name]
    scratch = work / name
    if not (scratch / "mutants").is_dir():
        raise SystemExit(f"{name}: no kept scratch copy in {scratch}: run the module first")
    verdict = dict(s.rsplit(": ", 1) for s in last["not_killed"])
    found = {m: verdict.get(m, "killed") for m in statuses(scratch)
             if not module.sample or any(fnmatch(m, p) for p in module.sample)}
    unchecked = sorted(m for m, v in found.items() if v == "not checked")
    if unchecked:
        raise SystemExit(f"{name}: {len(unchecked)} mutants of the sample not checked yet, "
                         f"for example {unchecked[0]}: --resume the module")  # fmt: skip
    return Row.of(name, found, equivalents(), last["seconds"])


def table(rows: dict[str, dict]) -> str:
    head = ("| module | source files | test files | mutants | killed | survived | no tests | "
            "timeout | equivalent | score | time [s] |\n"
            "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")  # fmt: skip
    body = []
    for name in MODULES:
        r = rows.get(name)
        m = MODULES[name]
        files = ", ".join(f"`{s}`" for s in m.sources)
        if m.note:
            files += f" ({m.note})"
        elif m.sample:
            picked = ", ".join(f"`{p.split('.x_')[-1].split('__mutmut_')[0]}`" for p in m.sample)
            files += f" (fixed sample: every mutant of {picked})"
        tests = ", ".join(f"`{Path(t).name}`" for t in m.tests)
        if r is None:
            body.append(f"| {name} | {files} | {tests} | not run | | | | | | | |")
            continue
        body.append(f"| {name} | {files} | {tests} | {r['mutants']} | {r['killed']} | "
                    f"{r['survived']} | {r['no_tests']} | {r['timeout']} | {r['equivalent']} | "
                    f"{r['score']:.1f} % | {r['seconds']} |")  # fmt: skip
    return head + "\n" + "\n".join(body)


def parse(argv: list[str] | None) -> argparse.Namespace:
    """The command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("modules", nargs="*", help=f"modules to run (default: all of {list(MODULES)})")
    ap.add_argument("--ci", action="store_true", help="the fixed CI sample; no report")
    ap.add_argument("--list", action="store_true", help="print the modules and exit")
    ap.add_argument("--rerun", action="store_true",
                    help="only the mutants a module's last run did not kill, on the current tests")
    ap.add_argument("--resume", action="store_true",
                    help="continue an interrupted run of the modules in their kept scratch copies")
    ap.add_argument("--retabulate", action="store_true",
                    help="the modules' rows again from their last verdicts, on their current "
                    "sample and equivalents, without running a mutant")  # fmt: skip
    ap.add_argument("--jobs", type=int, default=1, help="mutants tested at once (default 1)")
    ap.add_argument("--target", type=float, default=90.0, help="lowest score [%%] that passes")
    ap.add_argument("--work", type=Path, default=Path("/tmp/ikopt-mutation"),
                    help="scratch folder (one copy of the tree per module)")  # fmt: skip
    return ap.parse_args(argv)


def run_ci(args: argparse.Namespace) -> int:
    """The fixed CI sample: 0 when every mutant is killed or equivalent."""
    row = run_module("ci", args.work, args.jobs, module=CI_MODULE, names=list(CI_SAMPLE))
    print(f"CI sample: {row.mutants} mutants, {row.killed} killed, {row.survived} survived, "
          f"{row.equivalent} equivalent: {row.score:.1f} % in {row.seconds} s")  # fmt: skip
    for s in row.survivors:
        print(f"  {s}")
    return 1 if row.survivors else 0


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    if args.list:
        for name, m in MODULES.items():
            print(f"{name}: {' '.join(m.sources)} <- {' '.join(m.tests)}")
        return 0
    if args.ci:
        return run_ci(args)
    chosen = args.modules or list(MODULES)
    unknown = [m for m in chosen if m not in MODULES]
    if unknown:
        print(f"command line: modules = {unknown}: unknown (one of {list(MODULES)})",
              file=sys.stderr)  # fmt: skip
        return 2
    rows = json.loads(RESULTS.read_text(encoding="utf-8")) if RESULTS.exists() else {}
    failed = []
    for name in chosen:
        last = rows.get(name) if args.rerun else None
        if args.retabulate:
            if name not in rows:
                raise SystemExit(f"{name}: no row in {RESULTS.name} to tabulate again")
            row = retabulate(name, args.work, rows[name])
        else:
            row = run_module(name, args.work, args.jobs, last, resume=args.resume)
        print(f"{name}: {row.mutants} mutants, {row.killed} killed, {row.survived} survived, "
              f"{row.no_tests} no tests, {row.timeout} timeout, {row.equivalent} equivalent: "
              f"{row.score:.1f} % in {row.seconds} s", flush=True)  # fmt: skip
        for s in row.survivors:
            print(f"  {s}")
        if row.score < args.target:
            failed.append(name)
        # read again: another run may have written its module meanwhile
        rows = json.loads(RESULTS.read_text(encoding="utf-8")) if RESULTS.exists() else {}
        rows[name] = asdict(row)
        RESULTS.write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    if chosen:
        body = (f"Generated by `python -m scripts.bench.mutation` (mutmut) at commit {commit()} on "
                f"{machine()}.\n\n{table(rows)}")  # fmt: skip
        write_section(ROOT / "docs" / "mutation-testing.md", "mutation-table", body)
    if failed:
        print(f"below target or with survivors: {failed}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
