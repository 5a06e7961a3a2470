"""The :class:`Problem`: robot + task + costs + constraints + boundary conditions."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from numbers import Real

import numpy as np

from ikopt.constraints.base import Constraint
from ikopt.costs.base import Cost, objective
from ikopt.errors import ProblemError, TaskError
from ikopt.model.robot import Robot
from ikopt.problem.timing import FixedTiming, Timing
from ikopt.task.base import Task
from ikopt.task.projection import BatchProjector, sampling_box, solve_ik

#: How far a start configuration's task value may be from the task's start (its error norm).
START_TOLERANCE = 1e-6


def distance_phrase(task: Task, error: float) -> str:
    """How far the closest configuration found is, in the task's units."""
    if task.orientation_rows:
        return f"the closest pose found is {error:.4g} away (the larger of m and rad)"
    return f"the closest end-effector position found is {error:.4g} m away"


def reach(robot: Robot, task: Task, target: np.ndarray, fail) -> np.ndarray:
    """A configuration whose task value is ``target``: within the joint limits when there is
    one, else any; ``fail(key, value, reason)`` is called when the target is out of reach."""
    sol = solve_ik(robot, task, target, restarts=48, respect_limits=True)
    if not sol.converged:
        sol = solve_ik(robot, task, target, restarts=48)
    if not sol.converged or sol.error > START_TOLERANCE:
        fail(
            "task.start", np.asarray(target).tolist(),
            f"out of reach of {robot.name} ({distance_phrase(task, sol.error)})",
        )  # fmt: skip
    return sol.q


#: A start whose closest configuration found by the batched projections is farther than this
#: (its error norm, m or rad) is out of reach without the slower inverse kinematics.
OUT_OF_REACH = 1e-3

#: Reference samples the reach check of the whole path takes.
REACH_SAMPLES = 64


def check_path_reach(
    robot: Robot, task: Task, q_start: np.ndarray, fail, samples: int = REACH_SAMPLES
):
    """Check that the whole path is within reach: follow the reference at ``samples`` times by
    Gauss-Newton continuation from ``q_start``; where the continuation loses the path, look for
    any configuration on that sample (a batch of projections from random configurations).
    ``fail(key, value, reason)`` names the first unreachable time and point."""
    t = np.linspace(0.0, task.duration, samples + 1)
    ref = task.reference(t).value
    follow = BatchProjector(robot, task, 1)
    q = np.asarray(q_start, dtype=float)[None]
    for k in range(1, len(t)):
        q_next, err = follow(
            q, ref[k], iterations=20, regularization=1e-9, max_step=0.5, tol=START_TOLERANCE * 1e-3
        )
        if err[0] <= START_TOLERANCE:
            q = q_next
            continue
        found, closest = reachable(robot, task, ref[k])
        if not found:
            point = task.reference_points(t[k : k + 1])[0]
            fail(
                "task", {"t_s": round(float(t[k]), 6), "point_m": np.round(point, 6).tolist()},
                f"the path leaves the reach of {robot.name} at t = {t[k]:.4g} s "
                f"({distance_phrase(task, closest)})",
            )  # fmt: skip
        q = found[None]


def reachable(robot: Robot, task: Task, target: np.ndarray, starts: int = 64, seed: int = 0):
    """(a configuration on ``target`` or None, the smallest error norm found): projections of
    ``starts`` random configurations within the sampling box, in one batch."""
    lo, hi = sampling_box(robot)
    rng = np.random.default_rng(seed)
    Q = rng.uniform(lo, hi, size=(starts, robot.nq)) if robot.nq == robot.nv else np.array(
        [robot.neutral()] * starts
    )  # fmt: skip
    Q, err = BatchProjector(robot, task, starts)(Q, target, iterations=40, regularization=1e-9,
                                                 max_step=0.5)  # fmt: skip
    best = int(np.argmin(err))
    return (Q[best] if err[best] <= START_TOLERANCE else None), float(err[best])


class InitialKind(Enum):
    """How the start configuration is chosen: ``free`` (an optimisation variable on the start
    point's self-motion manifold), ``fixed`` (given) or ``cyclic`` (q(T) = q(0), free)."""

    FREE = "free"
    FIXED = "fixed"
    CYCLIC = "cyclic"


