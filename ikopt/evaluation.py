"""Evaluation of any joint trajectory against a problem: tracking, energies, torques, powers,
limit violations and the problem's objective. Every planner's result goes through here."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from ikopt.errors import IkoptError
from ikopt.model.central import Scheme
from ikopt.model.series import NodeSeries
from ikopt.problem.problem import InitialKind, Problem
from ikopt.transcription import differences


@dataclass(frozen=True)
class JointTrajectory:
    """Joint motion on a uniform grid: ``t`` (N+1,) [s], ``q`` (N+1, nq) [rad],
    ``qd`` and ``qdd`` (N+1, nv) [rad/s], [rad/s^2]; ``path_parameter`` (N+1,): where on the
    path each node is (a free-timing plan's s_k, :mod:`ikopt.problem.timing`; None: the task's
    own time law)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    path_parameter: np.ndarray | None = None

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    @staticmethod
    def from_positions(
        t: np.ndarray, q: np.ndarray, zero_initial: bool = True, cyclic: bool = False
    ) -> JointTrajectory:
        """Velocities and accelerations by the scheme of :mod:`ikopt.transcription.differences`."""
        t = np.asarray(t, dtype=float)
        q = np.asarray(q, dtype=float)
        dt = check_uniform(t)
        qd = differences.velocities(q, dt, zero_initial, cyclic)
        return JointTrajectory(t, q, qd, differences.accelerations(qd, dt, cyclic))


def check_uniform(t: np.ndarray) -> float:
    """The step [s] of a uniform time grid; raises if it is not uniform."""
    if t.ndim != 1 or len(t) < 3:
        raise IkoptError(f"a trajectory needs at least 3 time nodes (got {t.shape})")
    steps = np.diff(t)
    dt = float(steps.mean())
    if dt <= 0 or np.max(np.abs(steps - dt)) > 1e-9 * max(1.0, abs(t[-1])):
        raise IkoptError("the time grid must be uniform and increasing")
    return dt


@dataclass(frozen=True)
class Evaluation:
    """Per-node series (arrays over the N+1 nodes) and their integrals.

    x, x_ref: task values of the trajectory and of the reference; error (nodes, m): the task
    error in its tangent space; tracking_error: the task's tracking norm (the position error [m],
    or the larger of it and the orientation error [rad]; ``tracking_errors`` has every part with
    its unit); kinetic_energy [J]; tau, tau_friction [N m] (nodes x nv); power
    (nodes x nv) [W] from the torques the problem uses; cost_integrals: each cost of the problem
    by name; the integrals in [J s] and [N^2 m^2 s]; clearance (problems with obstacles): the
    worst clearance [m] of the constraint's rows at the nodes and where, and coal's exact one
    along the trajectory resampled 10x (:mod:`ikopt.scene.exact`).
    """

    trajectory: JointTrajectory
    x: np.ndarray
    x_ref: np.ndarray
    error: np.ndarray
    tracking_error: np.ndarray
    tracking_errors: dict[str, np.ndarray]
    kinetic_energy: np.ndarray
    tau: np.ndarray
    tau_friction: np.ndarray
    power: np.ndarray
    weights: np.ndarray
    objective: float
    cost_integrals: dict[str, float]
    violations: dict[str, float]
    series: NodeSeries | None = field(default=None, repr=False, compare=False)
    clearance: dict | None = None
    continuity: Continuity | None = None
    timing: dict | None = None

    def integral(self, cost) -> float:
        """The integral of any :class:`~ikopt.costs.Cost` along the trajectory (numeric)."""
        return cost.integral(self.series, self.weights)

    @property
    def kinetic_energy_integral(self) -> float:
        return float(self.weights @ self.kinetic_energy)

    @property
    def torque_integral(self) -> float:
        return float(self.weights @ np.sum(self.tau**2, axis=1))

    @property
    def torque_friction_integral(self) -> float:
        return float(self.weights @ np.sum(self.tau_friction**2, axis=1))

    def cumulative(self, series: np.ndarray) -> np.ndarray:
        """Running rectangle-rule integral of a per-node series."""
        return np.cumsum(self.weights * series)

    def summary(self) -> dict:
        out = {
            "objective": self.objective,
            "kinetic_energy_integral_Js": self.kinetic_energy_integral,
            "torque_integral_N2m2s": self.torque_integral,
            "torque_friction_integral_N2m2s": self.torque_friction_integral,
            "cost_integrals": self.cost_integrals,
            "max_tracking_error_m": float(self.tracking_errors["position_m"].max()),
            "rms_tracking_error_m": float(
                np.sqrt(np.mean(self.tracking_errors["position_m"] ** 2))
            ),
            "max_tracking_norm": float(self.tracking_error.max()),
        }
        for name, series in self.tracking_errors.items():
            if name != "position_m":
                out[f"max_tracking_error_{name}"] = float(series.max())
        out.update({
            "max_kinetic_energy_J": float(self.kinetic_energy.max()),
            "max_abs_torque_Nm": float(np.abs(self.tau).max()),
            "max_abs_joint_velocity_rad_s": float(np.abs(self.trajectory.qd).max()),
            "max_abs_power_W": float(np.abs(self.power).max()),
            "limit_violations": self.violations,
            "max_limit_violation": max(self.violations.values(), default=0.0),
        })  # fmt: skip
        if self.clearance is not None:
            out["clearance"] = self.clearance
        if self.continuity is not None:
            out["continuity"] = self.continuity.summary()
        if self.series is not None and self.series.robot.actuators is not None:
            out["electrical"] = electrical_summary(self.series, self.weights)
        if self.timing is not None:
            out["timing"] = self.timing
        return out


