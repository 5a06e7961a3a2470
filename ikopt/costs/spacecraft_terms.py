"""The parts of a spacecraft's kinetic energy (shared by the arm's and the wheels' kinetic-energy
costs): the base body's and the reaction wheels' energy at a velocity, numerically and on CasADi
SX. The base velocity v_b (6) is the free-flyer's (linear [m/s], angular [rad/s], base frame);
a wheel spins about its axis a at rate w [rad/s] with rotor inertia I_w: 1/2 I_w (a . w_b + w)^2.
"""

from __future__ import annotations

import numpy as np

from ikopt.errors import ModelError


def _parts(robot):
    """(base spatial inertia (6 x 6) [kg, kg m, kg m^2], [(velocity index, axis, inertia)] of
    the wheels) of a :class:`~ikopt.model.spacecraft.Spacecraft`."""
    wheels = getattr(robot, "wheels", None)
    if wheels is None or robot.nq != robot.nv + 1:
        raise ModelError(f"robot {robot.name}: this cost needs a spacecraft (a free-flyer base)")
    base = robot.model.inertias[1].matrix()
    idx = robot.wheel_velocity_indices
    axes = [np.asarray(w.axis, float) / np.linalg.norm(w.axis) for w in wheels]
    return base, [(int(i), a, float(w.inertia)) for i, a, w in zip(idx, axes, wheels)]


def base_energy(robot, qd):
    """1/2 v_b^T I_b v_b [J], the base body's (and the arm's root link riding on it)."""
    base, _ = _parts(robot)
    if isinstance(qd, np.ndarray):
        return 0.5 * float(qd[:6] @ base @ qd[:6])
    vb = qd[:6]
    return 0.5 * (vb.T @ (base @ vb))


def wheel_energy(robot, qd):
    """sum 1/2 I_w (a . w_b + w)^2 [J] over the reaction wheels."""
    _, wheels = _parts(robot)
    total = 0.0
    for i, axis, inertia in wheels:
        rate = axis[0] * qd[3] + axis[1] * qd[4] + axis[2] * qd[5] + qd[i]
        total = total + 0.5 * inertia * rate * rate
    return total
