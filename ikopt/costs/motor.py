"""The shared base of the costs on the actuators' motor equations (:mod:`ikopt.model.actuators`):
the integrand as a linear part plus clipped parts (lifted by the NLPs), the smoothed Coulomb
friction for the NLPs, the exact integrand for the evaluation, and the bound between them."""

from __future__ import annotations

from abc import abstractmethod

import numpy as np

from ikopt.costs.base import Cost, Lifted
from ikopt.model.actuators import ActuatorSet, MotorState, Smoothing, positive_part
from ikopt.model.central import Scheme
from ikopt.model.motor import actuators_of, symbolic_motor_state
from ikopt.model.series import NodeSeries


def joint_sum(x):
    """Sum over the joints: per node of an (N, n) array, or of a CasADi column."""
    if isinstance(x, np.ndarray):
        return np.sum(x, axis=1)
    import casadi

    return casadi.sum1(x)


class MotorCost(Cost):
    """A cost whose integrand is a sum over the actuated joints of motor quantities [W], each a
    linear part plus w max(p, 0) (w >= 0 per joint; :meth:`clip_parts`).

    ``smoothing`` gives the Coulomb friction's width the NLPs use
    (:class:`~ikopt.model.actuators.Smoothing`); the clips are not smoothed: the NLPs lift them
    (:meth:`lifted`: per node and joint a slack s >= 0, s >= p, w s in the integrand, exact at a
    solution, where s = max(p, 0)). ``values`` is the exact integrand, ``smoothed_values`` the one
    the NLPs minimise (tanh Coulomb sign, exact clip), and ``smoothing_bound`` bounds the
    difference of their integrals [J].

    The integrals are on the central difference scheme with the trapezoid rule (``scheme``;
    :mod:`ikopt.transcription.differences` says why: the backward scheme's lag between velocity
    and acceleration adds a spurious first-order dissipation to the inertial power): on
    ``series.central`` when the series knows its grid, else on the series' own nodes with the
    given weights. :meth:`with_scheme` gives the same cost on the backward scheme (for
    measuring the difference; scripts/reproduce/reproduce_electrical.py)."""

    unit = "J"
    requires_actuators = True
    scheme = Scheme.CENTRAL

    def __init__(self, smoothing: Smoothing | None = None) -> None:
        self.smoothing = Smoothing() if smoothing is None else smoothing

    @abstractmethod
    def clip_parts(self, actuators: ActuatorSet, state: MotorState):
        """(linear, w, p): the per-joint integrand [W] is ``linear + w max(p, 0)``; ``w`` (n,)
        >= 0 [-] (None: no clipped part), ``linear`` and ``p`` [W] per joint."""

    @abstractmethod
    def node_bound(self, actuators: ActuatorSet, state: MotorState, qd: np.ndarray) -> np.ndarray:
        """Per node and joint, an upper bound of |smoothed - exact integrand| [W], from the
        exact state and the actuated joints' velocities ``qd`` [rad/s]."""

    def node_power(self, actuators: ActuatorSet, state: MotorState):
        """The per-joint integrand [W] of a motor state (exact clip)."""
        linear, w, p = self.clip_parts(actuators, state)
        if w is None:
            return linear
        if isinstance(p, np.ndarray):
            return linear + w * positive_part(p)
        import casadi

        return linear + casadi.DM(w) * positive_part(p)

    def integrand(self, robot, q, qd, qdd):
        """The integrand (SX) with the smoothed Coulomb sign and the exact clip (fmax): what
        the lifted NLP objective equals at tight slacks; scores candidates."""
        state = symbolic_motor_state(robot, q, qd, qdd, self.smoothing)
        return joint_sum(self.node_power(actuators_of(robot), state))

    def lifted(self, robot, q, qd, qdd) -> Lifted:
        import casadi

        state = symbolic_motor_state(robot, q, qd, qdd, self.smoothing)
        linear, w, p = self.clip_parts(actuators_of(robot), state)
        if w is None:
            return Lifted(joint_sum(linear), np.zeros(0), casadi.SX(0, 1))
        keep = [j for j in range(len(w)) if w[j] > 0.0]  # w = 0: nothing clipped
        return Lifted(joint_sum(linear), np.asarray(w, dtype=float)[keep], p[keep])

    def values(self, series: NodeSeries) -> np.ndarray:
        actuators = actuators_of(series.robot)
        return joint_sum(self.node_power(actuators, series.motor))

    def with_scheme(self, scheme) -> MotorCost:
        """A copy integrating on ``scheme``: a :class:`~ikopt.model.central.Scheme` or its value
        ("central" or "backward")."""
        try:
            scheme = Scheme(scheme)
        except ValueError:
            from ikopt.errors import ModelError

            raise ModelError(
                f"{self.name}: scheme = {scheme}: not 'central' or 'backward'"
            ) from None
        import copy

        out = copy.copy(self)
        out.scheme = scheme
        return out

    def integral(self, series: NodeSeries, weights: np.ndarray) -> float:
        """The exact integral [J] (central scheme, trapezoid rule, when ``series`` has a grid)."""
        series, weights = series.on_scheme(self.scheme, weights)
        return float(weights @ self.values(series))

    def smoothed_integral(self, series: NodeSeries, weights: np.ndarray) -> float:
        """The integral the NLPs minimise [J], numerically (same scheme as :meth:`integral`)."""
        series, weights = series.on_scheme(self.scheme, weights)
        return float(weights @ self.smoothed_values(series))

    def smoothed_values(self, series: NodeSeries) -> np.ndarray:
        """The integrand the NLPs minimise at tight slacks, numerically (N,) [W]."""
        state = series.motor_state(self.smoothing)
        return joint_sum(self.node_power(actuators_of(series.robot), state))

    def smoothing_bound(self, series: NodeSeries, weights: np.ndarray) -> float:
        """An upper bound of |smoothed integral - exact integral| [J] along the trajectory."""
        series, weights = series.on_scheme(self.scheme, weights)
        act = np.asarray(series.robot.actuated, dtype=bool)
        bound = self.node_bound(actuators_of(series.robot), series.motor, series.qd[:, act])
        return float(weights @ joint_sum(bound))

    def copper_bound(self, actuators: ActuatorSet, state: MotorState, qd) -> np.ndarray:
        """Bound of the copper losses' smoothing error [W]: R k^2 d (2 |tau_m| + d), k = 1/(G k_t),
        d the Coulomb torque's smoothing error."""
        d = self.torque_error(actuators, qd)
        k = actuators.current_per_torque
        return actuators.resistance * k**2 * d * (2.0 * np.abs(state.torque) + d)

    def torque_error(self, actuators: ActuatorSet, qd) -> np.ndarray:
        from ikopt.model.actuators import torque_smoothing_error

        return torque_smoothing_error(actuators.coulomb, qd, self.smoothing.velocity)

    def describe(self) -> dict:
        return {"kind": self.name, "unit": self.unit, "scheme": Scheme(self.scheme).value,
                "smoothing": {"velocity_rad_s": self.smoothing.velocity},
                "clip": "lifted"}  # fmt: skip

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.smoothing})"
