"""The ``ikopt`` command: ``run``, ``pareto``, ``campaign``, ``workspace``, ``validate``,
``info``, ``view``, ``export``, ``simulate``, ``configs`` and ``examples``.

Exit statuses: 0 success; 2 bad input (one line on stderr naming the file or argument, the key
and the value; nothing written), an output path refused or a file-system error (one line naming
the path); 3 the planner returned a non-success status (infeasible, singular, failed, iteration
limit), the result folder is written all the same; 1 an internal error (a bug: please report it
with the traceback); 130 interrupted (Ctrl-C, SIGINT), 143 terminated (SIGTERM), 129 hung up
(SIGHUP): the staging folder removed, an older output left as it was.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import signal
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from ikopt.errors import ConfigError, IkoptError, one_line
from ikopt.results import commands as result_commands
from ikopt.simulation import commands as simulation_commands

EXIT_SUCCESS = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_NOT_SOLVED = 3
EXIT_INTERRUPTED = 130
#: The signals handled like Ctrl-C; the exit status is 128 + the signal's number.
SIGNALS = (signal.SIGTERM, signal.SIGHUP)


DESCRIPTION = (
    "Energy-optimal motion planning for redundant robot arms: solve a problem (run), trace a "
    "Pareto front (pareto), run the local methods over a problem set (campaign) or a workspace "
    "study (workspace), check a config (validate), describe a robot (info), open or export a "
    "result (view, export), replay it in MuJoCo (simulate), list the shipped configs (configs) "
    "and examples (examples)."
)
EPILOG = """\
CONFIG arguments take a file or the name of a shipped config or problem (ikopt configs lists
them, e.g. ikopt run quickstart).

exit statuses:
  0    success
  1    internal error (a bug: the traceback is printed; please report it), or with
       export --strict a violated check
  2    bad input: one line on stderr naming the file or argument, the key and the value;
       nothing written; or an output path refused (not ikopt's output of that kind:
       --overwrite), or a file-system error (one line naming the path)
  3    run: the planner returned a non-success status (infeasible, singular, failed,
       iteration limit); the result folder is written all the same
  129  hung up (SIGHUP): the staging folder removed, an older output left as it was.
  130  interrupted (Ctrl-C, SIGINT): likewise.
  143  terminated (SIGTERM): likewise.
