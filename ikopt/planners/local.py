"""The ``local`` planner: one local method stepped along the problem's task (LSV, LMKE, LSE,
PMKE, PMCI, pmke_global or any registered with
:func:`~ikopt.planners.local_methods.register_local_method`)."""

from __future__ import annotations

import dataclasses
import inspect
import time
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from ikopt.evaluation import JointTrajectory, evaluate
from ikopt.local.engine import EngineSettings, RuleKind, StopRule, run_batch
from ikopt.local.indices import INDEX_NAMES
from ikopt.local.methods import LMKE, LSE, LSV, Level
from ikopt.planners.base import Planner, Result, Status
from ikopt.planners.local_methods import LOCAL_METHODS, MethodSettings, flat_field
from ikopt.planners.sizes import MAX_STEPS, check_bytes, check_count, check_grid
from ikopt.problem.problem import Problem
from ikopt.settings import Settings, field, non_negative, positive

#: The methods a floating base runs, on the generalised Jacobian (:mod:`ikopt.local.floating`);
#: PMKE and PMCI are LSV with their prediction (:mod:`ikopt.local.floating_predictive`).
FLOATING_SOLVERS = {"lsv": LSV, "lmke": LMKE, "lse": LSE, "pmke": LSV, "pmci": LSV}


class MethodKind(Enum):
    """The built-in local methods' names (:data:`~ikopt.planners.local_methods.LOCAL_METHODS`
    holds every registered one)."""

    LSV = "lsv"  # Moore-Penrose pseudoinverse (eq. 3-9)
    LMKE = "lmke"  # inertia-weighted pseudoinverse (eq. 5-1)
    LSE = "lse"  # torque-minimising accelerations (eq. 5-4, corrected)
    PMKE = "pmke"  # predictive minimisation of kinetic energy (§6.2)
    PMCI = "pmci"  # predictive minimisation of the configuration index KI (eq. 5-15)
    PMKE_GLOBAL = "pmke_global"  # PMKE with a multi-start first prediction


def _label(name: str) -> str:
    """Who flat field ``name`` is for: the label of the settings class that declares it."""
    for entry in LOCAL_METHODS.values():
        if name in entry.settings_fields():
            owners = [c for c in entry.settings_class.__mro__
                      if name in inspect.get_annotations(c)]  # fmt: skip
            return owners[-1].label
    return "no registered method"


