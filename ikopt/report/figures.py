"""The thesis's two figures for any joint trajectory of any robot (matplotlib, Agg backend).

* energy figure: kinetic energy [J], total power [W], running squared-torque-norm integral
  [N^2 m^2 s] and running kinetic-energy integral [J s] over time;
* joint figure: stroboscopic plot of the arm over the path (projected on the task plane for
  spatial arms), then joint positions, velocities, torques and powers per joint
  (joint 1 blue, 2 red, 3 yellow, further joints from the tab10 cycle);
* timing figure (free timing): the path parameter s(t) and its rate against the task's own law;
* motor figure (robots with actuators): per motor the current [A] and voltage [V] with the
  problem's limits, the power drawn from the supply [W], and the running electrical energy [J],
  all on the central scheme the motor costs integrate on.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ikopt.evaluation import Evaluation
from ikopt.model.central import Scheme
from ikopt.problem.problem import Problem

JOINT_COLOURS = ("tab:blue", "tab:red", "#e6b800")


def joint_colour(i: int) -> str:
    if i < len(JOINT_COLOURS):
        return JOINT_COLOURS[i]
    others = ("tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:gray", "tab:olive")
    return others[(i - len(JOINT_COLOURS)) % len(others)]


def energy_figure(ev: Evaluation, title: str = ""):
    """Kinetic energy, power, torque-norm integral and kinetic-energy integral over time."""
    t = ev.trajectory.t
    fig, axes = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    series = (
        (ev.kinetic_energy, "kinetic energy [J]"),
        (ev.power.sum(axis=1), "total power [W]"),
        (ev.cumulative(np.sum(ev.tau**2, axis=1)), "torque-norm$^2$ integral [N$^2$m$^2$s]"),
        (ev.cumulative(ev.kinetic_energy), "kinetic-energy integral [J s]"),
    )
    for ax, (y, label) in zip(axes, series):
        ax.plot(t, y, color="k", lw=1.2)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title or "energy")
    fig.tight_layout()
    return fig


def _plane_axes(points: np.ndarray) -> tuple[int, int]:
    """The two world axes along which ``points`` (..., 3) spread most (x, y for a planar arm)."""
    spread = points.reshape(-1, 3).std(axis=0)
    if spread[2] < 1e-12 * max(1.0, float(spread.max())):
        return 0, 1
    a, b = np.argsort(spread)[::-1][:2]
    return int(min(a, b)), int(max(a, b))


def joint_figure(problem: Problem, ev: Evaluation, title: str = "", strobes: int = 12):
    """Stroboscopic plot and per-joint positions, velocities, torques and powers."""
    robot, traj = problem.robot, ev.trajectory
    t = traj.t
    idx = np.unique(np.linspace(0, len(t) - 1, strobes).round().astype(int))
    arm = np.array([robot.drawing_points(traj.q[k]) for k in idx])
    xr = problem.task.reference_points(t)
    i, j = _plane_axes(np.concatenate([arm.reshape(-1, 3), xr]))
    names = "xyz"
    fig = plt.figure(figsize=(11, 8))
    grid = fig.add_gridspec(4, 2, width_ratios=(1.1, 1))
    ax = fig.add_subplot(grid[:, 0])
    shades = plt.cm.Greys(np.linspace(0.35, 0.95, len(idx)))
    for pts, c in zip(arm, shades):
        ax.plot(pts[:, i], pts[:, j], "-o", color=c, ms=2.5, lw=1.2)
    ax.plot(xr[:, i], xr[:, j], "--", color="tab:green", lw=1.5, label="path")
    ax.plot(arm[0, 0, i], arm[0, 0, j], "ks", ms=6)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{names[i]} [m]")
    ax.set_ylabel(f"{names[j]} [m]")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    act = np.flatnonzero(robot.actuated)
    # one-coordinate joints: velocity index -> (configuration index, name); a free-flyer base
    # shifts the configuration indices (its quaternion)
    single = {jm.idx_v: (jm.idx_q, robot.model.names[j])
              for j, jm in enumerate(robot.model.joints) if j > 0 and jm.nv == 1}  # fmt: skip
    act = np.array([k for k in act if k in single], dtype=int)
    panels = (
        (traj.q[:, [single[k][0] for k in act]], "position [rad]"),
        (traj.qd, "velocity [rad/s]"),
        (ev.tau_friction if problem.uses_friction else ev.tau, "torque [N m]"),
        (ev.power, "power [W]"),
    )
    for r, (y, label) in enumerate(panels):
        axr = fig.add_subplot(grid[r, 1])
        for c, k in enumerate(act):
            col = c if r == 0 else k  # the position panel holds the actuated columns only
            axr.plot(t, y[:, col], color=joint_colour(c), lw=1.2, label=single[k][1])
        axr.set_ylabel(label, fontsize=8)
        axr.grid(alpha=0.3)
        if r == 0:
            axr.legend(fontsize=7, ncol=min(4, len(act)))
        if r == 3:
            axr.set_xlabel("time [s]")
    fig.suptitle(title or "joints")
    fig.tight_layout()
    return fig


def obstacle_figure(problem: Problem, runs: dict, strobes: int = 12, title: str = ""):
    """Stroboscopic plots of a planar arm's joint trajectories ``runs`` (label -> (N, nq) [rad]),
    one panel each, with the path, the problem scene's sphere obstacles drawn as filled circles
    in the x-y plane and their margin [m] as a dashed circle (other obstacle kinds are not
    drawn). The trajectories are taken as evenly sampled over the task's duration [s]."""
    from matplotlib.patches import Circle

    robot = problem.robot
    scene = problem.constraint("clearance").scene
    n = len(runs)
    cols = min(3, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.0 * rows), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    for ax, (label, Q) in zip(axes.ravel(), runs.items()):
        idx = np.unique(np.linspace(0, len(Q) - 1, strobes).round().astype(int))
        t = np.linspace(0.0, problem.task.duration, len(Q))
        xr = problem.task.reference_points(t)
        shades = plt.cm.Greys(np.linspace(0.35, 0.95, len(idx)))
        for k, c in zip(idx, shades):
            pts = robot.drawing_points(Q[k])
            ax.plot(pts[:, 0], pts[:, 1], "-o", color=c, ms=2.5, lw=1.2)
        ax.plot(xr[:, 0], xr[:, 1], "--", color="tab:green", lw=1.5, label="path")
        for obs in scene.obstacles:
            if obs.kind != "sphere":
                continue
            ax.add_patch(Circle(obs.centre[:2], obs.radius, color="tab:red", alpha=0.5))
            ax.add_patch(Circle(obs.centre[:2], obs.radius + scene.margin, fill=False,
                                ls="--", color="tab:red", lw=0.8))  # fmt: skip
        ax.set_aspect("equal")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(alpha=0.3)
    fig.suptitle(title or f"{problem.name}: stroboscopic plots with the obstacle")
    fig.tight_layout()
    return fig