"""


class ProgressBar:
    """Progress on stderr: a one-line bar redrawn in place on a terminal (or with
    ``--progress``), otherwise one line per tenth of the work done (for logs and CI)."""

    def __init__(self, label: str, enabled: bool) -> None:
        self.label, self.bar, self.start = label, enabled, time.perf_counter()
        self.tenths = -1

    def __call__(self, done: int, total: int) -> None:
        if total <= 0:
            return
        if not self.bar:
            self._line(done, total)
            return
        width = 30
        filled = int(width * done / total)
        elapsed = time.perf_counter() - self.start
        sys.stderr.write(
            f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} {elapsed:5.1f}s"
        )
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    def _line(self, done: int, total: int) -> None:
        tenths = min(10, 10 * done // total)
        if tenths <= self.tenths:
            return
        self.tenths = tenths
        elapsed = time.perf_counter() - self.start
        sys.stderr.write(f"{self.label}: {done}/{total} done ({100 * done // total}%) "
                         f"in {elapsed:.1f} s\n")  # fmt: skip
        sys.stderr.flush()


CONFIG_HELP = "a config file, or a shipped config's name (ikopt configs lists them)"
PROGRESS_HELP = ("draw the progress bar even when stderr is not a terminal (there, by default, "
                 "one progress line per tenth of the work)")  # fmt: skip


def _parser() -> argparse.ArgumentParser:
    from ikopt import __version__

    parser = argparse.ArgumentParser(
        prog="ikopt", description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    parser.add_argument("--version", action="version", version=f"ikopt {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    parser.add_argument(
        "--plugin", action="append", default=[], metavar="MODULE",
        help="import MODULE first (repeatable): its register_task_space, register_planner, "
        "register_local_method or register_cost calls make its names usable in the YAML files",
    )  # fmt: skip
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    run = sub.add_parser("run", help="solve a run config and write its result folder")
    run.add_argument("config", type=Path, metavar="CONFIG", help=CONFIG_HELP)
    run.add_argument("--out", type=Path, default=None, help="result folder (overrides the config)")
    _overwrite_argument(run)
    run.add_argument("--seed", type=int, default=None, help="random seed (overrides the config)")
    run.add_argument("--no-figures", action="store_true", help="skip the figures")
    run.add_argument("--no-view", action="store_true", help="skip the 3-D view (view.html)")
    run.add_argument("--progress", action="store_true", help=PROGRESS_HELP)
    run.add_argument(
        "--scheduler", default=None, metavar="ADDRESS",
        help="run IBGKP's multi-start on the Dask scheduler at ADDRESS (tcp://HOST:PORT)",
    )  # fmt: skip
    par = sub.add_parser("pareto", help="trace a bi-objective Pareto front (epsilon-constraint)")
    par.add_argument("config", type=Path, metavar="CONFIG", help=CONFIG_HELP)
    par.add_argument("--out", type=Path, default=None, help="result folder (overrides the config)")
    _overwrite_argument(par)
    par.add_argument("--seed", type=int, default=None, help="random seed (overrides the config)")
    par.add_argument("--points", type=int, default=None,
                     help="levels per direction k (overrides the config)")  # fmt: skip
    par.add_argument("--no-figures", action="store_true", help="skip the figures")
    par.add_argument("--progress", action="store_true", help=PROGRESS_HELP)
    _execution_arguments(par)
    _study_parser(sub, "front", "trace the energy against cycle-time front (free timing)")
    _study_parser(sub, "campaign", "run local methods over a problem set (chapter 6)")
    ws = sub.add_parser(
        "workspace", help="straight-path workspace study and index statistics (chapter 5)"
    )
    ws.add_argument("config", type=Path, metavar="CONFIG", help=CONFIG_HELP)
    ws.add_argument("--out", type=Path, default=None, help="result folder (overrides the config)")
    _overwrite_argument(ws)
    ws.add_argument("--no-figures", action="store_true", help="skip the figures")
    ws.add_argument(
        "--lines", type=int, default=None, help="number of directions D (overrides the config)"
    )
    ws.add_argument("--progress", action="store_true", help=PROGRESS_HELP)
    _execution_arguments(ws)
    val = sub.add_parser("validate", help="check a problem or run config without solving")
    val.add_argument("config", type=Path, metavar="CONFIG",
                     help="a problem or config file, or a shipped one's name")  # fmt: skip
    info = sub.add_parser("info", help="describe a robot: joints, limits, masses, backend")
    info.add_argument(
        "robot",
        help="the robot, as a problem's robot key takes it: a built-in or example-robot-data "
        "name (planar3r, panda, ...), a URDF file (with --ee-frame), a robot or chain YAML, or a "
        "problem or config YAML (its robot)",
    )
    info.add_argument("--ee-frame", default=None, help="end-effector frame of a URDF robot")
    info.add_argument("--task-space", default="xyz", choices=("xy", "xyz"),
                      help="default task space of a URDF robot")  # fmt: skip
    result_commands.add_parsers(sub)
    simulation_commands.add_parser(sub)
    _shipped_parsers(sub)
    _describe(sub)
    return parser


def _describe(sub) -> None:
    """Each command's --help opens with its one-line summary, as a sentence (nested commands
    too)."""
    for action in sub._choices_actions:
        command = sub.choices[action.dest]
        command.description = command.description or action.help[0].upper() + action.help[1:] + "."
        for inner in command._actions:
            if isinstance(inner, argparse._SubParsersAction):
                _describe(inner)


def _shipped_parsers(sub) -> None:
    """``ikopt configs`` and ``ikopt examples`` (the files shipped in the package)."""
    sub.add_parser("configs", help="list the shipped configs and problems, by the name that "
                   "CONFIG arguments take")  # fmt: skip
    ex = sub.add_parser("examples", help="list the shipped example scripts, or copy one out")
    ex_sub = ex.add_subparsers(dest="action", metavar="ACTION")
    ex_sub.add_parser("list", help="list the examples (the default)")
    copy = ex_sub.add_parser("copy", help="copy an example into a folder (never replacing a file)")
    copy.add_argument("name", metavar="NAME", help="the example's name (ikopt examples lists them)")
    copy.add_argument("dir", metavar="DIR", nargs="?", type=Path, default=Path("."),
                      help="the folder to copy it into, made when missing (default: the current "
                      "folder)")  # fmt: skip


def cmd_configs(args) -> int:
    from ikopt import shipped

    for kind, label in (("configs", "run and study configs"), ("problems", "problems")):
        print(f"{label} (ikopt run/pareto/campaign/workspace/validate NAME):"
              if kind == "configs" else f"{label} (ikopt validate NAME; problem: NAME in a config):")  # fmt: skip
        for name in shipped.names(kind):
            print(f"  {name}")
    return EXIT_SUCCESS


def cmd_examples(args) -> int:
    from ikopt import shipped

    if args.action == "copy":
        target = shipped.copy_example(args.name, args.dir)
        print(f"copied to {target}; run it with: python {target}")
        return EXIT_SUCCESS
    names = shipped.example_names()
    width = max(len(n) for n in names)
    for name in names:
        print(f"{name:<{width}}  {shipped.example_summary(name)}")
    print("copy one with: ikopt examples copy NAME [DIR]")
    return EXIT_SUCCESS


def _study_parser(sub, name: str, help_: str) -> argparse.ArgumentParser:
    """The subcommand ``name`` of a study with no options of its own: CONFIG, ``--out``,
    ``--overwrite``, ``--no-figures``, ``--progress`` and the execution arguments."""
    par = sub.add_parser(name, help=help_)
    par.add_argument("config", type=Path, metavar="CONFIG", help=CONFIG_HELP)
    par.add_argument("--out", type=Path, default=None, help="result folder (overrides the config)")
    _overwrite_argument(par)
    par.add_argument("--no-figures", action="store_true", help="skip the figures")
    par.add_argument("--progress", action="store_true", help=PROGRESS_HELP)
    _execution_arguments(par)
    return par


def _overwrite_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--overwrite", action="store_true",
        help="replace an existing --out folder that is not an older output of this command "
        "(never a file, an input's folder, the working or home folder)",
    )  # fmt: skip


def _inputs(config: Path, *problems, robots=(), settings=None) -> tuple[Path, ...]:
    """The files a command reads, which no output may replace: the config, each problem's file
    and robot file, the planner settings' files (a replayed trajectory, a KI file)."""
    import dataclasses

    found = [config]
    for p in problems:
        found += [p.source, p.robot.source]
    found += [r.source for r in robots]
    if dataclasses.is_dataclass(settings):
        found += [getattr(settings, f.name) for f in dataclasses.fields(settings)]
    return tuple(Path(p) for p in found
                 if isinstance(p, (str, Path)) and str(p) and Path(p).exists())  # fmt: skip