@dataclass(frozen=True)
class LocalSettings(Settings):
    method: str = field(
        doc="lsv, lmke, lse, pmke, pmci, pmke_global or a name given to "
        "ikopt.register_local_method (a MethodKind is taken by its value)"
    )
    dt: float = field(0.001, unit="[s]", check=positive, reason="must be positive")
    feedback_gain: float = field(
        0.0, unit="[1/s]", check=non_negative, reason="cannot be negative",
        doc="closed-loop error feedback (0 = the thesis's open loop)",
    )  # fmt: skip
    damping: float = field(
        0.0, unit="[m/rad]", check=non_negative, reason="cannot be negative",
        doc="damped least squares (0 = off)",
    )  # fmt: skip
    power_limit: float = field(
        100.0, unit="[W]", check=positive, reason="must be positive",
        doc="singular when any joint power exceeds this (thesis §6.3.3)",
    )  # fmt: skip
    joint_speed_limit: float | None = field(
        None, unit="[rad/s]", check=positive, reason="must be positive", doc="stop rule"
    )
    tracking_error_limit: float | None = field(
        None, unit="[m]", check=positive, reason="must be positive", doc="stop rule"
    )
    tracking_tolerance: float = field(
        5e-3,
        unit="[m] and [rad]",
        doc="success needs tracking (position and orientation) within this (open-loop Euler drifts ~1 mm)",
    )
    indices: bool = field(True, doc="log the five kinematic indices")
    avoidance_gain: float = field(
        0.0, unit="[1/s]", check=non_negative, reason="cannot be negative",
        doc="obstacle avoidance (problems with a scene; lsv, lmke, pmke, pmci): within "
        "avoidance_distance, a null-space velocity keeps the nearest distance d's rate above "
        "gain * (margin - d) [m/s] (ikopt.local.avoidance; 0 = off)",
    )  # fmt: skip
    avoidance_distance: float = field(
        0.05, unit="[m]", check=positive, reason="must be positive",
        doc="obstacle avoidance: activation distance (no push farther than this)",
    )  # fmt: skip
    collision_rule: bool = field(
        True, doc="problems with a scene: stop when a distance goes negative (rule collision)"
    )
    # the built-in methods' own settings as flat keys: unit, check, reason, default and doc
    # from the methods' settings classes (ikopt.planners.local_methods)
    horizon: int | None = flat_field("horizon")
    prediction_step: float | None = flat_field("prediction_step")
    update_interval: float = flat_field("update_interval")
    tracking_weight: float = flat_field("tracking_weight")
    hard_tracking: bool = flat_field("hard_tracking")
    freeze: bool = flat_field("freeze")
    ki_coefficients: tuple[float, float] = flat_field("ki_coefficients")
    start_candidates: int | None = flat_field("start_candidates")
    start_solves: int | None = flat_field("start_solves")
    min_prediction_step: float | None = flat_field("min_prediction_step")
    warm_start_projection: int | None = flat_field("warm_start_projection")
    prediction_iterations: int | None = flat_field("prediction_iterations")
    ki_file: Path | None = flat_field(
        "ki_file", doc="read (a, b) from this KI file (ki.yaml of `ikopt workspace`), relative "
        "to the run config; replaces ki_coefficients",
    )  # fmt: skip
    options: MethodSettings | None = field(
        None, doc="the method's own settings (its MethodSettings class, e.g. PmciSettings; "
        "YAML: a mapping of its fields); None: the flat fields above and the method's defaults",
    )  # fmt: skip
    hold_attitude: bool = field(
        True, doc="a floating base: hold its attitude (the attitude rows of eq. 5-16, with the "
        "reaction wheels eq. 5-17); false: the generalised Jacobian alone, attitude free",
    )  # fmt: skip

    @property
    def method_settings(self):
        """The method's own settings (a :class:`~ikopt.planners.local_methods.MethodSettings`:
        ``options``, else made from the flat fields it declares, its defaults for the rest)."""
        return self._method_settings

    def prediction(self):
        """The PMKE/PMCI prediction settings (None for the other methods)."""
        prediction = getattr(self.method_settings, "prediction", None)
        return None if prediction is None else prediction()

    def global_start(self):
        """pmke_global's first-prediction settings (None for the other methods)."""
        start = getattr(self.method_settings, "global_start", None)
        return None if start is None else start()

    def validate(self) -> None:
        method = self.method.value if isinstance(self.method, Enum) else self.method
        if method not in LOCAL_METHODS:
            self.fail("method", self.method, f"expected one of {', '.join(LOCAL_METHODS)}")
        object.__setattr__(self, "method", method)
        entry = LOCAL_METHODS[method]
        object.__setattr__(self, "_method_settings", self._resolve(entry))
        if self.avoidance_gain and entry.level is not Level.VELOCITY:
            self.fail("avoidance_gain", self.avoidance_gain,
                      f"obstacle avoidance needs a velocity-level method (not {method})")  # fmt: skip

    def _resolve(self, entry):
        """The method's settings from ``options`` or the flat fields; a flat field the method
        does not take, set to other than its default, fails naming the methods it is for."""
        declared = entry.settings_fields()
        flat, given = {}, {}
        for f in dataclasses.fields(self):
            if not f.metadata.get("method_field"):
                continue  # the run's own fields (the engine's, for every method)
            value = getattr(self, f.name)
            if f.name not in declared:
                if value != f.default:
                    self.fail(f.name, value, f"only for {_label(f.name)} (not {entry.name})")
                continue
            if value is not None:
                flat[f.name] = value
            if value != f.default:
                given[f.name] = value
        if self.options is None:
            return entry.settings_class(**flat)
        if not isinstance(self.options, entry.settings_class):
            self.fail("options", type(self.options).__name__,
                      f"expected {entry.settings_class.__name__} (the settings of {entry.name})")  # fmt: skip
        for key, value in given.items():
            self.fail(key, value, "given in options too (the method's own settings)")
        return self.options

    def avoidance(self, margin: float = 0.0):
        """The engine's avoidance settings towards the scene's ``margin`` [m] (None when the
        gain is 0)."""
        from ikopt.local.avoidance import AvoidanceSettings

        if not self.avoidance_gain:
            return None
        return AvoidanceSettings(self.avoidance_gain, self.avoidance_distance, margin)

    def rules(self, scene: bool = False) -> tuple[StopRule, ...]:
        """The stop rules; with ``scene`` (and ``collision_rule``), the collision rule: a
        negative distance [m] stops the run (not singular)."""
        rules = [StopRule(RuleKind.POWER, self.power_limit)]
        if scene and self.collision_rule:
            rules.append(StopRule(RuleKind.COLLISION, 0.0, singular=False))
        if self.joint_speed_limit is not None:
            rules.append(StopRule(RuleKind.JOINT_SPEED, self.joint_speed_limit, singular=False))
        if self.tracking_error_limit is not None:
            rules.append(
                StopRule(RuleKind.TRACKING_ERROR, self.tracking_error_limit, singular=False)
            )
        return tuple(rules)


