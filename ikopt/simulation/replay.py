"""Replaying a planned trajectory on a MuJoCo plant: the exported samples
(:func:`ikopt.results.export.export_result`, the drive torques rigid body plus viscous friction)
fed to a controller (:mod:`ikopt.simulation.controllers`) once per control step, and what the
simulated motion does: task and joint tracking, the energy it draws, the limits it violates.

The plant starts at the plan's first sample (q, qd); step k applies the controller's torque of
the state at t_k = k / rate [s] and integrates to t_{k+1} (MuJoCo's RK4 in
:func:`substeps_for` steps, the torque held over them). Unactuated coordinates (a floating base) get no torque. The kinetic energy is
MuJoCo's own (``mj_energyVel`` of the plant's masses); integrals are trapezoid sums over the
samples, the plan's over the same samples from Pinocchio. A replay that leaves any joint more
than :data:`DIVERGED_RAD` from the plan, or whose state is no longer finite, is stopped and
reported as diverged at that time.
"""

from __future__ import annotations

import contextlib
import logging
import math
from dataclasses import dataclass, field

import numpy as np

from ikopt.errors import ConfigError, ModelError
from ikopt.model.robot import Robot
from ikopt.problem.problem import Problem
from ikopt.results import export
from ikopt.simulation.controllers import Controller, Reference, for_rate, make_controller
from ikopt.simulation.mjcf import MjcfOptions, build_mujoco_model, mujoco_module

log = logging.getLogger(__name__)

#: A joint this far from the plan [rad or m] means the replay diverged.
DIVERGED_RAD = math.pi


@dataclass(frozen=True)
class PlantError:
    """Relative errors of a perturbed plant: every body's mass and rotational inertia scaled by
    one factor 1 + masses * u, every joint's viscous friction by 1 + friction * u' (u, u' drawn
    uniformly in [-1, 1] per body and per joint); both half-widths [-] in [0, 1)."""

    masses: float = 0.0
    friction: float = 0.0

    def __post_init__(self) -> None:
        for key in ("masses", "friction"):
            v = getattr(self, key)
            if not isinstance(v, (int, float)) or not (0.0 <= v < 1.0):
                raise ConfigError("command line", f"--model-error {key}", v,
                                  "must be a relative error in [0, 1)")  # fmt: skip

    @property
    def zero(self) -> bool:
        return self.masses == 0.0 and self.friction == 0.0


def parse_model_error(text: str) -> PlantError:
    """``masses=0.1,friction=0.5`` -> :class:`PlantError` (one-line :class:`ConfigError`)."""
    values = {}
    for part in text.split(","):
        key, sep, value = part.partition("=")
        key = key.strip()
        if not sep or key not in ("masses", "friction"):
            raise ConfigError("command line", "--model-error", text,
                              "expected masses=X,friction=Y (relative errors)")  # fmt: skip
        try:
            values[key] = float(value)
        except ValueError:
            raise ConfigError("command line", f"--model-error {key}", value,
                              "not a number") from None  # fmt: skip
    return PlantError(**values)


@dataclass(frozen=True)
class PlantFactors:
    """The factors of one perturbed plant: per MuJoCo body (its mass and inertia) and per
    joint (its damping) [-]."""

    masses: np.ndarray
    friction: np.ndarray

    @staticmethod
    def draw(error: PlantError, nbody: int, nv: int, seed: int) -> PlantFactors:
        rng = np.random.default_rng(seed)
        masses = 1.0 + error.masses * rng.uniform(-1.0, 1.0, nbody)
        friction = 1.0 + error.friction * rng.uniform(-1.0, 1.0, nv)
        masses[0] = 1.0  # the world
        return PlantFactors(masses, friction)

    def apply(self, mjmodel) -> None:
        mjmodel.body_mass[:] = mjmodel.body_mass * self.masses
        mjmodel.body_inertia[:] = mjmodel.body_inertia * self.masses[:, None]
        mjmodel.dof_damping[:] = mjmodel.dof_damping * self.friction


