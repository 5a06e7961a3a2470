"""The parts of a spacecraft's kinetic energy (shared by the arm's and the wheels' kinetic-energy
costs): the base body's and the reaction wheels' energy at a velocity, numerically and on CasADi
SX. The base velocity v_b (6) is the free-flyer's (linear [m/s], angular [rad/s], base frame);
a wheel's rotor (rotational inertia I_r (3 x 3) about its centre, on the base's origin) turns at
w_r = w_b + a w for its axis a and rate w [rad/s]: 1/2 w_r^T I_r w_r.
"""

from __future__ import annotations

import numpy as np

from ikopt.errors import ModelError


def _parts(robot):
    """(base spatial inertia (6 x 6) [kg, kg m, kg m^2], [(velocity index, axis, rotor
    inertia (3 x 3) [kg m^2])] of the wheels) of a :class:`~ikopt.model.spacecraft.Spacecraft`;
    None for a fixed-base robot (no base, no wheels: their energies are zero)."""
    if not robot.floating_base:
        return None
    wheels = getattr(robot, "wheels", None)
    if wheels is None or robot.nq != robot.nv + 1:
        raise ModelError(f"robot {robot.name}: this cost needs a spacecraft (a free-flyer base)")
    base = robot.model.inertias[1].matrix()
    idx = robot.wheel_velocity_indices
    joints = range(robot.model.njoints - len(wheels), robot.model.njoints)
    axes = [np.asarray(w.axis, float) / np.linalg.norm(w.axis) for w in wheels]
    rotors = [np.asarray(robot.model.inertias[j].inertia, float) for j in joints]
    return base, list(zip((int(i) for i in idx), axes, rotors))


def base_energy(robot, qd):
    """1/2 v_b^T I_b v_b [J], the base body's (and the arm's root link riding on it); zero for
    a fixed base."""
    parts = _parts(robot)
    if parts is None:
        return 0.0
    base = parts[0]
    if isinstance(qd, np.ndarray):
        return 0.5 * float(qd[:6] @ base @ qd[:6])
    vb = qd[:6]
    return 0.5 * (vb.T @ (base @ vb))


def wheel_energy(robot, qd):
    """sum 1/2 w_r^T I_r w_r [J] over the reaction wheels' rotors, w_r = w_b + a w (zero
    without wheels)."""
    parts = _parts(robot)
    if parts is None:
        return 0.0
    wheels = parts[1]
    total = 0.0
    for i, axis, rotor in wheels:
        w = [qd[3 + r] + axis[r] * qd[i] for r in range(3)]
        total = total + 0.5 * sum(w[r] * float(rotor[r, c]) * w[c]
                                  for r in range(3) for c in range(3))  # fmt: skip
    return total