def _check_out(out_dir: Path, kind: str, args, inputs: tuple[Path, ...]) -> None:
    """Refuse (exit 2) an output path this command may not write, before any work is done."""
    from ikopt.files import check_target

    check_target(out_dir, kind, getattr(args, "overwrite", False), inputs)


def _execution_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scheduler", default=None, metavar="ADDRESS",
        help="run the tasks on the Dask scheduler at ADDRESS (tcp://HOST:PORT)",
    )  # fmt: skip
    parser.add_argument(
        "--resume", action="store_true",
        help="keep the finished tasks stored in the output folder and run only the others",
    )  # fmt: skip


def _open_executor(spec):
    """The study's executor; a Dask one prints its dashboard's address."""
    from ikopt.execution import make_executor

    executor = make_executor(spec)
    link = executor.dashboard_link
    if link:
        print(f"dask: {spec.address}, {executor.workers} worker threads, dashboard {link}",
              file=sys.stderr)  # fmt: skip
    return executor


def _task_counts(timings: dict) -> str:
    return (f"tasks: {timings['tasks']} total, {timings['reused']} from an earlier run, "
            f"{timings['computed']} computed")  # fmt: skip


def cmd_front(args) -> int:
    from ikopt.config.timing_front import load_timing_front
    from ikopt.report.timing_front import write_timing_front
    from ikopt.studies.timing_front import expected_keys, open_store, timing_front

    cfg = load_timing_front(args.config, out_dir=args.out, scheduler=args.scheduler)
    _check_out(cfg.out_dir, "timing_front", args, _inputs(args.config, cfg.context.problem))
    keys = expected_keys(cfg.context.objectives, cfg.points,
                         cfg.bisections if cfg.search is not None else None,
                         cfg.minimum_time_from is not None)  # fmt: skip
    store = open_store(cfg.out_dir, cfg.context, keys, args.resume, args.overwrite,
                       **cfg.options())  # fmt: skip
    bar = ProgressBar("front", sys.stderr.isatty() or args.progress)
    with _open_executor(cfg.executor) as executor:
        front = timing_front(
            cfg.context, cfg.points, cfg.max_factor, minimum_duration=cfg.minimum,
            search=cfg.search, bisections=cfg.bisections, seed_intervals=cfg.seed_intervals,
            minimum_time_from=cfg.minimum_time_from,
            executor=executor, store=store, progress=bar,
        )  # fmt: skip
    out = write_timing_front(cfg.out_dir, front, cfg, cfg.figures and not args.no_figures, store,
                             args.overwrite)  # fmt: skip
    bad = sum(not p["feasible"] for p in front.points.values())
    print(f"{cfg.context.problem.name}: T_min {front.minimum_duration:.4g} s "
          f"({front.minimum_source}); {len(front.points)} plans over {len(front.durations)} "
          f"durations ({bad} infeasible or failed)")  # fmt: skip
    print(_task_counts(front.timings))
    print(f"  written to {out}/ in {front.timings['wall_s']:.1f} s")
    return 0


