"""The ``ikopt view``, ``ikopt export`` and ``ikopt improve`` commands (registered by :mod:`ikopt.cli`).

Bad input (a folder that is not a result folder, a missing file, a rate that is not positive,
an optimum out of range) raises :class:`~ikopt.errors.ConfigError`, which the CLI prints as one
line before exiting with status 2.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parsers(sub) -> None:
    """Add ``view``, ``export`` and ``improve`` to the ``ikopt`` subcommand parsers ``sub``."""
    view = sub.add_parser("view", help="open the 3-D view (view.html) of a result folder")
    view.add_argument("result", type=Path, help="a result folder written by ikopt run")
    view.add_argument("--no-open", action="store_true", help="print the page's path only")
    view.add_argument(
        "--rebuild", action="store_true", help="rebuild view.html from the folder's files"
    )
    view.add_argument(
        "--meshes", choices=("visual", "collision"), default=None,
        help="URDF meshes to draw when (re)building (default: visual)",
    )  # fmt: skip
    exp = sub.add_parser(
        "export", help="resample an optimum at a controller's rate, with q, qd, qdd and the "
        "rigid-body and friction torques"
    )
    exp.add_argument("result", type=Path, help="a result folder written by ikopt run")
    exp.add_argument("--rate", type=number_argument, required=True, help="samples per second [Hz]")
    exp.add_argument("--optimum", type=integer_argument, default=1, help="which optimum (1 = best)")
    exp.add_argument("--out", type=Path, default=None,
                     help="output folder (default: inside the result folder)")  # fmt: skip
    exp.add_argument(
        "--overwrite", action="store_true",
        help="replace an existing --out folder that is not an older export (never the result "
        "folder, a file, the working or home folder)",
    )  # fmt: skip
    exp.add_argument(
        "--limit-tolerance", type=number_argument, default=None,
        help="a limit counts as violated when exceeded by more than this, in the limit's unit "
        "(default 1e-6)",
    )  # fmt: skip
    exp.add_argument(
        "--tracking-tolerance", type=number_argument, default=None,
        help="the tracking counts as violated when its position error [m] or orientation "
        "error [rad] exceeds this (default 1e-4)",
    )  # fmt: skip
    exp.add_argument(
        "--strict", action="store_true", help="exit with status 1 when a check is violated (default: 0, the violations reported)"
    )


    imp = sub.add_parser(
        "improve", help="audit a recorded joint motion: its energy against the nearest local "
        "and the global optimum on the same tool path and timing",
    )  # fmt: skip
    imp.add_argument("recording", type=Path,
                     help="CSV (t, joint positions), ROS 2 JointTrajectory JSON, rosbag2 "
                     "(/joint_states), or a run config (.yaml) with an improve: section")  # fmt: skip
    imp.add_argument("--robot", default=None,
                     help="the recorded robot: a name (panda, ur5, ...), a robot YAML, or a "
                     "problem YAML (its robot with its tool frames)")  # fmt: skip
    imp.add_argument("--frame", default=None, help="tool frame (default the end effector)")
    imp.add_argument("--space", default="pose", choices=("pose", "position", "axis"),
                     help="task space of the fitted tool path (default pose)")  # fmt: skip
    imp.add_argument("--axis", type=number_argument, nargs=3, default=(0.0, 0.0, 1.0),
                     help="--space axis: the tool axis in the tool frame [-]")  # fmt: skip
    imp.add_argument("--dt", type=number_argument, default=0.01, help="plan grid step [s] (0.01)")
    imp.add_argument("--tolerance", type=number_argument, nargs=2, default=None, metavar=("M", "RAD"),
                     help="path fit tolerance: position [m], then orientation [rad] (default 1e-4 1e-3)")  # fmt: skip
    imp.add_argument("--runs", type=integer_argument, default=None, help="IBGKP multi-start runs (48)")
    imp.add_argument("--rate", type=number_argument, default=None,
                     help="export rate [Hz] (default the recording's)")  # fmt: skip
    imp.add_argument("--seed", type=integer_argument, default=0, help="IBGKP's seed")
    imp.add_argument("--out", type=Path, default=None,
                     help="new output folder (default improve_<recording name>)")  # fmt: skip


def number_argument(text: str) -> float:
    """An argparse type: a number, or one line naming the argument."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def integer_argument(text: str) -> int:
    """An argparse type: a whole number, or one line naming the argument."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def cmd_view(args) -> int:
    import webbrowser

    from ikopt.report.view import VIEW_FILE
    from ikopt.results.folder import load_result_folder, write_folder_view

    page = Path(args.result) / VIEW_FILE
    if args.rebuild or args.meshes is not None or not page.is_file():
        page = write_folder_view(args.result, meshes=args.meshes or "visual")
    else:
        load_result_folder(args.result, rebuild=False)  # a result folder, not any folder
    print(page.resolve())
    if not args.no_open:
        webbrowser.open(page.resolve().as_uri())
    return 0


def cmd_export(args) -> int:
    from ikopt.errors import ConfigError
    from ikopt.results import export

    export.check_rate(args.rate)
    tolerances = {}
    for key, value in (("limit_tolerance", args.limit_tolerance),
                       ("tracking_tolerance", args.tracking_tolerance)):  # fmt: skip
        if value is not None:
            if not value >= 0:
                option = "--" + key.replace("_", "-")
                raise ConfigError("command line", option, value, "cannot be negative")
            tolerances[key] = value
    exported = export.export_result(args.result, args.rate, args.optimum, **tolerances)
    out = export.write_export(exported, args.out, args.overwrite)
    for line in export.summary_lines(exported):
        print(line)
    state = "all checks passed" if exported.ok else f"{len(exported.violations)} violated"
    print(f"  {state}; written to {out}/ (trajectory.csv, joint_trajectory.json, report.json)")
    return 1 if args.strict and not exported.ok else 0


def cmd_improve(args) -> int:
    from ikopt.errors import ConfigError
    from ikopt.results import improve as audit

    config = args.recording.suffix.lower() in (".yaml", ".yml")
    settings = audit.load_improve(args.recording) if config else None
    out = (settings.out if config else args.out) or Path(f"improve_{args.recording.stem}")
    if Path(out).exists():  # before the work, not after it
        raise ConfigError("command line", "--out", str(out), "exists (give a new folder)")
    if config:
        imp = audit.improve_from(settings)
        rate = settings.rate
    else:
        if args.robot is None:
            raise ConfigError("command line", "--robot", None, "required (the recorded robot)")
        tol = args.tolerance or (audit.POSITION_TOLERANCE, audit.ORIENTATION_TOLERANCE)
        ibgkp = {} if args.runs is None else {"n_runs": args.runs}
        imp = audit.improve(args.recording, args.robot, args.frame, args.space, args.dt,
                            tuple(tol), tuple(args.axis), ibgkp=ibgkp, seed=args.seed)  # fmt: skip
        rate = args.rate
    for line in audit.summary_lines(imp):
        print(line)
    folder = audit.write_improvement(imp, out, rate)
    print(f"written to {folder}/ (improve.json, savings.md, savings.png, nearest/, global/)")
    return 0


COMMANDS = {"view": cmd_view, "export": cmd_export, "improve": cmd_improve}
