"""Evaluation of any joint trajectory against a problem: tracking, energies, torques, powers,
limit violations and the problem's objective. Every planner's result goes through here."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ikopt.config.schema import CostKind, InitialKind
from ikopt.errors import IkoptError
from ikopt.problem.problem import Problem
from ikopt.transcription import differences


@dataclass(frozen=True)
class JointTrajectory:
    """Joint motion on a uniform grid: ``t`` (N+1,) [s], ``q`` (N+1, nq) [rad],
    ``qd`` and ``qdd`` (N+1, nv) [rad/s], [rad/s^2]."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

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

    kinetic_energy [J]; tau, tau_friction [N m] (nodes x nv); power (nodes x nv) [W] from the
    torques the problem limits; tracking_error [m]; the integrals in [J s] and [N^2 m^2 s].
    """

    trajectory: JointTrajectory
    x: np.ndarray
    x_ref: np.ndarray
    tracking_error: np.ndarray
    kinetic_energy: np.ndarray
    tau: np.ndarray
    tau_friction: np.ndarray
    power: np.ndarray
    weights: np.ndarray
    objective: float
    violations: dict[str, float]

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
        return {
            "objective": self.objective,
            "kinetic_energy_integral_Js": self.kinetic_energy_integral,
            "torque_integral_N2m2s": self.torque_integral,
            "torque_friction_integral_N2m2s": self.torque_friction_integral,
            "max_tracking_error_m": float(self.tracking_error.max()),
            "rms_tracking_error_m": float(np.sqrt(np.mean(self.tracking_error**2))),
            "max_kinetic_energy_J": float(self.kinetic_energy.max()),
            "max_abs_torque_Nm": float(np.abs(self.tau).max()),
            "max_abs_joint_velocity_rad_s": float(np.abs(self.trajectory.qd).max()),
            "max_abs_power_W": float(np.abs(self.power).max()),
            "limit_violations": self.violations,
            "max_limit_violation": max(self.violations.values(), default=0.0),
        }


def cost_value(kind: CostKind, ev_kinetic, ev_tau, ev_tau_f, weights) -> float:
    if kind is CostKind.KINETIC_ENERGY:
        return float(weights @ ev_kinetic)
    if kind is CostKind.TORQUE:
        return float(weights @ np.sum(ev_tau**2, axis=1))
    return float(weights @ np.sum(ev_tau_f**2, axis=1))


def evaluate(problem: Problem, traj: JointTrajectory) -> Evaluation:
    """Evaluate ``traj`` with Pinocchio's numeric algorithms (independent of the CasADi layer)."""
    robot = problem.robot
    if traj.q.shape[1] != robot.nq or traj.qd.shape[1] != robot.nv:
        raise IkoptError(
            f"trajectory has {traj.q.shape[1]} joint columns, robot {robot.name} has {robot.nq}"
        )
    cyclic = problem.initial.kind is InitialKind.CYCLIC
    ref = problem.task.sample(traj.t)
    nodes = len(traj.t)
    x = np.array([robot.fk(q) for q in traj.q])
    E = np.array([robot.kinetic_energy(q, v) for q, v in zip(traj.q, traj.qd)])
    tau = np.array([robot.inverse_dynamics(q, v, a) for q, v, a in zip(traj.q, traj.qd, traj.qdd)])
    tau_f = tau + traj.qd * robot.friction
    limited = tau_f if problem.uses_friction else tau
    power = limited * traj.qd
    weights = differences.integral_weights(nodes, traj.dt, cyclic)
    objective = sum(c.weight * cost_value(c.kind, E, tau, tau_f, weights) for c in problem.costs)
    lim = problem.limits
    viol = {}
    if lim.lower is not None:
        viol["joint_position"] = float(
            max(np.max(lim.lower - traj.q, initial=0.0), np.max(traj.q - lim.upper, initial=0.0))
        )
    for name, bound, series in (
        ("joint_velocity", lim.velocity, traj.qd),
        ("joint_torque", lim.torque, limited),
        ("joint_power", lim.power, power),
    ):
        if np.any(np.isfinite(bound)):
            viol[name] = float(np.max(np.abs(series) - bound, initial=0.0))
    if problem.initial.zero_velocity and not cyclic:
        viol["initial_velocity"] = float(np.abs(traj.qd[0]).max())
    if cyclic:
        viol["cyclic_position"] = float(np.abs(traj.q[-1] - traj.q[0]).max())
    if problem.initial.kind is InitialKind.FIXED:
        viol["initial_configuration"] = float(
            np.abs(traj.q[0] - problem.initial.configuration).max()
        )
    return Evaluation(
        trajectory=traj,
        x=x,
        x_ref=ref.x,
        tracking_error=np.linalg.norm(x - ref.x, axis=1),
        kinetic_energy=E,
        tau=tau,
        tau_friction=tau_f,
        power=power,
        weights=weights,
        objective=float(objective),
        violations=viol,
    )