def cmd_run(args) -> int:
    from ikopt.config.loader import load_run
    from ikopt.planners import make_planner
    from ikopt.report.writer import write_result

    run = load_run(args.config, out_dir=args.out, seed=args.seed, scheduler=args.scheduler)
    inputs_used = _inputs(args.config, run.problem, settings=run.settings)
    _check_out(run.out_dir, "run", args, inputs_used)
    bar = ProgressBar(run.planner, sys.stderr.isatty() or args.progress)
    start = time.perf_counter()
    with contextlib.ExitStack() as stack:
        executor = None if run.executor is None else stack.enter_context(
            _open_executor(run.executor))  # fmt: skip
        planner = make_planner(run.planner, run.settings, seed=run.seed, executor=executor)
        result = planner.solve(run.problem, progress=bar)
        described = None if executor is None else executor.describe()
    result.timings.setdefault("total", time.perf_counter() - start)
    inputs = {"config": str(args.config), "seed": run.seed, "planner": run.planner,
              "settings": _settings_dict(run.settings)}  # fmt: skip
    if described is not None:
        inputs["executor"] = described
    out = write_result(
        run.out_dir, result, run.problem, inputs, run.figures and not args.no_figures,
        with_view=not args.no_view, overwrite=args.overwrite, protect=inputs_used,
    )  # fmt: skip
    s = result.evaluation.summary()
    print(f"{run.problem.name}: {result.planner} {result.status.value} - {result.message}")
    print(
        f"  objective {s['objective']:.6g}  kinetic-energy integral {s['kinetic_energy_integral_Js']:.6g} J s"
        f"  torque integral {s['torque_integral_N2m2s']:.6g} N^2 m^2 s"
    )
    print(f"  max tracking error {s['max_tracking_error_m']:.3g} m  "
          f"max limit violation {s['max_limit_violation']:.3g}")  # fmt: skip
    if "electrical" in s:
        e = s["electrical"]
        print(f"  electrical energy {e['electrical_energy_J']:.6g} J (no regeneration "
              f"{e['electrical_energy_no_regeneration_J']:.6g} J, full "
              f"{e['electrical_energy_full_regeneration_J']:.6g} J)  peak current "
              f"{e['peak_current_A']:.3g} A  peak voltage {e['peak_voltage_V']:.3g} V")  # fmt: skip
    if "timing" in s:  # free timing: where on the path each node is was optimised
        tm = s["timing"]
        print(f"  free timing: T {tm['duration_s']:g} s, s from 0 to {tm['s'][-1]:.6g} "
              f"{tm['units']['s']}, peak ds/dt {tm['peak_rate']:.4g} {tm['units']['rate']}")  # fmt: skip
    print(f"  written to {out}/ in {result.timings['total']:.2f} s")
    return EXIT_SUCCESS if result.success else EXIT_NOT_SOLVED