@dataclass(frozen=True)
class Simulation:
    """One replay. t (K,) [s]; q (K, n) [rad]; qd [rad/s]; qdd [rad/s^2] (the plant's
    accelerations); tau (K, n) [N m] applied by the drives; kinetic (K,) [J] the plant's kinetic
    energy; plan: the exported trajectory replayed (its first K samples are compared);
    task_error: per part ``position_m`` / ``orientation_rad`` (K,); joint_error (K, n) [rad]
    simulated minus planned; diverged_at: time [s] the replay was stopped, or None; metrics:
    the summary numbers (see :func:`metrics`); checks: the limits and tracking re-checked on the
    simulated motion (:class:`ikopt.results.export.Check`); contacts: (time [s], geom, geom,
    distance [m]) of the contacts seen, when contacts were simulated."""

    problem_name: str
    controller: dict
    rate: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    kinetic: np.ndarray
    plan: export.ExportedTrajectory
    task_error: dict[str, np.ndarray]
    joint_error: np.ndarray
    diverged_at: float | None
    metrics: dict
    checks: tuple
    plant: dict = field(default_factory=dict)
    contacts: tuple = ()

    @property
    def diverged(self) -> bool:
        return self.diverged_at is not None


def _grid_count(plan: export.ExportedTrajectory) -> int:
    """How many samples lie on the k / rate grid (an off-grid last sample is not replayed)."""
    k = len(plan.t)
    if k > 1 and abs(plan.t[-1] - (k - 1) / plan.rate) > 1e-9:
        k -= 1
    return k


def run_plant(problem: Problem, plan: export.ExportedTrajectory, controller: Controller,
              mjmodel, contact_names=None, substeps: int = 1) -> dict:  # fmt: skip
    """Step ``mjmodel`` (its timestep 1 / (rate substeps)) through the plan's samples under
    ``controller``, ``substeps`` MuJoCo steps per control step; the raw series."""
    mujoco = mujoco_module()
    robot = problem.robot
    controller = for_rate(controller, plan.rate)
    data = mujoco.MjData(mjmodel)
    count = _grid_count(plan)
    n = robot.nv
    q, qd, qdd, tau = (np.full((count, n), np.nan) for _ in range(4))
    kinetic = np.full(count, np.nan)
    data.qpos[:], data.qvel[:] = plan.q[0], plan.qd[0]
    mask = np.asarray(robot.actuated, dtype=bool)
    contacts: list = []
    with _warnings_logged(mujoco):
        diverged_at, last = _steps(
            mujoco,
            robot,
            plan,
            controller,
            mjmodel,
            data,
            mask,
            (q, qd, qdd, tau, kinetic),
            contacts,
            contact_names,
            substeps,
        )
    return {"q": q[:last], "qd": qd[:last], "qdd": qdd[:last], "tau": tau[:last],
            "kinetic": kinetic[:last], "t": plan.t[:last], "diverged_at": diverged_at,
            "contacts": tuple(contacts)}  # fmt: skip