def electrical_summary(series: NodeSeries, weights: np.ndarray) -> dict:
    """The motors' energies [J] (exact, non-smooth evaluation; with the actuators' own
    regeneration, and with none and full recovery; central scheme, trapezoid rule), peak current
    [A] and voltage [V] per joint (at the central scheme's nodes too, where the current and
    voltage limits hold)."""
    from ikopt.costs import CopperLosses, ElectricalEnergy, PositiveWork

    motor = series.on_scheme(Scheme.CENTRAL)[0].motor
    out = {"electrical_energy_J": ElectricalEnergy().integral(series, weights)}
    for label, r in (("no_regeneration", 0.0), ("full_regeneration", 1.0)):
        out[f"electrical_energy_{label}_J"] = ElectricalEnergy(regeneration=r).integral(
            series, weights
        )
    out.update({
        "positive_work_J": PositiveWork().integral(series, weights),
        "copper_losses_J": CopperLosses().integral(series, weights),
        "peak_current_A": float(np.abs(motor.current).max()),
        "peak_voltage_V": float(np.abs(motor.voltage).max()),
        "peak_current_per_joint_A": np.abs(motor.current).max(axis=0).tolist(),
        "peak_voltage_per_joint_V": np.abs(motor.voltage).max(axis=0).tolist(),
    })  # fmt: skip
    return out


def evaluate(problem: Problem, traj: JointTrajectory) -> Evaluation:
    """Evaluate ``traj`` with Pinocchio's numeric algorithms (independent of the CasADi layer)."""
    robot = problem.robot
    if traj.q.shape[1] != robot.nq or traj.qd.shape[1] != robot.nv:
        raise IkoptError(
            f"trajectory has {traj.q.shape[1]} joint columns, robot {robot.name} has {robot.nq}"
        )
    cyclic = problem.initial.kind is InitialKind.CYCLIC
    task = problem.task
    ref_value = reference_values(problem, traj)
    x = task.values(robot, traj.q)
    error = task.difference(ref_value, x)
    grid = (traj.dt, problem.initial.zero_velocity and not cyclic, cyclic)
    series = NodeSeries(robot, traj.q, traj.qd, traj.qdd, grid)
    weights = differences.integral_weights(len(traj.t), traj.dt, cyclic)
    integrals = {c.name: c.integral(series, weights) for _, c in problem.costs}
    objective = sum(w * integrals[c.name] for w, c in problem.costs)
    viol = {c.name: c.violation(series) for c in problem.constraints}
    viol.update(boundary_violations(problem, traj))
    parts = task.tracking_errors(error)
    return Evaluation(
        trajectory=traj,
        x=x,
        x_ref=ref_value,
        error=error,
        tracking_error=task.tracking_norm(error),
        tracking_errors=parts,
        kinetic_energy=series.kinetic_energy,
        tau=series.tau,
        tau_friction=series.tau_friction,
        power=series.torque(problem.uses_friction) * traj.qd,
        weights=weights,
        objective=float(objective),
        cost_integrals=integrals,
        violations=viol,
        series=series,
        clearance=clearance_report(problem, traj),
        continuity=continuity(problem, traj.t, traj.q, traj.path_parameter),
        timing=timing_summary(problem, traj),
    )