def _settings_dict(settings) -> dict:
    import dataclasses

    if dataclasses.is_dataclass(settings):
        return {
            k: (str(v) if isinstance(v, Path) else v)
            for k, v in dataclasses.asdict(settings).items()
        }
    return {}


def cmd_pareto(args) -> int:
    import os

    import numpy as np

    from ikopt.config.loader import load_pareto
    from ikopt.report.pareto import write_pareto
    from ikopt.studies.pareto import IbgkpBiObjective, ParetoMethod, open_store, pareto_front

    cfg = load_pareto(args.config, out_dir=args.out, seed=args.seed, points=args.points,
                      scheduler=args.scheduler)  # fmt: skip
    _check_out(cfg.out_dir, "pareto", args, _inputs(args.config, cfg.problem))
    bar = ProgressBar("pareto", sys.stderr.isatty() or args.progress)
    start = time.perf_counter()
    problem = IbgkpBiObjective(cfg.problem, cfg.objectives, cfg.settings, seed=cfg.seed)
    with _open_executor(cfg.executor) as executor:
        # the records' folder is made once the executor is reached (an unreachable
        # scheduler leaves nothing behind)
        store = open_store(cfg, args.resume, args.overwrite)
        front = pareto_front(
            problem, cfg.points, ParetoMethod(cfg.method),
            reference=None if cfg.reference is None else np.array(cfg.reference),
            processes=cfg.processes or os.cpu_count() or 1, progress=bar, executor=executor,
            store=store,
        )  # fmt: skip
    wall = time.perf_counter() - start
    out = write_pareto(
        cfg.out_dir, front, cfg, {"total": wall, **front.timings},
        cfg.figures and not args.no_figures, store, args.overwrite,
    )  # fmt: skip
    bad = sum(not p.feasible for p in front.points)
    print(
        f"{cfg.problem.name}: {len(front.points)} points ({bad} infeasible or failed), "
        f"{len(front.front)} non-dominated, hypervolume {front.hypervolume:.6g}"
    )
    print(_task_counts(front.timings))
    print(f"  written to {out}/ in {wall:.1f} s")
    return 0


