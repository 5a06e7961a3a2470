"""A spacecraft's plan replayed in MuJoCo (an engine independent of Pinocchio and of ikopt's
Jacobians): the base on MuJoCo's free joint in zero gravity, left free (no force on it); the arm's
and wheels' joint trajectories imposed by a computed-torque joint servo written from MuJoCo's own
mass matrix and bias forces; the simulated base attitude, end effector and momentum compared with
the plan.

Servo, at every step [s]: the desired actuated accelerations a_m = qdd_d + Kp (q_d - q) +
Kd (qd_d - qd) [rad/s^2] (q_d a cubic spline through the plan's nodes, at rest at the start);
the base rows of M a + c = [0; tau] give the base's acceleration a_b = -M_bb^-1 (c_b + M_bm a_m),
and tau = M_mb a_b + M_mm a_m + c_m [N m] on the actuated joints, zero force on the base.
MuJoCo's free joint holds the base's position and quaternion (w, x, y, z) in the world frame, its
linear velocity in the world frame and angular velocity in the body frame; they are converted to
Pinocchio's configuration (x, y, z, w quaternion) to compare.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline

from ikopt.errors import ModelError
from ikopt.simulation.mjcf import MjcfOptions, build_mujoco_model, full_mass_matrix, mujoco_module


@dataclass(frozen=True)
class FloatingReplay:
    """t (K,) [s] the plan's nodes; q (K, nq) the simulated configurations there (Pinocchio's
    convention); attitude_error (K,) [rad] the rotation between the simulated and the planned
    base attitude; ee_error (K,) [m] between the simulated and the planned end effector;
    momentum (K, 6) MuJoCo's linear [N s] and angular momentum about the centre of mass
    [N m s] of the whole system."""

    t: np.ndarray
    q: np.ndarray
    attitude_error: np.ndarray
    ee_error: np.ndarray
    momentum: np.ndarray


def _pinocchio_configuration(mjmodel, data, robot) -> np.ndarray:
    """MuJoCo's qpos as Pinocchio's q (free joint quaternion reordered to x, y, z, w)."""
    q = np.empty(robot.nq)
    q[:3] = data.qpos[:3]
    w, x, y, z = data.qpos[3:7]
    q[3:7] = (x, y, z, w)
    for j in range(2, robot.model.njoints):
        q[robot.model.joints[j].idx_q] = data.qpos[mjmodel.joint(robot.model.names[j]).qposadr[0]]
    return q


def _system_momentum(mujoco, mjmodel, data) -> np.ndarray:
    mujoco.mj_subtreeVel(mjmodel, data)
    mass = float(mjmodel.body_subtreemass[0])
    return np.concatenate([mass * data.subtree_linvel[0], data.subtree_angmom[0]])


def replay_floating(robot, t_plan: np.ndarray, q_plan: np.ndarray, timestep: float = 1e-3,
                    kp: float = 400.0, kd: float = 40.0,
                    v0: np.ndarray | None = None) -> FloatingReplay:  # fmt: skip
    """Replay the plan ``q_plan`` (K, nq) at times ``t_plan`` (K,) [s] of the spacecraft
    ``robot`` (a free-flyer base, :mod:`ikopt.model.spacecraft`) in MuJoCo at ``timestep`` [s]
    with the servo gains ``kp`` [1/s^2] and ``kd`` [1/s]; the plan starts at rest, or at the
    velocity ``v0`` (nv, Pinocchio's: base linear and angular in the base frame [m/s, rad/s],
    joints [rad/s]; a spacecraft with a nonzero momentum starts moving)."""
    model = robot.model
    if not (model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer"):
        raise ModelError(f"robot {robot.name}: replay_floating needs a free-flyer base")
    mujoco = mujoco_module()
    mjmodel = build_mujoco_model(robot, MjcfOptions(timestep=timestep, integrator="RK4"))
    data = mujoco.MjData(mjmodel)
    act_q = np.array([model.joints[j].idx_q for j in range(2, model.njoints)])
    act_v = np.array([mjmodel.joint(model.names[j]).dofadr[0] for j in range(2, model.njoints)])
    act_p = np.array([mjmodel.joint(model.names[j]).qposadr[0] for j in range(2, model.njoints)])
    v0 = np.zeros(model.nv) if v0 is None else np.asarray(v0, dtype=float)
    act_pv = np.array([model.joints[j].idx_v for j in range(2, model.njoints)])
    spline = CubicSpline(t_plan, q_plan[:, act_q], axis=0,
                         bc_type=((1, v0[act_pv]), "not-a-knot"))  # fmt: skip
    q0 = q_plan[0]
    data.qpos[:3] = q0[:3]
    data.qpos[3:7] = (q0[6], q0[3], q0[4], q0[5])
    data.qpos[act_p] = q0[act_q]
    data.qvel[:] = 0.0
    # MuJoCo's free joint: linear velocity in the world frame, angular in the body frame
    data.qvel[:3] = pin.XYZQUATToSE3(q0[:7]).rotation @ v0[:3]
    data.qvel[3:6] = v0[3:6]
    data.qvel[act_v] = v0[act_pv]
    base = np.arange(6)
    steps = round(t_plan[-1] / timestep)
    node_steps = {round(t / timestep): k for k, t in enumerate(t_plan)}
    Q = np.empty_like(q_plan)
    H = np.empty((len(t_plan), 6))
    for i in range(steps + 1):
        t = i * timestep
        if i in node_steps:
            k = node_steps[i]
            mujoco.mj_forward(mjmodel, data)
            Q[k] = _pinocchio_configuration(mjmodel, data, robot)
            H[k] = _system_momentum(mujoco, mjmodel, data)
        if i == steps:
            break
        mujoco.mj_forward(mjmodel, data)
        M = full_mass_matrix(mjmodel, data)
        c = data.qfrc_bias.copy()
        e = spline(t) - data.qpos[act_p]
        ed = spline(t, 1) - data.qvel[act_v]
        a_m = spline(t, 2) + kp * e + kd * ed
        a_b = -np.linalg.solve(M[np.ix_(base, base)], c[base] + M[np.ix_(base, act_v)] @ a_m)
        tau = M[np.ix_(act_v, base)] @ a_b + M[np.ix_(act_v, act_v)] @ a_m + c[act_v]
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[act_v] = tau
        mujoco.mj_step(mjmodel, data)
    att, ee = np.empty(len(t_plan)), np.empty(len(t_plan))
    for k in range(len(t_plan)):
        Rs, Rp = pin.XYZQUATToSE3(Q[k][:7]).rotation, pin.XYZQUATToSE3(q_plan[k][:7]).rotation
        att[k] = np.linalg.norm(pin.log3(Rp.T @ Rs))
        ee[k] = np.linalg.norm(robot.frame_placement(Q[k]).translation
                               - robot.frame_placement(q_plan[k]).translation)  # fmt: skip
    return FloatingReplay(t=np.asarray(t_plan), q=Q, attitude_error=att, ee_error=ee, momentum=H)


# -- `ikopt simulate` on a spacecraft's result folder ----------------------------------------


def is_floating_result(folder) -> bool:
    """Whether a result folder (:class:`~ikopt.results.folder.ResultFolder`) holds a plan on a
    configuration manifold larger than its velocities (nq != nv: a free-flyer base)."""
    traj = folder.trajectories[0]
    return traj.q.shape[1] != traj.qd.shape[1]


@dataclass(frozen=True)
class FloatingSimulation:
    """``ikopt simulate`` on a spacecraft: the replay of optimum ``optimum`` of the result
    folder ``source`` at ``rate`` [Hz] (MuJoCo step 1 / rate [s]), and its summary ``metrics``:
    base attitude error [rad], end-effector error [m] (max and final, against the plan at its
    nodes) and the momentum's drift (max |h_k - h_0|, linear [N s] and angular [N m s])."""

    problem_name: str
    source: object
    optimum: int
    rate: float
    replay: FloatingReplay
    metrics: dict