def timing_summary(problem: Problem, traj: JointTrajectory) -> dict | None:
    """A free-timing motion's timing (None on the task's own law): the duration T [s], the path
    parameter s at the node times t [s] and its rate ds/dt (backward differences, zero at a
    start at rest, :func:`~ikopt.problem.timing.path_rates`), their units (the parameter's:
    [m] of arc length on lines and circles, [s] on waypoint splines), and the rate's peak."""
    if traj.path_parameter is None:
        return None
    from ikopt.problem.timing import path_rates
    from ikopt.task.path import GeometricPath

    unit = GeometricPath(problem.task).unit
    cyclic = problem.initial.kind is InitialKind.CYCLIC
    timing = problem.timing
    rest = problem.initial.zero_velocity or (timing.free and timing.at_rest(cyclic))
    s = np.asarray(traj.path_parameter, dtype=float)
    rate = path_rates(s, traj.dt, cyclic, rest)
    rate_unit = f"{unit}/s" if unit != "s" else "-"
    return {
        "kind": "free",
        "duration_s": float(traj.t[-1]),
        "parameter_unit": unit,
        "units": {"t": "s", "s": unit, "rate": rate_unit, "duration": "s"},
        "t_s": traj.t.tolist(),
        "s": s.tolist(),
        "rate": rate.tolist(),
        "peak_rate": float(rate.max()),
    }


#: The tracking between the nodes is checked on the cubic spline through them (the export's
#: interpolation) at this many points inside every interval (1/4, 1/2 and 3/4 of the step),
#: on grids of at most DENSE_INTERVALS intervals; on denser ones (the local methods' 1 ms
#: steps) at the midpoints only: the check is most of an evaluation's time there (50 of 75 ms
#: for a 1001-node Panda run with three points).
CONTINUITY_POINTS = 3
DENSE_INTERVALS = 256

#: Default tolerance [m] and [rad] of the tracking between the nodes (planners whose nodes
#: track the task exactly: IBGKP, the variational method, one NLP solve). A smooth optimum's
#: spline leaves the path by far less (below 1e-5 on the shipped problems at their grids); a
#: jump between two branches of the self-motion manifold by a large part of the arm's reach.
CONTINUITY_TOLERANCE = 1e-3

#: Relative slack on the step a velocity bound allows (rounding of the bound's own check).
STEP_SLACK = 1e-6


@dataclass(frozen=True)
class Continuity:
    """Whether a motion is continuous between its nodes.

    max_step (nv,) [rad]: the largest step of each joint between two nodes; step_limit (nv,)
    [rad]: the step its velocity bound allows in one interval (the robot's velocity limit or
    the problem's joint-velocity bound, the smaller, times the step; ``inf`` where neither
    exists); step_ratio: the worst step over its limit (0 without limits), at ``step_time``
    [s] (the interval's end) and joint ``step_joint``; between_error: the largest tracking norm
    (the task's: [m], or the larger of [m] and [rad]) of the cubic spline through the nodes at
    :data:`CONTINUITY_POINTS` points inside every interval (the midpoints on grids denser than
    :data:`DENSE_INTERVALS`), at ``between_time`` [s].
    """

    max_step: np.ndarray
    step_limit: np.ndarray
    step_ratio: float
    step_time: float
    step_joint: int
    between_error: float
    between_time: float

    def ok(self, tolerance: float = CONTINUITY_TOLERANCE) -> bool:
        """No step beyond its velocity bound and the tracking between the nodes within
        ``tolerance`` [m] and [rad]."""
        return self.step_ratio <= 1.0 + STEP_SLACK and self.between_error <= tolerance

    def leaves_path(self, tolerance: float = CONTINUITY_TOLERANCE) -> bool:
        """Whether the spline through the nodes leaves the task by more than ``tolerance``
        between them (the signature of a jump between branches)."""
        return self.between_error > tolerance

    def message(self, tolerance: float = CONTINUITY_TOLERANCE) -> str:
        """One line: why the motion is not continuous ('' when it is)."""
        if self.step_ratio > 1.0 + STEP_SLACK:
            j = self.step_joint
            return (f"discontinuous: joint {j + 1} steps {self.max_step[j]:.3g} rad between "
                    f"two nodes (at t = {self.step_time:.4g} s), {self.step_ratio:.3g} times "
                    "what its velocity bound allows")  # fmt: skip
        if self.between_error > tolerance:
            return (f"discontinuous: between the nodes the motion leaves the task by "
                    f"{self.between_error:.3g} (m or rad) at t = {self.between_time:.4g} s "
                    f"(tolerance {tolerance:g}; largest joint step {self.max_step.max():.3g} "
                    "rad)")  # fmt: skip
        return ""

    def summary(self) -> dict:
        finite = np.isfinite(self.step_limit)
        return {
            "max_joint_step_rad": float(self.max_step.max()),
            "max_joint_step_per_joint_rad": self.max_step.tolist(),
            "step_limit_per_joint_rad": [float(v) if f else None
                                         for v, f in zip(self.step_limit, finite)],
            "step_ratio": self.step_ratio,
            "max_between_nodes_tracking": self.between_error,
            "max_between_nodes_tracking_at_s": self.between_time,
        }  # fmt: skip