def _first_times(secondary) -> list[float] | None:
    """pmke_global's first-prediction wall times [s] (None for PMKE and PMCI)."""
    times = getattr(secondary, "first_times", None)
    return None if times is None else [float(x) for x in times]


def start_configuration(problem: Problem) -> np.ndarray:
    """The fixed or given initial configuration, else the loader's IK solution on the start."""
    if problem.initial.configuration is not None:
        return problem.initial.configuration
    return problem.seed_configuration


def _scene_of(problem: Problem) -> dict | None:
    """The description of the problem's scene (None without obstacles)."""
    c = problem.constraint("clearance")
    return None if c is None else c.scene.describe()


class LocalPlanner(Planner):
    """Runs the configured local method; a singular run is a result with status ``singular``."""

    kind = "local"
    settings_class = LocalSettings
    floating_base = True

    def check(self, problem: Problem) -> None:
        s = self.settings
        steps = check_grid(s, "dt", problem.task.duration)
        check_count(s, "dt", steps, MAX_STEPS, "steps of the run")
        # logs: q, qd, qdd, tau and about eight per-node series, float64
        check_bytes(s, "dt", (steps + 1) * (4 * problem.robot.nv + 8) * 8.0, "the run's logs")
        if s.avoidance_gain and problem.constraint("clearance") is None:
            s.fail("avoidance_gain", s.avoidance_gain,
                   "obstacle avoidance needs a scene in the problem")  # fmt: skip
        if problem.fixed_end:  # a rollout's end follows from its start and its method
            problem.fail(
                "final.configuration", problem.final.configuration.tolist(),
                f"the local method {s.method} cannot hold a fixed end configuration; "
                "use ibgkp",
            )  # fmt: skip
        if problem.robot.floating_base:
            self._check_floating(problem)

    def _check_floating(self, problem: Problem) -> None:
        """A floating base runs the generalised-Jacobian methods (:data:`FLOATING_SOLVERS`),
        without obstacles, from rest (arm joints) at the robot's conserved momentum."""
        s = self.settings
        if s.method not in FLOATING_SOLVERS:
            s.fail("method", s.method, f"a floating base runs {', '.join(FLOATING_SOLVERS)} "
                   "(on the generalised Jacobian)")  # fmt: skip
        if problem.constraint("clearance") is not None or s.avoidance_gain:
            problem.fail("scene", problem.name, "a floating base is planned without obstacles")

    def plan(self, problem: Problem, progress=None) -> Result:
        return self._run([problem], progress)[0]

    def solve_batch(self, problems: list[Problem], progress=None) -> list[Result]:
        """Solve many problems on the same robot and task space as one batch (one engine run
        with the first problem's robot: the same numbers as one by one, faster); each gets its
        own :class:`Result`."""
        if not problems:
            return []
        first = problems[0].robot
        scene = _scene_of(problems[0])
        for problem in problems:
            self.check(problem)
            r = problem.robot
            if (r.name, r.nq, r.nv) != (first.name, first.nq, first.nv):
                problem.fail("robot", r.name, f"a batch runs one robot ({first.name})")
            if _scene_of(problem) != scene:
                problem.fail("scene", problem.name, "a batch runs one scene (the first problem's)")
        return self._run(list(problems), progress)

    def _run(self, problems: list[Problem], progress=None) -> list[Result]:
        s: LocalSettings = self.settings
        start = time.perf_counter()
        robot, tasks = problems[0].robot, [p.task for p in problems]
        clearance = problems[0].constraint("clearance")
        scene = None if clearance is None else clearance.scene
        engine = EngineSettings(
            dt=s.dt, feedback_gain=s.feedback_gain, rules=s.rules(scene is not None),
            indices=s.indices, friction=problems[0].uses_friction, avoidance=s.avoidance(0.0 if scene is None else scene.margin),
        )  # fmt: skip
        q0 = np.array([start_configuration(p) for p in problems])
        if robot.floating_base:
            for problem in problems:
                self._check_floating(problem)
            run = self._floating_run(robot, tasks, q0, engine, progress)
            secondary = run.extra.get("secondary")
            elapsed = time.perf_counter() - start
            return [self._result(p, run, b, q0[b], secondary, elapsed)
                    for b, p in enumerate(problems)]  # fmt: skip
        entry = LOCAL_METHODS[s.method]
        method, secondary = entry.build(s.method_settings, s, robot, tasks, scene)
        run = run_batch(robot, method, tasks, q0, engine, secondary=secondary, progress=progress,
                        scene=scene)  # fmt: skip
        elapsed = time.perf_counter() - start
        return [self._result(p, run, b, q0[b], secondary, elapsed) for b, p in enumerate(problems)]

    def _floating_run(self, robot, tasks, q0, engine: EngineSettings, progress):
        """The method on the generalised Jacobian J* (eq. 3-26), with the base attitude rows W
        held when ``hold_attitude`` (eq. 5-16; over the reaction wheels too when the robot has
        them, eq. 5-17); PMKE and PMCI predict over the same Jacobian."""
        from ikopt.local.floating import FloatingMethod, run_floating_batch
        from ikopt.model.floating import floating_split

        s: LocalSettings = self.settings
        wheels = s.hold_attitude and floating_split(robot).momentum_only.size > 0
        method = FloatingMethod(s.method, FLOATING_SOLVERS[s.method](), wheels,
                                "generalised Jacobian", attitude=s.hold_attitude)  # fmt: skip
        return run_floating_batch(robot, None, tasks, q0, engine, progress, method=method,
                                  prediction=s.prediction())  # fmt: skip

    def _result(self, problem: Problem, run, b: int, q0, secondary, elapsed: float) -> Result:
        """The :class:`Result` of trajectory ``b`` of a batch run."""
        s: LocalSettings = self.settings
        n_ok = int(run.nodes[b])
        traj = JointTrajectory(run.t[:n_ok], run.q[b, :n_ok], run.qd[b, :n_ok], run.qdd[b, :n_ok])
        fired = run.fired[b]
        if n_ok < 3:
            traj = JointTrajectory(
                run.t[:3], np.repeat(q0[None], 3, 0), *(np.zeros((3, len(q0))),) * 2
            )
        ev = evaluate(problem, traj)
        status, message = self._status(ev, run.singular[b], fired)
        floating = {}
        if problem.robot.floating_base:
            from ikopt.model.floating import attitude_deviation

            floating = {"max_attitude_deviation_rad": float(np.max(
                attitude_deviation(problem.robot, traj.q)))}  # fmt: skip
        details = {
            "method": s.method,
            "start_configuration": q0.tolist(),
            "singular": bool(run.singular[b]),
            "rule": None if fired is None else {"kind": fired[0].value, "time_s": fired[1]},
            "total_energy_J": float(run.integrals["total_energy"][b]),
            "kinetic_energy_integral_Js": float(run.integrals["kinetic_energy_integral"][b]),
            "max_tracking_error_m": float(np.nanmax(run.series["tracking_error"][b])),
            "prediction_updates": None if not hasattr(secondary, "update_times") else {
                "count": len(secondary.update_times),
                "first_s": _first_times(secondary),
                "median_s": float(np.median(secondary.update_times)),
                "p99_s": float(np.percentile(secondary.update_times, 99)),
                "failures": secondary.failures,
            },
            "indices": {
                name: {"min": float(np.nanmin(run.series[name][b])),
                       "max": float(np.nanmax(run.series[name][b]))}
                for name in run.series if name in INDEX_NAMES
            },
            **floating,
        }  # fmt: skip
        return Result(
            planner=f"local:{s.method}",
            status=status,
            trajectory=traj,
            evaluation=ev,
            message=message,
            timings={"solve": elapsed},
            details=details,
            problem=problem,
        )

    def _status(self, ev, singular: bool, fired) -> tuple[Status, str]:
        """Singular (a singularity rule fired), stopped, off the path, discontinuous (off the path
        between the nodes), infeasible (a limit of the problem violated), discontinuous (a
        step beyond the robot's velocity limit) or success."""
        summary = ev.summary()
        if singular:
            return Status.SINGULAR, f"singular: rule {fired[0].value} fired at t = {fired[1]:.4g} s"
        if fired is not None:
            return Status.FAILED, f"stopped: rule {fired[0].value} fired at t = {fired[1]:.4g} s"
        if summary["max_tracking_norm"] > self.settings.tracking_tolerance:
            error = summary["max_tracking_norm"]
            return Status.FAILED, f"tracking error {error:.3g} (m or rad) above tolerance"
        tol, c = self.settings.tracking_tolerance, ev.continuity
        if c.leaves_path(tol):
            return Status.DISCONTINUOUS, c.message(tol)
        if summary["max_limit_violation"] > 1e-6:
            worst = max(ev.violations, key=ev.violations.get)
            return (
                Status.INFEASIBLE,
                f"tracks the task; limit {worst} violated by {ev.violations[worst]:.3g}",
            )
        if not c.ok(tol):  # a step beyond the robot's velocity limit (the problem states none)
            return Status.DISCONTINUOUS, c.message(tol)
        return Status.SUCCESS, f"{self.settings.method} tracks the task"
