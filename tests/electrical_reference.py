"""An independent electrical-energy integration (issue 16): a C2 cubic spline through a
trajectory's nodes, sampled ``factor`` times finer, Pinocchio's rnea and the motor equations
written out with numpy, the trapezoid rule. Used by tests/test_actuators.py and
scripts/reproduce/reproduce_electrical.py."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline


def supply_by_hand(P: np.ndarray, eta, r) -> np.ndarray:
    """Power drawn from the supply [W]: P / eta while motoring, r eta P while braking."""
    return np.where(P > 0, P / eta, r * eta * P)


def fine_electrical_energy(robot, t, q, factor: int = 10, regeneration=None) -> float:
    """Electrical energy [J] of the spline through (t, q) (clamped rest start, not-a-knot end)
    ``factor`` times finer; ``regeneration`` overrides the actuators' own."""
    spline = CubicSpline(t, q, bc_type=((1, np.zeros(q.shape[1])), "not-a-knot"))
    tf = np.linspace(t[0], t[-1], factor * (len(t) - 1) + 1)
    qf, qdf, qddf = spline(tf), spline(tf, 1), spline(tf, 2)
    act = robot.actuators
    data = robot.model.createData()
    tau = np.array([pin.rnea(robot.model, data, a, b, c) for a, b, c in zip(qf, qdf, qddf)])
    G, kt, R = act.gear, act.torque_constant, act.resistance
    Jm = np.array([a.rotor_inertia for a in act.actuators])
    tm = tau + G**2 * Jm * qddf + act.viscous * qdf + act.coulomb * np.sign(qdf)
    i = tm / (G * kt)
    P = (kt * G * qdf + R * i) * i
    r = act.regeneration if regeneration is None else regeneration
    return float(np.trapezoid(supply_by_hand(P, act.efficiency, r).sum(axis=1), tf))