def cmd_campaign(args) -> int:
    import os

    from ikopt.config.loader import load_campaign
    from ikopt.report.campaign import markdown_tables, write_campaign
    from ikopt.studies.campaign import open_store, run_campaign

    cfg = load_campaign(args.config, out_dir=args.out, scheduler=args.scheduler)
    _check_out(cfg.out_dir, "campaign", args, _inputs(args.config, *cfg.problems))
    bar = ProgressBar("campaign", sys.stderr.isatty() or args.progress)
    start = time.perf_counter()
    with _open_executor(cfg.executor) as executor:
        # the records' folder is made once the executor is reached (an unreachable
        # scheduler leaves nothing behind)
        store = open_store(cfg, args.resume, args.overwrite)
        result = run_campaign(cfg, cfg.processes or os.cpu_count() or 1, bar, executor, store)
    wall = time.perf_counter() - start
    out = write_campaign(
        cfg.out_dir, result, cfg, {"total": wall, **result.timings},
        cfg.figures and not args.no_figures, store, args.overwrite,
    )  # fmt: skip
    print(markdown_tables(result))
    print(_task_counts(result.timings))
    print(
        f"{len(cfg.problems)} problems x {len(cfg.methods)} methods written to {out}/ in {wall:.1f} s"
    )
    return 0


def cmd_workspace(args) -> int:
    import os

    from ikopt.config.loader import load_workspace
    from ikopt.report.workspace import write_workspace
    from ikopt.studies.correlation import workspace_statistics
    from ikopt.studies.workspace import (
        open_store,
        reached_area,
        reached_volume,
        rule_counts,
        run_workspaces,
    )

    cfg = load_workspace(args.config, out_dir=args.out, lines=args.lines,
                         scheduler=args.scheduler)  # fmt: skip
    _check_out(cfg.out_dir, "workspace", args, _inputs(args.config, robots=(cfg.robot,)))
    bar = ProgressBar("workspace", sys.stderr.isatty() or args.progress)
    start = time.perf_counter()
    with _open_executor(cfg.executor) as executor:
        # the records' folder is made once the executor is reached (an unreachable
        # scheduler leaves nothing behind)
        store = open_store(cfg, args.resume, args.overwrite)
        result = run_workspaces(cfg, cfg.processes or os.cpu_count() or 1, bar, executor, store)
    run_s = time.perf_counter() - start
    stats = [workspace_statistics(w) for w in result.workspaces]
    timings = {**result.timings, "run": run_s, "statistics": time.perf_counter() - start - run_s}
    out = write_workspace(
        cfg.out_dir, result, stats, cfg, timings, cfg.figures and not args.no_figures, store,
        args.overwrite, cfg.processes or os.cpu_count() or 1,
    )  # fmt: skip
    wall = time.perf_counter() - start
    for w in result.workspaces:
        rules = ", ".join(f"{k} {v}" for k, v in sorted(rule_counts(w).items()))
        reach = np.mean([r.length for r in w.lines])
        size = (f"volume {reached_volume(w):.4f} m^3" if len(w.lines[0].end) == 3
                else f"area {reached_area(w):.3f} m^2")  # fmt: skip
        print(f"{w.label}: {len(w.lines)} lines ({rules}), mean reach {reach:.3f} m, {size}")
    print(_task_counts(result.timings))
    n = len(result.workspaces) * cfg.directions
    print(f"{len(result.workspaces)} workspaces x {cfg.directions} lines written to {out}/ in "
          f"{wall:.1f} s ({n / run_s:.1f} lines/s)")  # fmt: skip
    return 0


def cmd_validate(args) -> int:
    from ikopt.config.loader import RunConfig, load_any

    loaded = load_any(args.config)
    if hasattr(loaded, "configurations"):
        print(f"{args.config}: valid workspace config: robot {loaded.robot.name}, "
              f"{len(loaded.configurations)} configurations x methods {', '.join(loaded.methods)}, "
              f"{loaded.directions} lines")  # fmt: skip
        return 0
    if hasattr(loaded, "problems"):
        print(f"{args.config}: valid campaign config: {len(loaded.problems)} problems, "
              f"methods {', '.join(loaded.methods)}")  # fmt: skip
        return 0
    if hasattr(loaded, "context"):  # an energy against cycle-time front
        names = ", ".join(c.name for c in loaded.context.objectives)
        print(f"{args.config}: valid front config: {loaded.context.problem.name}, costs "
              f"{names}, {loaded.points} durations up to {loaded.max_factor:g} T_min")  # fmt: skip
        return 0
    problem = getattr(loaded, "problem", loaded)
    if isinstance(loaded, RunConfig):
        what = f"run config ({loaded.planner})"
    elif problem is not loaded:
        what = "Pareto config"
    else:
        what = "problem"
    print(
        f"{args.config}: valid {what}: {problem.name}, robot {problem.robot.name} "
        f"({problem.robot.nv} joints), task {type(problem.task).__name__} "
        f"{problem.task.trajectory.length:.4g} m in {problem.task.duration:g} s"
    )
    return 0