def velocity_bound(problem: Problem) -> np.ndarray:
    """Per velocity coordinate, the smaller of the robot's velocity limit and the problem's
    joint-velocity bound [rad/s] (``inf`` where neither is finite)."""
    bound = np.asarray(problem.robot.limits.velocity, dtype=float).copy()
    c = problem.constraint("joint_velocity")
    if c is not None:
        bound = np.minimum(bound, np.asarray(c.limit, dtype=float))
    return bound


def joint_steps(robot, q: np.ndarray) -> np.ndarray:
    """The joint motion (nodes - 1, nv) [rad] between consecutive nodes of q (nodes, nq):
    differences of the coordinates, Pinocchio's difference where nq != nv (a floating base)."""
    if robot.nq == robot.nv:
        return np.diff(q, axis=0)
    import pinocchio as pin

    return np.array([pin.difference(robot.model, a, b) for a, b in itertools.pairwise(q)])


def continuity(
    problem: Problem, t: np.ndarray, q: np.ndarray, path_parameter: np.ndarray | None = None
) -> Continuity:
    """The :class:`Continuity` of the motion through (t (nodes,) [s], q (nodes, nq) [rad]);
    ``path_parameter`` (nodes,): where on the path each node is (free timing; the reference
    between the nodes is then p(s(t)), s(t) the monotone cubic through them, as the export
    resamples it), None: the task's own time law."""
    from ikopt.transcription.spline import cubic_spline

    robot, task = problem.robot, problem.task
    t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    steps = np.abs(joint_steps(robot, q))
    max_step = steps.max(axis=0)
    limit = velocity_bound(problem)[None, :] * np.diff(t)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(limit), steps / limit, 0.0)
    ratio = np.nan_to_num(ratio, nan=0.0, posinf=np.inf)
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    points = CONTINUITY_POINTS if len(t) - 1 <= DENSE_INTERVALS else 1
    frac = np.arange(1, points + 1) / (points + 1)
    ts = (t[:-1, None] + np.diff(t)[:, None] * frac[None, :]).ravel()
    cyclic = problem.initial.kind is InitialKind.CYCLIC and np.allclose(q[-1], q[0], atol=1e-6)
    Q = q.copy()
    if cyclic:
        Q[-1] = Q[0]
    Qs = cubic_spline(t, Q, ts, periodic=cyclic)
    if robot.nq != robot.nv:
        import pinocchio as pin

        Qs = np.array([pin.normalize(robot.model, x) for x in Qs])
    reference = reference_between(problem, t, path_parameter, ts)
    err = task.tracking_norm(task.difference(reference, task.values(robot, Qs)))
    i = int(np.argmax(err))
    return Continuity(
        max_step=max_step,
        step_limit=np.min(limit, axis=0),
        step_ratio=float(ratio[k, j]),
        step_time=float(t[k + 1]),
        step_joint=int(j),
        between_error=float(err[i]),
        between_time=float(ts[i]),
    )


