"""The ``local`` planner: one local method (LSV, LMKE, LSE) stepped along the problem's task."""

from __future__ import annotations

import time
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from ikopt.evaluation import JointTrajectory, evaluate
from ikopt.local.engine import EngineSettings, RuleKind, StopRule, run_batch
from ikopt.local.indices import INDEX_NAMES
from ikopt.local.methods import METHODS
from ikopt.planners.base import Planner, Result, Status
from ikopt.planners.sizes import MAX_STEPS, check_bytes, check_count, check_grid
from ikopt.problem.problem import Problem
from ikopt.settings import Settings, field, non_negative, positive


class MethodKind(Enum):
    LSV = "lsv"  # Moore-Penrose pseudoinverse (eq. 3-9)
    LMKE = "lmke"  # inertia-weighted pseudoinverse (eq. 5-1)
    LSE = "lse"  # torque-minimising accelerations (eq. 5-4, corrected)
    PMKE = "pmke"  # predictive minimisation of kinetic energy (§6.2)
    PMCI = "pmci"  # predictive minimisation of the configuration index KI (eq. 5-15)
    PMKE_GLOBAL = "pmke_global"  # PMKE with a multi-start first prediction (issue 18)


#: The predictive methods (a prediction NLP steering LSV's null space).
PREDICTIVE = (MethodKind.PMKE, MethodKind.PMCI, MethodKind.PMKE_GLOBAL)