def simulate_floating(folder, optimum: int, rate: float) -> FloatingSimulation:
    """Replay optimum ``optimum`` (1 = the best) of ``folder`` (a rebuilt
    :class:`~ikopt.results.folder.ResultFolder` of a spacecraft) with :func:`replay_floating`."""
    from ikopt.errors import ConfigError

    if not 1 <= optimum <= len(folder.trajectories):
        raise ConfigError(str(folder.path), "--optimum", optimum,
                          f"the result holds {len(folder.trajectories)} optima")  # fmt: skip
    robot = folder.problem.robot
    traj = folder.trajectories[optimum - 1]
    rep = replay_floating(robot, traj.t, traj.q, timestep=1.0 / rate, v0=traj.qd[0])
    drift = rep.momentum - rep.momentum[0]
    metrics = {
        "duration_s": float(traj.t[-1]),
        "base_attitude_rad": {"max": float(rep.attitude_error.max()),
                              "final": float(rep.attitude_error[-1])},
        "end_effector_m": {"max": float(rep.ee_error.max()), "final": float(rep.ee_error[-1])},
        "momentum_drift": {"linear_Ns": float(np.abs(drift[:, :3]).max()),
                           "angular_Nms": float(np.abs(drift[:, 3:]).max())},
    }  # fmt: skip
    return FloatingSimulation(folder.name, folder.path, optimum, rate, rep, metrics)