def timing_figure(problem: Problem, ev: Evaluation, title: str = ""):
    """A free-timing plan's path parameter s(t) and its rate (backward differences) over time,
    the task's own law dashed (:mod:`ikopt.problem.timing`)."""
    from ikopt.task.path import GeometricPath

    traj = ev.trajectory
    law = GeometricPath(problem.task).fixed_law(traj.t)
    timing = ev.timing  # :func:`ikopt.evaluation.timing_summary`
    units = timing["units"]
    rate_unit = "s/s" if units["rate"] == "-" else units["rate"]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for ax, free, fixed, label in (
        (axes[0], timing["s"], law[0], f"s [{units['s']}]"),
        (axes[1], timing["rate"], law[1], f"ds/dt [{rate_unit}]"),
    ):
        ax.plot(traj.t, free, color="k", lw=1.2, label="free timing")
        ax.plot(traj.t, fixed, color="tab:blue", lw=1.0, ls="--", label="the task's own law")
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel(f"time [s] (T = {traj.t[-1]:g} s)")
    fig.suptitle(title or "timing")
    fig.tight_layout()
    return fig


def save(fig, path) -> None:
    fig.savefig(path, dpi=110)
    plt.close(fig)


def motor_figure(problem: Problem, ev: Evaluation, title: str = ""):
    """Per motor current [A] and voltage [V] (dashed: the problem's limits), power drawn from
    the supply [W] (the actuators' own regeneration), and the running electrical energy [J]
    (trapezoid rule), on the central difference scheme (:mod:`ikopt.costs.motor`)."""
    from ikopt.costs import ElectricalEnergy
    from ikopt.model.motor import actuators_of

    series, weights = ev.series.on_scheme(Scheme.CENTRAL, ev.weights)
    motor, actuators = series.motor, actuators_of(series.robot)
    supply = ElectricalEnergy().node_power(actuators, motor)
    t = ev.trajectory.t
    fig, axes = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    panels = ((motor.current, "current [A]", "motor_current"),
              (motor.voltage, "voltage [V]", "motor_voltage"),
              (supply, "supply power [W]", None))  # fmt: skip
    for ax, (y, label, limit) in zip(axes, panels):
        for j in range(y.shape[1]):
            ax.plot(t, y[:, j], color=joint_colour(j), lw=1.0, label=f"motor {j + 1}")
        con = problem.constraint(limit) if limit else None
        for bound in () if con is None else np.unique(con.bounds()[1]):
            ax.axhline(bound, color="k", ls="--", lw=0.8)
            ax.axhline(-bound, color="k", ls="--", lw=0.8)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=min(4, motor.current.shape[1]))
    axes[3].plot(t, np.cumsum(weights * supply.sum(axis=1)), color="k", lw=1.2)
    axes[3].set_ylabel("electrical energy [J]", fontsize=8)
    axes[3].grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title or "motors")
    fig.tight_layout()
    return fig
