"""Numeric dynamics along a joint trajectory (Pinocchio), computed once and shared by every cost
and constraint that evaluates the trajectory."""

from __future__ import annotations

import functools

import numpy as np

from ikopt.model.actuators import MotorState, Smoothing
from ikopt.model.robot import Robot


class NodeSeries:
    """Per-node quantities of ``q`` (N, nq) [rad], ``qd``, ``qdd`` (N, nv) [rad/s], [rad/s^2]:
    ``tau`` (N, nv) rigid-body torques [N m], ``tau_friction`` with viscous friction,
    ``kinetic_energy`` (N,) [J], ``motor`` (the actuated joints' motor quantities, when the
    robot has actuators), each computed on first use.

    ``grid`` = (dt [s], zero_initial, cyclic) when the nodes are a uniform grid's: then
    :attr:`central` gives the same positions with the central scheme's velocities and
    accelerations and the trapezoid weights (:func:`ikopt.model.central.central`),
    on which the motor costs integrate."""

    def __init__(
        self, robot: Robot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
        grid: tuple[float, bool, bool] | None = None,
    ) -> None:  # fmt: skip
        self.robot, self.q, self.qd, self.qdd, self.grid = robot, q, qd, qdd, grid

    def __len__(self) -> int:
        return len(self.q)

    @functools.cached_property
    def tau(self) -> np.ndarray:
        r = self.robot
        return np.array([r.inverse_dynamics(q, v, a) for q, v, a in zip(self.q, self.qd, self.qdd)])

    @functools.cached_property
    def tau_friction(self) -> np.ndarray:
        return self.tau + self.qd * self.robot.friction

    def torque(self, friction: bool) -> np.ndarray:
        """Joint torques [N m], with viscous friction or without."""
        return self.tau_friction if friction else self.tau

    @functools.cached_property
    def central(self) -> tuple[NodeSeries, np.ndarray] | None:
        """(series of the central scheme, trapezoid weights [s]), or None without a grid."""
        if self.grid is None:
            return None
        from ikopt.model import central

        dt, zero_initial, cyclic = self.grid
        qd, qdd = central.central(self.q, dt, zero_initial, cyclic)
        weights = central.trapezoid_weights(len(self.q), dt, cyclic)
        return NodeSeries(self.robot, self.q, qd, qdd), weights

    def on_scheme(self, scheme, weights: np.ndarray | None = None):
        """(series, weights [s]) of the difference scheme ``scheme`` (a
        :class:`~ikopt.model.central.Scheme` or its value): :attr:`central` for the central
        scheme when the series knows its grid, else this series and the given weights (the
        backward scheme, or nodes without a grid)."""
        from ikopt.model.central import Scheme

        central = self.central if Scheme(scheme) is Scheme.CENTRAL else None
        return (self, weights) if central is None else central

    @functools.cached_property
    def kinetic_energy(self) -> np.ndarray:
        r = self.robot
        return np.array([r.kinetic_energy(q, v) for q, v in zip(self.q, self.qd)])

    @functools.cached_property
    def motor(self) -> MotorState:
        """Exact (non-smooth) motor quantities of the actuated joints (nodes, joints)."""
        return self.motor_state(None)

    def motor_state(self, smoothing: Smoothing | None) -> MotorState:
        """Motor quantities of the actuated joints, exact or with ``smoothing``."""
        from ikopt.model.motor import actuators_of

        r = self.robot
        act = np.asarray(r.actuated, dtype=bool)
        return actuators_of(r).state(self.tau[:, act], self.qd[:, act], self.qdd[:, act], smoothing)
