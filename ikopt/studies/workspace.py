"""The straight-path workspace study (thesis §5.3-5.4): from one start point x0 and one initial
configuration, D constant-speed lines (eq. 3-35) 2 pi / D apart (512 lines pi/256 apart in the
thesis) for a planar task, or in D directions spread evenly over the sphere (a Fibonacci
lattice) for a spatial one (a 7-joint arm's position task on the 3 world axes, each start
configuration from its own end-effector point), each run with one local method on the batched engine until a stop rule fires (joint
speed > 2 rad/s or tracking error > 0.03 m, ERRATA.md) or the maximum duration ends it. Every
``log_every``-th node of every line is kept: the end-effector position, the kinetic energy, the
running total energy (eq. 5-5) and the five kinematic indices of §5.3.3. Where each line ends is
the reach boundary.

A *workspace* is one (configuration, method) pair; the lines of every workspace are cut into
batches of ``lines_per_batch`` neighbouring directions (neighbours end at similar lengths, so a
batch stops stepping soon after its own lines end; on the sphere, consecutive lattice points
share a latitude band). Every batch is a task of :mod:`ikopt.execution`: in this process, in
local processes or on a Dask cluster, each finished batch stored in the output folder as it
arrives (``--resume`` runs only the others).

The runner is chosen by the robot: a fixed base runs :func:`ikopt.local.engine.run_batch` with
:data:`ikopt.local.methods.METHODS`; a floating base (``Robot.floating_base``) runs
``ikopt.local.floating.run_floating_batch`` with the method names of :data:`FLOATING_METHODS`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ikopt.execution import (
    Executor,
    RecordStore,
    fingerprint,
    local_executor,
    run_tasks,
)
from ikopt.local.engine import EngineSettings, RuleKind, StopRule, run_batch
from ikopt.local.indices import INDEX_NAMES
from ikopt.local.methods import METHODS
from ikopt.model.robot import Robot
from ikopt.task import Line, PositionTask, Task
from ikopt.task.profile import ConstantSpeedProfile

#: Local methods of a free-floating arm (thesis §5.5): the attitude-constrained square Jacobian
#: (eq. 5-16) with LSV or LSE, and the reaction-wheel-augmented Jacobian (eq. 5-17) with LMKE.
FLOATING_METHODS = ("lsv_attitude", "lse_attitude", "lmke_wheel")

#: What a line's ``rule`` says when no stop rule fired before ``max_duration``.
MAX_DURATION = "max_duration"

#: Per-node quantities a workspace keeps (those the runner logs): kinetic energy [J], running
#: total energy (eq. 5-5) [J] and the kinematic indices.
POINT_SERIES = ("kinetic_energy", "total_energy", *INDEX_NAMES)


@dataclass(frozen=True)
class LineDirections:
    """The D line directions of a study: unit vectors (D, m) in the task space, their azimuth
    [rad] (angle in the x-y plane from +x) and, for a spatial task, elevation [rad] (from the
    x-y plane). Planar tasks: D angles k 2 pi / D. Spatial tasks (m = 3): the Fibonacci lattice
    of D points on the unit sphere (z_k = 1 - (2k + 1) / D, azimuth k pi (3 - sqrt 5)), whose
    points each stand for the same solid angle 4 pi / D."""

    vectors: np.ndarray
    azimuth: np.ndarray
    elevation: np.ndarray

    @property
    def spatial(self) -> bool:
        return self.vectors.shape[1] == 3

    def __len__(self) -> int:
        return len(self.vectors)


def fibonacci_sphere(count: int) -> np.ndarray:
    """``count`` unit vectors (count, 3) of the Fibonacci lattice on the sphere."""
    k = np.arange(count)
    z = 1.0 - (2 * k + 1) / count
    r = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
    phi = k * np.pi * (3.0 - np.sqrt(5.0))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def line_directions(count: int, m: int) -> LineDirections:
    """The directions of ``count`` lines in an m-dimensional task space (m = 2: the circle,
    first along +x; m = 3: the Fibonacci sphere)."""
    if m == 3:
        u = fibonacci_sphere(count)
        azimuth = np.mod(np.arctan2(u[:, 1], u[:, 0]), 2 * np.pi)
        return LineDirections(u, azimuth, np.arcsin(np.clip(u[:, 2], -1.0, 1.0)))
    if m != 2:
        raise ValueError(f"a workspace study needs a planar or spatial position task, m = {m}")
    angles = np.arange(count) * (2 * np.pi / count)
    u = np.column_stack([np.cos(angles), np.sin(angles)])
    return LineDirections(u, angles, np.zeros(count))


def line_tasks(
    start: np.ndarray, directions: np.ndarray, speed: float, duration: float, axes: tuple[int, ...]
) -> list[PositionTask]:
    """Position tasks on the world ``axes``: constant-speed lines [m/s] from ``start`` [m] along
    each row of ``directions``."""
    profile = ConstantSpeedProfile(speed, duration)
    return [
        PositionTask(Line(start=start, direction=u, profile=profile), axes=axes) for u in directions
    ]


def engine_settings(cfg) -> EngineSettings:
    """Engine settings of a workspace config: the two stop rules, indices every log_every-th
    node, no power rule (the thesis's workspace analysis has none), the march compiled
    (:mod:`ikopt.local.compiled_march`: a batch steps until its longest line stops)."""
    rules = (
        StopRule(RuleKind.JOINT_SPEED, cfg.joint_speed_limit, singular=False),
        StopRule(RuleKind.TRACKING_ERROR, cfg.tracking_error_limit, singular=False),
    )
    return EngineSettings(
        dt=cfg.dt, feedback_gain=cfg.feedback_gain, rules=rules, log_every=cfg.log_every,
        indices=True, threads=1, compiled_march=True,
    )  # fmt: skip


def run_lines(robot: Robot, method: str, tasks, q0, settings: EngineSettings, damping=0.0):
    """One batch of lines with the runner the robot needs (a :class:`BatchRun`)."""
    if robot.floating_base:
        from ikopt.local.floating import run_floating_batch

        return run_floating_batch(robot, method, tasks, q0, settings)
    return run_batch(robot, METHODS[method](damping=damping), tasks, q0, settings)


@dataclass
class LineRecord:
    """One line of one workspace. ``length`` [m] and ``duration`` [s] are up to the last node
    completed before the stop; ``end`` [m] is the reference point there (the end effector is
    within the tracking-error rule of it): a point of the reach boundary."""

    configuration: str
    method: str
    line: int
    angle: float  # [rad]
    rule: str  # joint_speed | tracking_error | solver | max_duration
    rule_time: float | None  # [s] when the rule fired (None: max_duration)
    duration: float  # [s]
    length: float  # [m]
    end: tuple[float, ...]  # [m]
    total_energy: float  # [J] eq. 5-5 over the completed nodes
    kinetic_energy_integral: float  # [J s]
    max_kinetic_energy: float  # [J] over the logged nodes
    nodes: int
    elevation: float | None = None  # [rad] from the x-y plane (spatial tasks only)


@dataclass
class WorkspaceRun:
    """One (configuration, method) workspace: its lines and every logged node of them as flat
    arrays: ``points['line']`` (line index), ``points['t']`` [s], ``points['x']`` (N, m) [m]
    (end effector from the logged q) and each of :data:`POINT_SERIES` present in the run."""

    configuration: str
    method: str
    q0: np.ndarray
    lines: list[LineRecord]
    points: dict[str, np.ndarray]
    cpu_s: float = 0.0
    start: np.ndarray | None = None  # [m] the start point of every line

    @property
    def label(self) -> str:
        return f"c{self.configuration}_{self.method}"

    def boundary(self) -> np.ndarray:
        """The reach boundary: every line's end point, in angle order (D, m) [m]."""
        return np.array([r.end for r in sorted(self.lines, key=lambda r: r.angle)])


@dataclass
class WorkspaceResult:
    workspaces: list[WorkspaceRun]
    start: np.ndarray | None  # [m] the common start point (None: each configuration's own)
    directions: int
    timings: dict = field(default_factory=dict)
    lines: LineDirections | None = None

    def get(self, configuration: str, method: str) -> WorkspaceRun:
        for w in self.workspaces:
            if w.configuration == configuration and w.method == method:
                return w
        raise KeyError((configuration, method))


# -- running ----------------------------------------------------------------------------------
def _task_values(task: Task, robot: Robot, q: np.ndarray) -> np.ndarray:
    """Task values of every row of q (N, nq) [rad] -> (N, value_size), one mapped CasADi call."""
    size = task.value_size
    if len(q) == 0:
        return np.zeros((0, size))
    fn = task.functions(robot).value.map(len(q))
    return np.asarray(fn(ca.DM(q.T))).T.reshape(len(q), size)


@dataclass(frozen=True)
class WorkspaceJob:
    """What every batch task shares (sent once to each worker): the study config, its
    (configuration, method) pairs, the line directions and the engine settings."""

    cfg: object
    pairs: tuple[tuple[str, str], ...]
    directions: LineDirections
    settings: EngineSettings


@dataclass(frozen=True)
class Batch:
    """One task: lines ``lo:hi`` of workspace ``w`` (an index into ``WorkspaceJob.pairs``)."""

    w: int
    lo: int
    hi: int


@dataclass
class BatchRecord:
    """A finished batch: its lines, its logged nodes (as :attr:`WorkspaceRun.points`) and the
    CPU time [s] it took."""

    lines: list[LineRecord]
    points: dict[str, np.ndarray]
    cpu_s: float


def run_batch_task(job: WorkspaceJob, batch: Batch) -> BatchRecord:
    """The task of one batch: every line of it on the engine (a pure function of its inputs)."""
    cfg = job.cfg
    robot = cfg.robot
    label, method = job.pairs[batch.w]
    lo, hi = batch.lo, batch.hi
    dirs = job.directions
    directions = dirs.vectors[lo:hi]
    q0, x0 = cfg.configurations[label], cfg.starts[label]
    tasks = line_tasks(x0, directions, cfg.speed, cfg.max_duration, robot.task_space.rows)
    start = time.process_time()
    run = run_lines(robot, method, tasks, np.tile(q0, (len(tasks), 1)), job.settings,
                    cfg.damping)  # fmt: skip
    records, columns = [], {k: [] for k in ("line", "t", "q", *POINT_SERIES)}
    for b in range(len(tasks)):
        last = max(int(run.nodes[b]) - 1, 0)  # the last node completed before the stop
        t_end = last * cfg.dt
        fired = run.fired[b]
        ke = run.series["kinetic_energy"][b]
        valid = np.isfinite(ke)
        valid[0] = False  # every line's node 0 is the common start point x0
        records.append(
            LineRecord(
                configuration=label, method=method, line=lo + b,
                angle=float(dirs.azimuth[lo + b]),
                rule=MAX_DURATION if fired is None else fired[0].value,
                rule_time=None if fired is None else fired[1],
                duration=t_end, length=cfg.speed * t_end,
                end=tuple(float(v) for v in x0 + cfg.speed * t_end * directions[b]),
                total_energy=float(run.integrals["total_energy"][b]),
                kinetic_energy_integral=float(run.integrals["kinetic_energy_integral"][b]),
                max_kinetic_energy=float(np.nanmax(ke)) if np.isfinite(ke).any() else 0.0,
                nodes=int(run.nodes[b]),
                **({"elevation": float(dirs.elevation[lo + b])} if dirs.spatial else {}),
            )
        )  # fmt: skip
        columns["line"].append(np.full(int(valid.sum()), lo + b, dtype=np.int32))
        columns["t"].append(run.t[valid])
        columns["q"].append(run.q[b, valid])
        for name in POINT_SERIES:
            if name in run.series:
                columns[name].append(run.series[name][b, valid])
    points = {k: np.concatenate(v) for k, v in columns.items() if v}
    points["x"] = _task_values(tasks[0], robot, points.pop("q"))
    return BatchRecord(records, points, time.process_time() - start)


def workspace_pairs(cfg) -> list[tuple[str, str]]:
    """(configuration label, method) of every workspace, in report order."""
    return [(c, m) for c in cfg.configurations for m in cfg.methods]


def batch_key(pair: tuple[str, str], lo: int) -> str:
    """The task key of the batch of ``pair`` starting at line ``lo``."""
    return f"c{pair[0]}_{pair[1]}_{lo:07d}"


def plan_batches(cfg) -> dict[str, Batch]:
    """Every batch of the study by task key, in report order (workspace, then line)."""
    per = cfg.lines_per_batch or cfg.directions
    pairs = workspace_pairs(cfg)
    return {
        batch_key(pair, lo): Batch(w, lo, min(lo + per, cfg.directions))
        for w, pair in enumerate(pairs)
        for lo in range(0, cfg.directions, per)
    }


def study_fingerprint(cfg) -> str:
    """What the batches' records depend on: robot, starts, configurations, methods, lines,
    engine settings (not the output, figures, processes or executor)."""
    doc = {k: getattr(cfg, k) for k in (
        "starts", "configurations", "methods", "directions", "speed", "dt", "max_duration",
        "joint_speed_limit", "tracking_error_limit", "log_every", "lines_per_batch", "damping",
        "feedback_gain")}  # fmt: skip
    doc["robot"] = (cfg.robot.name, cfg.robot.source, cfg.robot.nq)
    return fingerprint(doc)


def open_store(cfg, resume: bool, overwrite: bool = False) -> RecordStore:
    """The study's record store in ``cfg.out_dir/tasks`` (kept and checked with ``resume``;
    ``overwrite``: see :meth:`RecordStore.open`)."""
    return RecordStore.open(cfg.out_dir, "workspace", study_fingerprint(cfg), plan_batches(cfg),
                            resume, overwrite)  # fmt: skip


def warm_up(cfg, directions: LineDirections) -> None:
    """Build the robot's and the task's CasADi functions once, before workers are forked."""
    cfg.robot.symbolic  # noqa: B018
    label = next(iter(cfg.configurations))
    line_tasks(cfg.starts[label], directions.vectors[:1], cfg.speed, cfg.max_duration,
               cfg.robot.task_space.rows)[0].functions(cfg.robot)  # fmt: skip


def run_workspaces(
    cfg,
    processes: int = 1,
    progress=None,
    executor: Executor | None = None,
    store: RecordStore | None = None,
) -> WorkspaceResult:
    """Every (configuration, method) workspace of ``cfg`` (a
    :class:`~ikopt.config.loader.WorkspaceConfig`), its batches on ``executor`` (default: local
    processes, ``processes`` of them), each finished batch into ``store`` when given (those
    already there are not run again); ``progress(done, total)`` per finished batch."""
    wall = time.perf_counter()
    pairs = workspace_pairs(cfg)
    directions = line_directions(cfg.directions, len(cfg.robot.task_space.rows))
    batches = plan_batches(cfg)
    warm_up(cfg, directions)
    job = WorkspaceJob(cfg, tuple(pairs), directions, engine_settings(cfg))
    own = executor is None
    executor = executor or local_executor(processes)
    try:
        ran = run_tasks(executor, run_batch_task, job, batches, store, progress)
    finally:
        if own:
            executor.close()
    runs = []
    for w, (label, method) in enumerate(pairs):
        parts = [ran.values[k] for k, b in batches.items() if b.w == w]  # in line order
        keys = parts[0].points.keys()
        runs.append(
            WorkspaceRun(
                configuration=label, method=method, q0=cfg.configurations[label].copy(),
                lines=[r for p in parts for r in p.lines],
                points={k: np.concatenate([p.points[k] for p in parts]) for k in keys},
                cpu_s=float(sum(p.cpu_s for p in parts)), start=cfg.starts[label].copy(),
            )
        )  # fmt: skip
    timings = {"total": time.perf_counter() - wall, "batches": len(batches),
               "executor": executor.describe(), **ran.counts()}  # fmt: skip
    return WorkspaceResult(runs, cfg.start, cfg.directions, timings, directions)


def rule_counts(run: WorkspaceRun) -> dict[str, int]:
    """How many lines each stop rule (or the maximum duration) ended."""
    out: dict[str, int] = {}
    for r in run.lines:
        out[r.rule] = out.get(r.rule, 0) + 1
    return out


def reached_area(run: WorkspaceRun) -> float:
    """Area [m^2] of the star-shaped region bounded by the reach boundary (planar tasks)."""
    d = np.array([r.length for r in sorted(run.lines, key=lambda r: r.angle)])
    return (
        float(0.5 * np.sum(d * np.roll(d, -1)) * np.sin(2 * np.pi / len(d))) if len(d) > 2 else 0.0
    )


def reached_volume(run: WorkspaceRun) -> float:
    """Volume [m^3] of the star-shaped region bounded by the reach boundary (spatial tasks):
    each of the D lattice directions stands for the solid angle 4 pi / D, a cone of volume
    (4 pi / D) d^3 / 3."""
    d = np.array([r.length for r in run.lines])
    return float(4 * np.pi / len(d) * np.sum(d**3) / 3) if len(d) else 0.0
