"""The ``ikopt simulate`` command (registered by :mod:`ikopt.cli`)."""

from __future__ import annotations

import json
from pathlib import Path

from ikopt.results.commands import integer_argument, number_argument
from ikopt.simulation.controllers import CONTROLLERS


def add_parser(sub) -> None:
    sim = sub.add_parser(
        "simulate", help="replay an optimum in MuJoCo under a controller (pip install 'ikopt[sim]')"
    )
    sim.add_argument("result", type=Path, help="a result folder written by ikopt run")
    sim.add_argument("--optimum", type=integer_argument, default=1, help="which optimum (1 = best)")
    sim.add_argument("--controller", choices=CONTROLLERS, default="pd",
                     help="feedforward (planned torques only), pd (planned torques plus a PD "
                          "scaled by M(q)) or computed_torque (default: pd)")  # fmt: skip
    sim.add_argument("--rate", type=number_argument, default=1000.0,
                     help="control rate = MuJoCo step rate [Hz] (default 1000)")  # fmt: skip
    sim.add_argument(
        "--contacts",
        action="store_true",
        help="add the obstacles and the robot's collision geometry; report contacts",
    )
    sim.add_argument(
        "--contact-geometry",
        choices=("auto", "meshes", "primitives"),
        default="auto",
        help="the robot's collision geometry with --contacts: the URDF's collision meshes, "
        "the scene's capsules, or auto (meshes when the robot has a URDF)",
    )
    sim.add_argument(
        "--model-error",
        default=None,
        metavar="masses=X,friction=Y",
        help="also replay on perturbed plants (relative errors, uniform)",
    )
    sim.add_argument(
        "--samples",
        type=integer_argument,
        default=200,
        help="perturbed plants with --model-error (default 200)",
    )
    sim.add_argument("--seed", type=integer_argument, default=0, help="seed of the perturbed plants")
    sim.add_argument(
        "--processes",
        type=integer_argument,
        default=1,
        help="local processes for --model-error (default 1)",
    )
    sim.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run --model-error's plants on the Dask scheduler at ADDRESS",
    )
    sim.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default: simulation/ in the result folder)",
    )
    sim.add_argument("--no-figures", action="store_true", help="skip simulation.png")


def _executor(args):
    from ikopt.execution import ExecutorKind, ExecutorSpec, local_executor, make_executor

    if args.scheduler is not None:
        return make_executor(ExecutorSpec(ExecutorKind.DASK, address=args.scheduler))
    return local_executor(args.processes)


def _simulate_floating(args) -> bool:
    """A spacecraft's result (a free-flyer base) is replayed by
    :func:`ikopt.simulation.floating.replay_floating` (base free, joints servoed) and written
    to its simulation folder; False for any other result."""
    from ikopt.errors import ConfigError
    from ikopt.results.folder import load_result_folder
    from ikopt.simulation import floating

    if not floating.is_floating_result(load_result_folder(args.result, rebuild=False)):
        return False
    for flag, value, default in (("--contacts", args.contacts, False),
                                 ("--model-error", args.model_error, None),
                                 ("--controller", args.controller, "pd")):  # fmt: skip
        if value != default:
            raise ConfigError("command line", flag, value, "a free-floating base is replayed "
                              "with its own joint servo (base free)")  # fmt: skip
    sim = floating.simulate_floating(load_result_folder(args.result), args.optimum, args.rate)
    out = floating.write_floating_simulation(sim, args.out)
    for line in floating.floating_summary_lines(sim):
        print(line)
    print(f"  written to {out}/")
    return True


def cmd_simulate(args) -> int:
    from ikopt.errors import ConfigError
    from ikopt.files import check_target
    from ikopt.results.export import check_rate
    from ikopt.simulation.api import exported_plan
    from ikopt.simulation.files import summary_lines, write_simulation
    from ikopt.simulation.mjcf import mujoco_module
    from ikopt.simulation.replay import parse_model_error, replay

    mujoco_module()
    check_rate(args.rate)
    error = parse_model_error(args.model_error) if args.model_error is not None else None
    if error is not None and args.samples < 1:
        raise ConfigError("command line", "--samples", args.samples, "must be positive")
    if args.processes < 1:
        raise ConfigError("command line", "--processes", args.processes, "must be positive")
    # refused before any work (only an earlier ikopt simulate output is replaced)
    check_target(args.out if args.out is not None else Path(args.result) / "simulation",
                 "simulation", protect=(Path(args.result) / "result.json",))  # fmt: skip
    if _simulate_floating(args):
        return 0
    problem, plan = exported_plan(args.result, args.rate, args.optimum)
    scene = None
    if args.contacts:
        from ikopt.simulation.contacts import ContactModel

        scene = ContactModel.of(problem, args.contact_geometry)
    sim = replay(problem, plan, args.controller, scene_mjcf=scene)
    extra, study_lines = {}, []
    if error is not None:
        from ikopt.report.writer import jsonable
        from ikopt.simulation.study import FIELDS, distribution, model_error_study, rows_csv

        with _executor(args) as executor:
            rows = model_error_study(problem, plan, args.controller, error, args.samples,
                                     args.seed, executor)  # fmt: skip
        summary = {
            "masses": error.masses,
            "friction": error.friction,
            "samples": args.samples,
            "seed": args.seed,
            "distributions": {f: distribution(rows, f) for f in FIELDS},
        }
        extra["model_error.json"] = json.dumps(jsonable(summary), indent=2)
        extra["model_error.csv"] = rows_csv(rows)
        ke = summary["distributions"]["kinetic_energy_integral_Js"]
        pos = summary["distributions"]["task_position_m"]
        diverged = sum(1 for r in rows if r["diverged_at_s"] is not None)
        study_lines.append(
            f"  model error (masses ±{error.masses:g}, friction ±{error.friction:g}, "
            f"{args.samples} plants): kinetic-energy integral median {ke['median']:.6g} J s "
            f"[{ke['min']:.6g}, {ke['max']:.6g}], task position error max median "
            f"{pos['median']:.3g} m [{pos['min']:.3g}, {pos['max']:.3g}]; {diverged} diverged"
        )
    out = write_simulation(sim, args.out, figures=not args.no_figures, extra=extra)
    for line in (*summary_lines(sim), *study_lines):
        print(line)
    print(f"  written to {out}/")
    return 0


COMMANDS = {"simulate": cmd_simulate}
