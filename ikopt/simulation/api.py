"""``ikopt.simulate``: one optimum of a result replayed in MuJoCo."""

from __future__ import annotations

import tempfile
from pathlib import Path

from ikopt.errors import ConfigError
from ikopt.results import export
from ikopt.simulation.controllers import Controller
from ikopt.simulation.mjcf import mujoco_module
from ikopt.simulation.replay import Simulation, replay

#: The default control (and MuJoCo step) rate [Hz].
DEFAULT_RATE = 1000.0


def _check_timing(problem, where: str) -> None:
    """The replay measures the tracking against the task's own time law: a free-timing plan
    (its reference p(s(t))) is refused in one line rather than reported off its path."""
    if problem.timing.free:
        raise ConfigError(where, "timing.kind", "free", "ikopt simulate replays plans on the "
                          "task's own time law only (not yet free-timing plans)")  # fmt: skip


def exported_plan(result, rate: float, optimum: int = 1):
    """(problem, the optimum resampled at ``rate`` [Hz]) of ``result``: a result folder, or a
    :class:`~ikopt.planners.base.Result` with its problem (saved to a temporary folder and read
    back, so that both go through the same export)."""
    from ikopt.results.folder import load_result_folder

    if isinstance(result, (str, Path)):
        problem = load_result_folder(result).problem
        _check_timing(problem, str(result))
        return problem, export.export_result(result, rate, optimum, problem=problem)
    problem = getattr(result, "problem", None)
    if problem is None or not hasattr(result, "save"):
        raise ConfigError("simulate", "result", type(result).__name__,
                          "expected a result folder or an ikopt Result with its problem")  # fmt: skip
    _check_timing(problem, "simulate")
    with tempfile.TemporaryDirectory(prefix="ikopt-simulate-") as tmp:
        folder = result.save(Path(tmp) / "result")
        return problem, export.export_result(folder, rate, optimum, problem=problem)


def simulate(
    result,
    optimum: int = 1,
    controller: str | Controller = "pd",
    rate: float = DEFAULT_RATE,
    contacts: bool = False,
    contact_geometry: str = "auto",
) -> Simulation:
    """Replay optimum ``optimum`` (1 = the best) of ``result`` (a result folder or a planner
    :class:`~ikopt.planners.base.Result`) in MuJoCo under ``controller`` (``feedforward``,
    ``pd`` scaled by M(q), ``computed_torque``, or a
    :class:`~ikopt.simulation.controllers.Controller`) at ``rate`` [Hz] (the MuJoCo step is
    1 / rate); ``contacts`` adds the problem's obstacles and the robot's collision geometry
    (``contact_geometry``: ``meshes``, the URDF's collision meshes; ``primitives``, the scene's
    spheres and capsules; ``auto``, meshes when the robot has a URDF) and reports the
    contacts. Write the outcome with :func:`ikopt.simulation.files.write_simulation`.

    A spacecraft's result (a free-flyer base) is replayed as ``ikopt simulate`` does
    (:func:`ikopt.simulation.floating.simulate_floating`: free joint, zero gravity, the base
    free, the arm's and wheels' joints servoed) and returns a
    :class:`~ikopt.simulation.floating.FloatingSimulation` (its ``metrics``: base attitude and
    end-effector errors against the plan, momentum drift; write it with
    :func:`~ikopt.simulation.floating.write_floating_simulation`, given ``out_dir`` for a
    Result); ``controller`` and ``contacts`` then keep their defaults.

    Raises :class:`~ikopt.errors.IkoptError` without MuJoCo (saying how to install it), and
    :class:`~ikopt.errors.ConfigError` for a bad rate, optimum or folder."""
    mujoco_module()
    export.check_rate(rate)
    floating = _simulate_spacecraft(result, optimum, rate, controller, contacts)
    if floating is not None:
        return floating
    problem, plan = exported_plan(result, rate, optimum)
    scene = None
    if contacts:
        from ikopt.simulation.contacts import ContactModel

        scene = ContactModel.of(problem, contact_geometry)
    return replay(problem, plan, controller, scene_mjcf=scene)


def _simulate_spacecraft(result, optimum: int, rate: float, controller, contacts: bool):
    """The free-floating replay of a spacecraft's ``result`` (folder or Result), None for any
    other result; a controller or contacts other than the defaults are refused in one line."""
    from ikopt.results.folder import load_result_folder
    from ikopt.simulation import floating

    if isinstance(result, (str, Path)):
        if not floating.is_floating_result(load_result_folder(result, rebuild=False)):
            return None
        folder = None
    else:
        robot = getattr(getattr(result, "problem", None), "robot", None)
        if robot is None or robot.nq == robot.nv or not hasattr(result, "save"):
            return None
        folder = result
    for key, value, default in (("controller", controller, "pd"), ("contacts", contacts, False)):
        if value != default:
            raise ConfigError("simulate", key, value, "a free-floating base is replayed with its "
                              "own joint servo (base free)")  # fmt: skip
    if folder is None:
        return floating.simulate_floating(load_result_folder(result), optimum, rate)
    with tempfile.TemporaryDirectory(prefix="ikopt-simulate-") as tmp:
        saved = folder.save(Path(tmp) / "result")
        return floating.simulate_floating(load_result_folder(saved), optimum, rate)