def reference_between(
    problem: Problem, t: np.ndarray, path_parameter: np.ndarray | None, ts: np.ndarray
) -> np.ndarray:
    """The reference's task values at times ``ts`` [s] of a motion with nodes at ``t`` [s]: the
    task's own law, or with free timing p(s(ts)), s(t) the monotone cubic through the nodes'
    path parameters ``path_parameter`` (:func:`path_parameter_spline`)."""
    if path_parameter is None:
        return problem.task.reference(ts).value
    from ikopt.task.path import GeometricPath

    return GeometricPath(problem.task).values(
        path_parameter_spline(problem, t, path_parameter)(ts)
    )


def path_parameter_spline(problem: Problem, t: np.ndarray, s: np.ndarray):
    """s(t) between the nodes of a free-timing motion: the monotone cubic Hermite spline through
    the nodes' path parameters ``s`` at times ``t`` [s], with PCHIP's slopes (Fritsch-Carlson:
    monotone, no overshoot) but a zero slope at the start when the problem starts at rest (as
    the joints' spline, clamped there, does: the path speed is then zero at t = 0 too); at a
    rest end PCHIP's own end slope is zero already (s_{N-1} = s_N). Its derivative is the path
    speed ds/dt. A zero end slope keeps the spline monotone (Fritsch-Carlson's region)."""
    from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

    t = np.asarray(t, dtype=float)
    s = np.asarray(s, dtype=float)
    slopes = PchipInterpolator(t, s).derivative()(t)
    if problem.initial.zero_velocity and problem.initial.kind is not InitialKind.CYCLIC:
        slopes[0] = 0.0
    return CubicHermiteSpline(t, s, slopes)


def reference_values(problem: Problem, traj: JointTrajectory) -> np.ndarray:
    """The reference's task values at the trajectory's nodes: at its path parameters when it
    has them (free timing), else at its times on the task's own law."""
    if traj.path_parameter is None:
        return problem.task.reference(traj.t).value
    from ikopt.task.path import GeometricPath

    return GeometricPath(problem.task).values(traj.path_parameter)


#: How much finer than the grid the exact clearance check samples the trajectory.
CLEARANCE_RESAMPLING = 10


def clearance_report(problem: Problem, traj: JointTrajectory) -> dict | None:
    """Worst clearance [m]: of the constraint's rows at the nodes, and coal's exact one at
    10x resampling (None without obstacles)."""
    c = problem.constraint("clearance")
    if c is None:
        return None
    from ikopt.scene.exact import checker_for

    scene = c.scene
    D = scene.distances(problem.robot, traj.q)
    i, k = np.unravel_index(int(np.argmin(D)), D.shape)
    prim, obs = scene.pairs()[k]
    exact = checker_for(problem.robot, scene).clearance(traj.t, traj.q, CLEARANCE_RESAMPLING)
    return {"margin_m": scene.margin,
            "nodes": {"min_clearance_m": float(D[i, k]), "at_t_s": float(traj.t[i]),
                      "robot_geometry": prim, "obstacle": obs},
            "exact": exact.summary()}  # fmt: skip


def boundary_violations(problem: Problem, traj: JointTrajectory) -> dict[str, float]:
    """Violations of the boundary conditions: rest start, cyclic closure, fixed start and fixed
    end (max |q_0 - q0|, max |q_N - q_T| [rad]). A spacecraft with a nonzero conserved momentum
    cannot start at rest (its base drifts and the joints hold the hand on the task): no rest
    check there."""
    cyclic = problem.initial.kind is InitialKind.CYCLIC
    viol = {}
    drifting = np.any(getattr(problem.robot, "momentum", 0.0))
    if problem.initial.zero_velocity and not cyclic and not drifting:
        viol["initial_velocity"] = float(np.abs(traj.qd[0]).max())
    if cyclic:
        viol["cyclic_position"] = float(np.abs(traj.q[-1] - traj.q[0]).max())
    if problem.initial.kind is InitialKind.FIXED:
        viol["initial_configuration"] = float(
            np.abs(traj.q[0] - problem.initial.configuration).max()
        )
    if problem.fixed_end:
        viol["final_configuration"] = float(np.abs(traj.q[-1] - problem.final.configuration).max())
    return viol