@dataclass(frozen=True)
class LocalSettings(Settings):
    method: MethodKind = field(doc="lsv, lmke, lse, pmke, pmci or pmke_global")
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
    horizon: int | None = field(
        None, check=positive, reason="must be positive",
        doc="PMKE/PMCI prediction samples h (default Table 6-2: 2 for PMKE, 1 for PMCI; "
        "pmke_global: 20)",
    )  # fmt: skip
    prediction_step: float | None = field(
        None, unit="[s]", check=positive, reason="must be positive",
        doc="PMKE/PMCI dT (default Table 6-2: 0.1; pmke_global: the whole remaining path, "
        "dT = (T - t) / h at every update)",
    )  # fmt: skip
    update_interval: float = field(0.05, unit="[s]", check=positive, reason="must be positive",
                                   doc="PMKE/PMCI I (Table 6-2)")  # fmt: skip
    tracking_weight: float = field(1e4, unit="[J/m^2]", check=positive, reason="must be positive",
                                   doc="Q of eq. 6-1 (the thesis gives no value)")  # fmt: skip
    hard_tracking: bool = field(False, doc="PMKE/PMCI: tracking as a constraint, not a penalty")
    freeze: bool = field(False, doc="PMKE/PMCI: the thesis's end (no update in the last window)")
    ki_coefficients: tuple[float, float] = field(
        (31.0116, 0.1234), doc="PMCI: KI = a * dynamic manipulability + b * condition number"
    )
    start_candidates: int | None = field(
        None, check=positive, reason="must be positive",
        doc="pmke_global: weighted-pseudoinverse rollouts scored for the first prediction "
        "(default 1024; ikopt.local.predictive_variants)",
    )  # fmt: skip
    start_solves: int | None = field(
        None, check=positive, reason="must be positive",
        doc="pmke_global: Ipopt solves of the best-scored rollouts (default 8)",
    )  # fmt: skip
    min_prediction_step: float | None = field(
        None, unit="[s]", check=positive, reason="must be positive",
        doc="PMKE/PMCI/pmke_global: no update once the remaining time is below horizon times "
        "this, the shrinking window's smallest step (default 0.002; pmke_global: 0.005); the "
        "last spline runs to the end",
    )  # fmt: skip
    warm_start_projection: int | None = field(
        None, check=lambda k: k >= 0, reason="cannot be negative",
        doc="pmke_global: Gauss-Newton iterations moving an update's warm start onto the path "
        "(default 0: the previous prediction's samples as they are; PMKE's: 3)",
    )  # fmt: skip
    prediction_iterations: int | None = field(
        None, check=positive, reason="must be positive",
        doc="PMKE/PMCI/pmke_global: SQP iterations per update at most (default 20)",
    )  # fmt: skip
    ki_file: Path | None = field(
        None, doc="PMCI: read (a, b) from this KI file (ki.yaml of `ikopt workspace`), relative "
        "to the run config; replaces ki_coefficients",
    )  # fmt: skip

    def prediction(self):
        """The PMKE/PMCI prediction settings (None for the other methods)."""
        from ikopt.local.predictive import PredictionSettings

        if self.method not in PREDICTIVE:
            return None
        pmci = self.method is MethodKind.PMCI
        glob = self.method is MethodKind.PMKE_GLOBAL
        return PredictionSettings(
            horizon=self.horizon or (20 if glob else 1 if pmci else 2),
            step=self.prediction_step or (np.inf if glob else 0.1),
            interval=self.update_interval,
            tracking_weight=self.tracking_weight,
            hard_tracking=self.hard_tracking,
            freeze=self.freeze,
            cost="indices" if pmci else "kinetic",
            ki=self.ki_coefficients,
            max_iter=self.prediction_iterations or PredictionSettings.max_iter,
            min_step=self.min_prediction_step or (0.005 if glob else 0.002),
            hessian="samples" if glob else "graph",
        )

    def global_start(self):
        """pmke_global's first-prediction settings (None for the other methods)."""
        from ikopt.local.predictive_variants import GlobalStartSettings

        if self.method is not MethodKind.PMKE_GLOBAL:
            return None
        given = {"candidates": self.start_candidates, "solves": self.start_solves,
                 "projection": self.warm_start_projection}  # fmt: skip
        return GlobalStartSettings(**{k: v for k, v in given.items() if v is not None})

    def validate(self) -> None:
        for key in ("start_candidates", "start_solves", "warm_start_projection"):
            if getattr(self, key) is not None and self.method is not MethodKind.PMKE_GLOBAL:
                self.fail(
                    key, getattr(self, key), f"only for pmke_global (not {self.method.value})"
                )
        if self.prediction_iterations is not None and self.method not in PREDICTIVE:
            self.fail("prediction_iterations", self.prediction_iterations,
                      f"only for the predictive methods (not {self.method.value})")  # fmt: skip
        if self.avoidance_gain and self.method is MethodKind.LSE:
            self.fail("avoidance_gain", self.avoidance_gain,
                      "obstacle avoidance needs a velocity-level method (not lse)")  # fmt: skip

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
                f"the local method {s.method.value} cannot hold a fixed end configuration; "
                "use ibgkp",
            )  # fmt: skip
        if problem.robot.floating_base:
            problem.fail(
                "robot", problem.robot.name,
                f"robot {problem.robot.name} has a floating base; the local methods need a fixed one",
            )  # fmt: skip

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
        prediction = s.prediction()
        method = METHODS["lsv" if prediction else s.method.value](damping=s.damping)
        clearance = problems[0].constraint("clearance")
        scene = None if clearance is None else clearance.scene
        engine = EngineSettings(
            dt=s.dt, feedback_gain=s.feedback_gain, rules=s.rules(scene is not None),
            indices=s.indices, friction=problems[0].uses_friction, avoidance=s.avoidance(0.0 if scene is None else scene.margin),
        )  # fmt: skip
        q0 = np.array([start_configuration(p) for p in problems])
        secondary = None
        if prediction is not None:
            from ikopt.local.predictive import PredictiveSecondary
            from ikopt.local.predictive_variants import GlobalPredictiveSecondary

            first = s.global_start()
            if first is None:
                secondary = PredictiveSecondary(robot, tasks, prediction, s.dt, scene)
            else:
                secondary = GlobalPredictiveSecondary(robot, tasks, prediction, s.dt, first, scene)
        run = run_batch(robot, method, tasks, q0, engine, secondary=secondary, progress=progress,
                        scene=scene)  # fmt: skip
        elapsed = time.perf_counter() - start
        return [self._result(p, run, b, q0[b], secondary, elapsed) for b, p in enumerate(problems)]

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
        details = {
            "method": s.method.value,
            "start_configuration": q0.tolist(),
            "singular": bool(run.singular[b]),
            "rule": None if fired is None else {"kind": fired[0].value, "time_s": fired[1]},
            "total_energy_J": float(run.integrals["total_energy"][b]),
            "kinetic_energy_integral_Js": float(run.integrals["kinetic_energy_integral"][b]),
            "max_tracking_error_m": float(np.nanmax(run.series["tracking_error"][b])),
            "prediction_updates": None if secondary is None else {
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
        }  # fmt: skip
        return Result(
            planner=f"local:{s.method.value}",
            status=status,
            trajectory=traj,
            evaluation=ev,
            message=message,
            timings={"solve": elapsed},
            details=details,
            problem=problem,
        )

    def _status(self, ev, singular: bool, fired) -> tuple[Status, str]:
        """Singular (a singularity rule fired), stopped, off the path, infeasible or success."""
        summary = ev.summary()
        if singular:
            return Status.SINGULAR, f"singular: rule {fired[0].value} fired at t = {fired[1]:.4g} s"
        if fired is not None:
            return Status.FAILED, f"stopped: rule {fired[0].value} fired at t = {fired[1]:.4g} s"
        if summary["max_tracking_norm"] > self.settings.tracking_tolerance:
            error = summary["max_tracking_norm"]
            return Status.FAILED, f"tracking error {error:.3g} (m or rad) above tolerance"
        if summary["max_limit_violation"] > 1e-6:
            worst = max(ev.violations, key=ev.violations.get)
            return (
                Status.INFEASIBLE,
                f"tracks the task; limit {worst} violated by {ev.violations[worst]:.3g}",
            )
        return Status.SUCCESS, f"{self.settings.method.value} tracks the task"