@contextlib.contextmanager
def _warnings_logged(mujoco):
    """MuJoCo's warnings (an unstable step) to this module's log instead of stdout."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda text: log.info("MuJoCo: %s", text))
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


def _steps(
    mujoco, robot, plan, controller, mjmodel, data, mask, out, contacts, contact_names, substeps
):
    """The control loop of :func:`run_plant` (``substeps`` MuJoCo steps per control step, the
    torque held); returns (diverged_at, samples kept)."""
    q, qd, qdd, tau, kinetic = out
    count = len(kinetic)
    diverged_at, last = None, count
    for k in range(count):
        qk, qdk = data.qpos.copy(), data.qvel.copy()
        gap = np.max(np.abs(robot.angle_difference(plan.q[k], qk))) if np.all(np.isfinite(qk)) \
            else np.inf  # fmt: skip
        if not (gap <= DIVERGED_RAD and np.all(np.isfinite(qdk))):
            diverged_at, last = float(plan.t[k]), k
            break
        ref = Reference(plan.q[k], plan.qd[k], plan.qdd[k], plan.tau[k])
        u = np.where(mask, controller.torque(robot, qk, qdk, ref), 0.0)
        data.qfrc_applied[:] = u
        mujoco.mj_forward(mjmodel, data)  # the state's acceleration, energy and contacts
        q[k], qd[k], tau[k], qdd[k] = qk, qdk, u, data.qacc
        kinetic[k] = data.energy[1]
        if contact_names is not None:
            contacts.extend(contact_names(mjmodel, data, float(plan.t[k])))
        if k + 1 < count:
            for _ in range(substeps):
                mujoco.mj_step(mjmodel, data)
        if _unstable(mujoco, data):  # MuJoCo reset the state: the step blew up
            diverged_at, last = float(plan.t[min(k + 1, count - 1)]), k + 1
            break
    return diverged_at, last


_BAD = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")


def _unstable(mujoco, data) -> bool:
    """Whether MuJoCo flagged a NaN, infinite or huge state or acceleration (it then resets
    the state and warns)."""
    return any(data.warning[int(getattr(mujoco.mjtWarning, w))].number > 0 for w in _BAD)


#: RK4's stability bound on a damped joint, h b / M < 2.78, kept with this margin [-].
DAMPING_STEP = 1.0


def substeps_for(robot: Robot, plan: export.ExportedTrajectory) -> int:
    """MuJoCo steps per control step so that RK4 integrates the joint damping stably:
    ceil(h max_j b_j / M_jj) over the plan's samples (every 50th), h = 1 / rate [s], b the
    viscous friction [N m s/rad], M_jj the joint's inertia [kg m^2]. The xArm7's last joint
    (b = 2 N m s/rad, M_77 = 1.4e-4 kg m^2) needs 15 at 1 kHz; the Panda and the UR5, 1."""
    b = np.asarray(robot.friction, dtype=float)
    if not np.any(b > 0):
        return 1
    worst = max(float(np.max(b / np.diag(robot.mass_matrix(q)))) for q in plan.q[::50])
    return max(1, math.ceil(worst / plan.rate / DAMPING_STEP))


def trapezoid(t: np.ndarray, y: np.ndarray) -> float:
    """The trapezoid sum of samples ``y`` (K,) over times ``t`` (K,) [s] (0 for one sample)."""
    if len(t) < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def energy(robot: Robot, t, q, qd, qdd, tau, kinetic) -> dict:
    """The energy of a motion: the kinetic-energy integral [J s], the mechanical work
    sum tau_i qd_i [J], the positive work sum max(tau_i qd_i, 0) [J] of the drive torques, and
    with an actuator model the electrical energy drawn from the supply [J] (the motor equations
    of :mod:`ikopt.model.actuators` on the rigid-body torques tau - friction qd)."""
    power = tau * qd
    out = {
        "kinetic_energy_integral_Js": trapezoid(t, kinetic),
        "mechanical_work_J": trapezoid(t, power.sum(axis=1)),
        "positive_work_J": trapezoid(t, np.maximum(power, 0.0).sum(axis=1)),
    }
    if robot.actuators is not None:
        act = np.asarray(robot.actuated, dtype=bool)
        rigid = (tau - robot.friction * qd)[:, act]
        state = robot.actuators.state(rigid, qd[:, act], qdd[:, act])
        supply = robot.actuators.supply_power(state.power)
        out["electrical_energy_J"] = trapezoid(t, supply.sum(axis=1))
    return out


def held_work(robot: Robot, q: np.ndarray, tau: np.ndarray) -> dict:
    """The work [J] the drives do on the plant: each step's torque is held while the joint moves
    from q_k to q_{k+1}, so the work is sum_k tau_k (q_{k+1} - q_k) exactly (the positive work:
    the positive parts per step and joint). A trapezoid sum of the held torques would err by
    O(h) (half a step of torque change times the velocity)."""
    if len(q) < 2:
        return {"mechanical_work_J": 0.0, "positive_work_J": 0.0}
    step = tau[:-1] * robot.angle_difference(q[:-1], q[1:])
    return {"mechanical_work_J": float(step.sum()),
            "positive_work_J": float(np.maximum(step, 0.0).sum())}  # fmt: skip


def plan_energy(robot: Robot, plan: export.ExportedTrajectory, count: int) -> dict:
    """:func:`energy` of the plan's first ``count`` samples (Pinocchio's kinetic energy)."""
    sl = slice(0, count)
    kinetic = np.array([robot.kinetic_energy(a, b) for a, b in zip(plan.q[sl], plan.qd[sl])])
    return energy(robot, plan.t[sl], plan.q[sl], plan.qd[sl], plan.qdd[sl], plan.tau[sl],
                  kinetic)  # fmt: skip


def task_errors(problem: Problem, t: np.ndarray, q: np.ndarray) -> dict[str, np.ndarray]:
    """The task's tracking error parts along a motion: ``position_m`` [m] and, for tasks with an
    orientation, ``orientation_rad`` [rad] (K,)."""
    task = problem.task
    if len(t) == 0:
        return {"position_m": np.zeros(0)}
    e = task.difference(task.reference(t).value, task.values(problem.robot, q))
    return task.tracking_errors(e)


#: Planned values below this (in their unit) get no relative difference (a rest-to-rest
#: mechanical work of zero).
RELATIVE_FLOOR = 1e-6


def relative(value: float, plan: float | None) -> float | None:
    """(value - plan) / |plan| [-], None when |plan| < :data:`RELATIVE_FLOOR`."""
    if plan is None or abs(plan) < RELATIVE_FLOOR:
        return None
    return (value - plan) / abs(plan)


def metrics(sim_energy: dict, planned: dict, task_error: dict, joint_error: np.ndarray,
            diverged_at, duration: float) -> dict:  # fmt: skip
    """The summary numbers: energies simulated and planned and their relative difference,
    task and joint tracking (max and final), the divergence time."""
    out: dict = {"duration_s": duration, "diverged_at_s": diverged_at}
    for key, value in sim_energy.items():
        plan = planned.get(key)
        out[key] = {"simulated": value, "planned": plan,
                    "relative_difference": relative(value, plan)}  # fmt: skip
    for key, series in task_error.items():
        out[f"task_{key}"] = {"max": float(np.max(series)) if len(series) else None,
                              "final": float(series[-1]) if len(series) else None}  # fmt: skip
    err = np.abs(joint_error)
    out["joint_rad"] = {"max": float(err.max()) if err.size else None,
                        "final": float(err[-1].max()) if err.size else None}  # fmt: skip
    return out


def replay(problem: Problem, plan: export.ExportedTrajectory,
           controller: str | Controller = "pd", factors: PlantFactors | None = None,
           scene_mjcf=None) -> Simulation:  # fmt: skip
    """Replay ``plan`` (an exported optimum of ``problem``) under ``controller`` on the MuJoCo
    model of ``problem.robot`` (perturbed by ``factors`` when given; with the obstacle scene
    and collision geometry of ``scene_mjcf``, a :class:`~ikopt.simulation.contacts.ContactModel`,
    contacts on)."""
    robot = problem.robot
    if robot.nq != robot.nv:
        raise ModelError(f"robot {robot.name}: a free-floating base is replayed by "
                         "ikopt.simulation.floating.replay_floating (base free, joints servoed)")
    ctrl = make_controller(controller)
    substeps = substeps_for(robot, plan)
    options = MjcfOptions(timestep=1.0 / (plan.rate * substeps))
    names = None
    if scene_mjcf is not None:
        options = scene_mjcf.options(options)
        names = scene_mjcf.contacts_at
    mjmodel = build_mujoco_model(robot, options)
    if factors is not None:
        factors.apply(mjmodel)
    raw = run_plant(problem, plan, ctrl, mjmodel, names, substeps)
    t, q = raw["t"], raw["q"]
    count = len(t)
    task_error = task_errors(problem, t, q)
    joint_error = robot.angle_difference(plan.q[:count], q)
    sim_energy = energy(robot, t, q, raw["qd"], raw["qdd"], raw["tau"], raw["kinetic"])
    sim_energy.update(held_work(robot, q, raw["tau"]))
    planned = plan_energy(robot, plan, count)
    summary = metrics(sim_energy, planned, task_error, joint_error, raw["diverged_at"],
                      float(t[-1]) if count else 0.0)  # fmt: skip
    checks = export._checks(problem, t, q, raw["qd"], raw["tau"], export.LIMIT_TOLERANCE,
                            export.TRACKING_TOLERANCE) if count else ()  # fmt: skip
    plant = {"model": "MJCF from the Pinocchio model", "timestep_s": options.timestep,
             "substeps": substeps,
             "integrator": options.integrator, "contacts": options.contacts}  # fmt: skip
    if scene_mjcf is not None:
        plant["contact_geometry"] = scene_mjcf.geometry
    if factors is not None:
        plant["mass_factors"] = factors.masses.tolist()
        plant["friction_factors"] = factors.friction.tolist()
    return Simulation(
        problem_name=problem.name, controller=ctrl.describe(plan.rate), rate=plan.rate, t=t,
        q=q, qd=raw["qd"], qdd=raw["qdd"], tau=raw["tau"], kinetic=raw["kinetic"], plan=plan,
        task_error=task_error, joint_error=joint_error, diverged_at=raw["diverged_at"],
        metrics=summary, checks=checks, plant=plant, contacts=raw["contacts"],
    )  # fmt: skip