def write_floating_simulation(sim: FloatingSimulation, out_dir=None) -> Path:
    """Write ``simulation.json`` (the plant and the metrics) and ``simulation.csv`` (per plan
    node: t [s], the base attitude error [rad], the end-effector error [m], MuJoCo's momentum
    [N s, N m s] and the simulated configuration) into ``out_dir`` (default ``simulation/`` in
    the result folder), staged and renamed in one step. Returns the folder."""
    import json

    from ikopt.files import staged_folder
    from ikopt.report.writer import jsonable

    source = Path(sim.source)
    out = Path(out_dir) if out_dir is not None else source / "simulation"
    rep = sim.replay
    doc = {"result": str(source), "problem": sim.problem_name, "optimum": sim.optimum,
           "rate_hz": sim.rate, "samples": len(rep.t),
           "controller": {"kind": "computed_torque_servo", "base": "free (no force)"},
           "plant": {"model": "MJCF from the Pinocchio model, free joint, zero gravity",
                     "timestep_s": 1.0 / sim.rate, "integrator": "RK4"},
           "metrics": sim.metrics}  # fmt: skip
    header = ["t", "attitude_error_rad", "ee_error_m", "h_x", "h_y", "h_z", "l_x", "l_y", "l_z",
              *(f"q_{i}" for i in range(rep.q.shape[1]))]  # fmt: skip
    table = np.column_stack([rep.t, rep.attitude_error, rep.ee_error, rep.momentum, rep.q])
    lines = [",".join(header)] + [",".join(repr(float(v)) for v in row) for row in table]
    with staged_folder(out, "simulation", protect=(source / "result.json",)) as stage:
        (stage / "simulation.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
        (stage / "simulation.json").write_text(json.dumps(jsonable(doc), indent=2),
                                               encoding="utf-8")  # fmt: skip
    return out


def floating_summary_lines(sim: FloatingSimulation) -> list[str]:
    """What ``ikopt simulate`` prints for a spacecraft."""
    m = sim.metrics
    return [
        f"{sim.problem_name}: optimum {sim.optimum} replayed in MuJoCo (free base, joints "
        f"servoed) at {sim.rate:g} Hz over {m['duration_s']:.6g} s",
        f"  base attitude     error max {m['base_attitude_rad']['max']:.3g} rad, final "
        f"{m['base_attitude_rad']['final']:.3g} rad",
        f"  end effector      error max {m['end_effector_m']['max']:.3g} m, final "
        f"{m['end_effector_m']['final']:.3g} m",
        f"  momentum drift    linear {m['momentum_drift']['linear_Ns']:.3g} N s, angular "
        f"{m['momentum_drift']['angular_Nms']:.3g} N m s",
    ]