def _fmt(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{x:.6g}"


def cmd_info(args) -> int:
    from ikopt.config.loader import load_robot_argument
    from ikopt.local import prediction_solver
    from ikopt.model import active_backend_name, cache

    robot = load_robot_argument(args.robot, ee_frame=args.ee_frame, task_space=args.task_space)
    model = robot.model
    print(f"robot: {robot.name}  ({robot.source})")
    print(f"joints: {robot.nv} (nq = {robot.nq}), task space: {robot.task_space.value} "
          f"(m = {len(robot.task_space.rows)}, redundancy "
          f"{robot.n_actuated - len(robot.task_space.rows)}), end effector: {robot.ee_frame}")  # fmt: skip
    print(f"gravity [m/s^2]: {np.round(model.gravity.linear, 6).tolist()}")
    print(f"symbolic backend: {active_backend_name()}")
    print(cache.describe())
    print(prediction_solver.describe())
    print()
    print(f"{'joint':<22}{'type':<14}{'lower[rad]':>12}{'upper[rad]':>12}{'vel[rad/s]':>12}"
          f"{'torque[Nm]':>12}{'friction':>10}{'actuated':>10}")  # fmt: skip
    lim = robot.limits
    for k in range(1, model.njoints):
        joint = model.joints[k]
        iq, iv = joint.idx_q, joint.idx_v
        print(
            f"{model.names[k]:<22}{joint.shortname().replace('JointModel', ''):<14}"
            f"{_fmt(lim.lower[iq]):>12}{_fmt(lim.upper[iq]):>12}{_fmt(lim.velocity[iv]):>12}"
            f"{_fmt(lim.torque[iv]):>12}{_fmt(robot.friction[iv]):>10}{'yes' if robot.actuated[iv] else 'no':>10}"
        )
    print()
    print(f"{'link':<22}{'mass[kg]':>10}{'length[m]':>11}{'inertia[kg m^2]':>17}  {'com[m]'}")
    for link in robot.links:
        izz = link.inertia[2][2]
        length = "-" if link.length is None else f"{link.length:.6g}"
        com = [round(c, 6) for c in link.com]
        print(f"{link.name:<22}{link.mass:>10.6g}{length:>11}{izz:>17.6g}  {com}")
    return 0


COMMANDS = {
    "run": cmd_run,
    "pareto": cmd_pareto,
    "front": cmd_front,
    "campaign": cmd_campaign,
    "workspace": cmd_workspace,
    "validate": cmd_validate,
    "info": cmd_info,
    **result_commands.COMMANDS,
    "configs": cmd_configs,
    "examples": cmd_examples,
    **simulation_commands.COMMANDS,
}


def _import_plugins(modules: list[str]) -> None:
    """Import each ``--plugin`` module (a module that cannot be imported is bad input)."""
    import importlib

    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise ConfigError("command line", "--plugin", name, f"cannot import ({exc})") from None


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A Python warning (numpy's, a library's) as one line on stderr, without its source line."""
    print(f"ikopt: warning: {one_line(f'{category.__name__}: {message}')}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    received: list[int] = []
    try:
        _import_plugins(args.plugin)
        with _signals_as_interrupts(received), warnings.catch_warnings():
            warnings.showwarning = _one_line_warning
            return COMMANDS[args.command](args)
    except KeyboardInterrupt as exc:
        return _interrupted(received[0] if received else getattr(exc, "signum", signal.SIGINT))
    except Exception as exc:
        if received:  # the interruption surfaced as another error (raised inside a C call)
            return _interrupted(received[0])
        if isinstance(exc, IkoptError):
            print(f"ikopt: error: {one_line(exc)}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if isinstance(exc, BrokenPipeError):  # the output's reader has gone (ikopt configs | head)
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (no flush error at exit)
            return EXIT_SUCCESS
        if isinstance(exc, OSError):  # the file system refused: full, read-only, missing
            print(f"ikopt: error: {one_line(_os_error(exc))}", file=sys.stderr)
            return EXIT_BAD_INPUT
        # a bug, not bad input: the traceback, then status 1
        import traceback

        traceback.print_exc()
        print("ikopt: internal error (a bug: please report it with the traceback above)",
              file=sys.stderr)  # fmt: skip
        return EXIT_INTERNAL


class Terminated(KeyboardInterrupt):
    """SIGINT, SIGTERM or SIGHUP, raised where the main thread is, so that it unwinds like Ctrl-C
    (staging folders removed, worker pools stopped); ``signum``: the signal."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _interrupted(signum: int) -> int:
    print(f"ikopt: interrupted ({signal.Signals(signum).name}): no output replaced, "
          "the staging folder removed", file=sys.stderr)  # fmt: skip
    return 128 + signum


@contextlib.contextmanager
def _signals_as_interrupts(received: list[int]):
    """SIGINT, SIGTERM and SIGHUP raise :class:`Terminated` in this process while the block
    runs, each recorded in ``received`` (a second SIGTERM or SIGHUP while unwinding is ignored;
    a second Ctrl-C raises again); a forked worker that inherited the handler acts as by
    default. Only in the main thread (signal handlers live there)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    owner = os.getpid()

    def handler(signum, frame):
        if os.getpid() != owner:  # a forked worker: the default action
            if signum == signal.SIGINT:
                raise KeyboardInterrupt
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        first = not received
        received.append(signum)
        if first or signum == signal.SIGINT:
            raise Terminated(signum)

    # a signal the caller ignores stays ignored (nohup's SIGHUP, a background job's SIGINT)
    handled = [s for s in (signal.SIGINT, *SIGNALS)
               if signal.getsignal(s) not in (None, signal.SIG_IGN)]  # fmt: skip
    previous = {s: signal.signal(s, handler) for s in handled}
    _HANDLING.append(owner)
    try:
        yield
    finally:
        _HANDLING.remove(owner)
        for s, h in previous.items():
            signal.signal(s, h)


#: The processes whose :func:`_signals_as_interrupts` block runs (this one, or none).
_HANDLING: list[int] = []


def _before_fork() -> None:
    """SIGTERM and SIGHUP held in the forking thread, so that one sent to a new worker before
    it has its default handlers back stays pending instead of being lost."""
    if _HANDLING:
        signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)


def _after_fork_in_parent() -> None:
    if _HANDLING:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)


def _after_fork_in_child() -> None:
    """A forked worker (a pool's) gets the default handlers back: SIGTERM ends it at once,
    as a pool's terminate expects; then the held signals are delivered."""
    if _HANDLING:
        _HANDLING.clear()
        for s in SIGNALS:
            signal.signal(s, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)


os.register_at_fork(before=_before_fork, after_in_parent=_after_fork_in_parent,
                    after_in_child=_after_fork_in_child)  # fmt: skip


def _os_error(exc: OSError) -> str:
    """One line naming the path (both paths of a rename) and the system's reason."""
    where = "" if exc.filename is None else str(exc.filename)
    if exc.filename2 is not None:
        where = f"{where} -> {exc.filename2}"
    reason = exc.strerror or str(exc) or type(exc).__name__
    return f"{where}: {reason}" if where else reason


if __name__ == "__main__":
    sys.exit(main())