@dataclass(frozen=True)
class InitialCondition:
    """Boundary conditions at t = 0: ``configuration`` q0 [rad] is required when fixed (and a seed
    otherwise); ``zero_velocity`` imposes qd(0) = 0 [rad/s]."""

    kind: InitialKind = InitialKind.FREE
    configuration: np.ndarray | None = None
    zero_velocity: bool = True


@dataclass(frozen=True)
class FinalCondition:
    """Boundary condition at t = T: ``configuration`` q(T) [rad], a fixed end configuration
    (its task value must be the path's end; a pick-and-place motion between two given
    configurations), or None for a free end (any configuration on the end's self-motion
    manifold, the default)."""

    configuration: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Problem:
    """What a planner solves: track ``task`` exactly with ``robot`` minimising the weighted sum of
    ``costs`` under ``constraints``.

    Args:
        name: a label for reports.
        robot: the arm.
        task: the reference its frame tracks.
        costs: ``(weight, Cost)`` pairs (a bare :class:`Cost` is weight 1).
        constraints: path constraints (:mod:`ikopt.constraints`).
        initial: boundary conditions at t = 0.
        final: the boundary condition at t = T (a free end by default).
        source: the file the problem came from ("" when built in Python); errors name it.
        seed_configuration: a configuration on the task's start [rad], used as a seed (found by
            inverse kinematics when not given).
        check_reach: refuse a path that leaves the arm's reach (:func:`check_path_reach`);
            False for a singularity study.
        timing: the time law along the path (:mod:`ikopt.problem.timing`): the task's own
            (:class:`FixedTiming`, the default) or free at every node (:class:`FreeTiming`).
    """

    name: str
    robot: Robot
    task: Task
    costs: tuple[tuple[float, Cost], ...]
    constraints: tuple[Constraint, ...] = ()
    initial: InitialCondition = InitialCondition()
    final: FinalCondition = FinalCondition()
    source: str = ""
    description: str = ""
    seed_configuration: np.ndarray | None = field(default=None, compare=False)
    check_reach: bool = True
    timing: Timing = FixedTiming()

    def __post_init__(self) -> None:
        self._check_types()
        costs = self.costs if isinstance(self.costs, Sequence) else (self.costs,)
        pairs = []
        for k, c in enumerate(costs):
            if isinstance(c, Cost):
                c = (1.0, c)
            if not isinstance(c, Sequence) or isinstance(c, str) or len(c) != 2:
                self.fail(f"costs[{k}]", c, "expected a Cost or a (weight, Cost) pair")
            w, c = c
            if not isinstance(c, Cost):
                self.fail(f"costs[{k}]", c, "expected a Cost or a (weight, Cost) pair")
            if isinstance(w, bool) or not isinstance(w, Real) or not np.isfinite(w) or w <= 0:
                self.fail(f"costs[{k}].weight", w, "must be a positive number [-]")
            pairs.append((float(w), c))
        if not pairs:
            self.fail("costs", [], "a problem needs at least one cost")
        object.__setattr__(self, "costs", tuple(pairs))
        for k, c in enumerate(self.constraints):
            if not isinstance(c, Constraint):
                self.fail(f"constraints[{k}]", c, "expected a Constraint")
            reason = c.mismatch(self.robot)
            if reason is not None:
                self.fail(f"constraints[{k}]", c, reason)
        object.__setattr__(self, "constraints", tuple(self.constraints))
        self._check_actuators()
        if self.initial.kind is InitialKind.FIXED and self.initial.configuration is None:
            self.fail("initial.configuration", None, "a fixed start needs its configuration")
        self._check_final()
        self._check_timing()
        start = self.seed_configuration
        if start is None:
            start = self.initial.configuration
        if start is None:
            # a quick start on the path (batched projections) so that a path out of reach is
            # refused before the slower inverse kinematics of the seed below; a start clearly
            # out of reach is refused here (the inverse kinematics' 96 restarts took 15-30 s
            # to find the same)
            start, closest = reachable(self.robot, self.task, self.task.start_value)
            if start is None and not closest <= OUT_OF_REACH:  # NaN: not reached either
                self.fail(
                    "task.start", np.asarray(self.task.start_value).tolist(),
                    f"out of reach of {self.robot.name} ({distance_phrase(self.task, closest)})",
                )  # fmt: skip
        if self.check_reach and start is not None:
            check_path_reach(self.robot, self.task, start, self.fail)
        if self.seed_configuration is None:
            seed = self.initial.configuration
            if seed is None:
                seed = reach(self.robot, self.task, self.task.start_value, self.fail)
            object.__setattr__(self, "seed_configuration", np.asarray(seed, dtype=float))

    def _check_types(self) -> None:
        """The arguments' types, checked before anything uses them (a robot's name where a
        :class:`Robot` is expected, a cost's name where a :class:`Cost` is)."""
        if not isinstance(self.name, str):
            self.fail("name", self.name, "expected a string")
        if not isinstance(self.robot, Robot):
            hint = (f" (ikopt.load_robot({self.robot!r}) gives it)"
                    if isinstance(self.robot, str) else "")  # fmt: skip
            self.fail("robot", self.robot, f"expected a Robot{hint}")
        if not isinstance(self.task, Task):
            self.fail("task", self.task, "expected a Task (ikopt.PositionTask, ikopt.PoseTask, ...)")
        if isinstance(self.costs, str):
            self.fail("costs", self.costs,
                      "expected a Cost or (weight, Cost) pairs, not a name (e.g. "
                      "ikopt.KineticEnergy())")  # fmt: skip
        if isinstance(self.constraints, (str, Constraint)) or not isinstance(
            self.constraints, Sequence
        ):
            self.fail("constraints", self.constraints, "expected a list of Constraints")
        for key, value, cls in (("initial", self.initial, InitialCondition),
                                ("final", self.final, FinalCondition)):  # fmt: skip
            if not isinstance(value, cls):
                self.fail(key, value, f"expected an {cls.__name__}" if key == "initial"
                          else f"expected a {cls.__name__}")  # fmt: skip
        if not isinstance(self.initial.kind, InitialKind):
            self.fail("initial.kind", self.initial.kind, "expected an InitialKind")
        q0 = self.initial.configuration
        if q0 is not None:
            try:
                q0 = np.array(q0, dtype=float)
            except (TypeError, ValueError):
                self.fail("initial.configuration", q0, f"expected {self.robot.nq} numbers [rad]")
            if q0.shape != (self.robot.nq,) or not np.all(np.isfinite(q0)):
                self.fail("initial.configuration", q0.tolist(),
                          f"expected {self.robot.nq} finite numbers [rad]")  # fmt: skip
            object.__setattr__(self, "initial", InitialCondition(
                self.initial.kind, q0, self.initial.zero_velocity))  # fmt: skip
        seed = self.seed_configuration
        if seed is not None:
            try:
                seed = np.array(seed, dtype=float)
            except (TypeError, ValueError):
                self.fail("seed_configuration", seed, f"expected {self.robot.nq} numbers [rad]")
            if seed.shape != (self.robot.nq,) or not np.all(np.isfinite(seed)):
                self.fail("seed_configuration", seed.tolist(),
                          f"expected {self.robot.nq} finite numbers [rad]")  # fmt: skip
            object.__setattr__(self, "seed_configuration", seed)

    def _check_actuators(self) -> None:
        """Costs and constraints on the motors need the robot's actuator model."""
        if self.robot.actuators is not None:
            return
        reason = f"needs the actuator model of robot {self.robot.name} (robot.actuators)"
        for k, (_, c) in enumerate(self.costs):
            if c.requires_actuators:
                self.fail(f"costs[{k}]", c.name, reason)
        for k, c in enumerate(self.constraints):
            if c.requires_actuators:
                self.fail(f"constraints[{k}]", c.name, reason)

    def _check_final(self) -> None:
        """A fixed end configuration: robot.nq finite values [rad], not with a cyclic start
        (q(T) = q(0) already), on the path's end (its task error within START_TOLERANCE, the
        task's tracking norm) and within the joint position box when there is one. Stored as a
        float array."""
        q = self.final.configuration
        if q is None:
            return
        key, nq = "final.configuration", self.robot.nq
        try:
            q = np.array(q, dtype=float)
        except (TypeError, ValueError):
            self.fail(key, q, f"expected {nq} numbers [rad]")
        shown = q.tolist()
        if q.shape != (nq,):
            self.fail(key, shown, f"expected {nq} values (one per coordinate of {self.robot.name})")
        if not np.all(np.isfinite(q)):
            self.fail(key, shown, "expected finite numbers")
        if self.initial.kind is InitialKind.CYCLIC:
            self.fail(key, shown, "a cyclic problem ends where it starts (q(T) = q(0)); "
                      "a fixed end configuration cannot be given with it")  # fmt: skip
        task = self.task
        off = float(task.tracking_norm(task.error(self.robot, q, task.end_value)))
        if off > START_TOLERANCE:
            unit = "(the larger of m and rad)" if task.orientation_rows else "m"
            self.fail(key, shown, f"its task value is {off:.4g} {unit} off the path's end "
                      f"(t = {task.duration:g} s)")  # fmt: skip
        box = self.position_bounds()
        if box is not None:
            outside = np.flatnonzero((q < box[0]) | (q > box[1]))
            if outside.size:
                j = int(outside[0])
                self.fail(key, shown, f"joint {j + 1} = {q[j]:.6g} rad is outside the joint "
                          f"position box [{box[0][j]:.6g}, {box[1][j]:.6g}]")  # fmt: skip
        object.__setattr__(self, "final", FinalCondition(q))

    def _check_timing(self) -> None:
        """A :class:`Timing`; a free one needs a path with a geometric form
        (:class:`~ikopt.task.path.GeometricPath`) and no rest on a cyclic problem."""
        timing = self.timing
        if not isinstance(timing, Timing):
            self.fail("timing", timing, "expected FixedTiming() or FreeTiming(...)")
        if not timing.free:
            return
        from ikopt.task.path import GeometricPath

        try:
            GeometricPath(self.task)
        except TaskError as exc:
            self.fail("timing.kind", timing.kind, str(exc))
        if self.initial.kind is InitialKind.CYCLIC and timing.rest:
            self.fail("timing.rest", True, "a cyclic problem has no ends to rest at")

    @property
    def fixed_end(self) -> bool:
        """Whether the end configuration q(T) is given (:class:`FinalCondition`)."""
        return self.final.configuration is not None

    # -- errors --------------------------------------------------------------------------------
    @property
    def where(self) -> str:
        """How errors name this problem: its file, else ``problem NAME``."""
        return self.source or f"problem {self.name!r}"

    def fail(self, key: str, value, reason: str):
        """Raise the one-line :class:`~ikopt.errors.ProblemError` ``WHERE: KEY = VALUE: reason``."""
        raise ProblemError(self.where, key, value, reason)

    # -- derived ---------------------------------------------------------------------------------
    @property
    def objective(self) -> Cost:
        """The weighted sum of the costs as one :class:`Cost`."""
        return objective(self.costs)

    @property
    def cost_names(self) -> list[str]:
        return [c.name for _, c in self.costs]

    @property
    def uses_friction(self) -> bool:
        """Whether the problem's torques include viscous friction (a cost says so)."""
        return any(c.friction for _, c in self.costs)

    @property
    def redundancy(self) -> int:
        """Degrees of redundancy of the actuated joints with respect to the task."""
        return self.robot.n_actuated - self.task.dim

    def position_bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The tightest joint position box [rad] of the constraints, or None."""
        boxes = [b for b in (c.position_bounds() for c in self.constraints) if b is not None]
        if not boxes:
            return None
        lo = np.max([b[0] for b in boxes], axis=0)
        hi = np.min([b[1] for b in boxes], axis=0)
        return lo, hi

    def path_constraints(self) -> list[Constraint]:
        """The constraints that are not variable bounds."""
        return [c for c in self.constraints if c.position_bounds() is None]

    def constraint(self, name: str) -> Constraint | None:
        """The constraint named ``name``, if the problem has one."""
        return next((c for c in self.constraints if c.name == name), None)

    def describe(self) -> dict:
        return {
            "name": self.name,
            "source": self.source,
            "robot": self.robot.name,
            **(
                {}
                if self.robot.actuators is None
                else {"actuators": self.robot.actuators.describe()}
            ),
            "task": self.task.describe(),
            "cost": [{"weight": w, **c.describe()} for w, c in self.costs],
            "constraints": [c.describe() for c in self.constraints],
            "initial": {
                "kind": self.initial.kind.value,
                "configuration": None
                if self.initial.configuration is None
                else self.initial.configuration.tolist(),
                "zero_velocity": self.initial.zero_velocity,
            },
            # only when given: a free end describes every problem as before (result folders
            # compare a rebuilt problem's description with the one they recorded)
            **(
                {"final": {"configuration": self.final.configuration.tolist()}}
                if self.fixed_end
                else {}
            ),
            # only when free, for the same reason
            **({"timing": self.timing.describe()} if self.timing.free else {}),
        }
