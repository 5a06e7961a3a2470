"""Actuator models: per actuated joint a DC motor behind a gearbox, and the motor equations that
turn a joint motion into currents, voltages and the electrical power drawn from the supply.

Per actuated joint i (gear ratio G, torque constant k_t, winding resistance R, rotor inertia
J_m, viscous friction b, Coulomb friction f_c, drive efficiency eta, regeneration efficiency r):

* joint torque the motor delivers through the gearbox [N m] (rotor inertia reflected onto the
  joint as G^2 J_m, friction on the joint side)::

      tau_m = tau_rnea + G^2 J_m qdd + b qd + f_c sign(qd)

* motor current [A] and terminal voltage [V] (back-EMF constant = k_t in SI units)::

      i = tau_m / (G k_t),    V = k_t G qd + R i

* electrical power at the motor terminals [W]: the motor's mechanical power plus the copper
  losses, ``P = V i = tau_m qd + R i^2``;
* power drawn from the supply [W]: ``P / eta`` while the motor draws power (P > 0), and
  ``r eta P`` while it brakes (P < 0: a fraction r of the braking power is recovered, r = 0
  clips it at zero). Written as ``r eta P + w max(P, 0)`` with ``w = 1/eta - r eta >= 0``
  (:meth:`ActuatorSet.supply_parts`): a linear part and a clipped one.

Every function takes numpy arrays (rows are nodes, columns the actuated joints) or a CasADi
column (one node) alike. With a :class:`Smoothing` the Coulomb friction's sign is replaced by
``tanh(qd / delta)``; without one the exact expression is evaluated (its error bound is
:func:`torque_smoothing_error`, used by the costs). The clip ``max(P, 0)`` is not smoothed: the
NLPs lift it (a slack s >= 0, s >= P per node and joint; :mod:`ikopt.transcription.nlp`), which is
exact at their solutions.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ikopt.settings import Settings, field, non_negative, positive

inf = math.inf


def _unit_interval(x) -> bool:
    return 0.0 <= x <= 1.0


def _efficiency(x) -> bool:
    return 0.0 < x <= 1.0


@dataclass(frozen=True)
class Actuator(Settings):
    """One joint's motor and gearbox (every field checked when made, from Python or YAML)."""

    gear_ratio: float = field(unit="[-]", check=positive, reason="must be positive",
                              doc="G: motor angle per joint angle")  # fmt: skip
    torque_constant: float = field(
        unit="[N m/A]", check=positive, reason="must be positive",
        doc="k_t, also the back-EMF constant [V s/rad]",
    )  # fmt: skip
    resistance: float = field(unit="[ohm]", check=non_negative, reason="cannot be negative",
                              doc="R: winding (terminal) resistance")  # fmt: skip
    rotor_inertia: float = field(
        0.0, unit="[kg m^2]", check=non_negative, reason="cannot be negative",
        doc="J_m, motor side; reflected as G^2 J_m onto the joint",
    )  # fmt: skip
    viscous_friction: float = field(0.0, unit="[N m s/rad]", check=non_negative,
                                    reason="cannot be negative", doc="b, joint side")  # fmt: skip
    coulomb_friction: float = field(0.0, unit="[N m]", check=non_negative,
                                    reason="cannot be negative", doc="f_c, joint side")  # fmt: skip
    efficiency: float = field(1.0, unit="[-]", check=_efficiency, reason="must be in (0, 1]",
                              doc="eta: drive (amplifier and gearbox) efficiency")  # fmt: skip
    regeneration: float = field(
        0.0, unit="[-]", check=_unit_interval, reason="must be in [0, 1]",
        doc="r: fraction of the braking power recovered (0: clipped at zero)",
    )  # fmt: skip
    max_current: float = field(inf, unit="[A]", check=positive, reason="must be positive",
                               doc="rated current ('robot' in a motor_current limit)")  # fmt: skip
    max_voltage: float = field(inf, unit="[V]", check=positive, reason="must be positive",
                               doc="supply voltage ('robot' in a motor_voltage limit)")  # fmt: skip
    source: str = field("", doc="where the numbers come from")


@dataclass(frozen=True)
class Smoothing(Settings):
    """Width of the smooth approximation used by the NLPs: ``sign(qd) ~ tanh(qd / velocity)``
    in the Coulomb friction (the clips at zero are lifted, not smoothed)."""

    velocity: float = field(1e-2, unit="[rad/s]", check=positive, reason="must be positive",
                            doc="width of the Coulomb friction's sign")  # fmt: skip


@dataclass(frozen=True)
class MotorState:
    """Motor quantities at one node or at every node: ``torque`` tau_m [N m] (joint side),
    ``current`` [A], ``voltage`` [V], ``power`` V i [W], ``copper`` R i^2 [W],
    ``mechanical`` tau_m qd [W]; arrays (nodes, joints) or CasADi columns."""

    torque: object
    current: object
    voltage: object
    power: object
    copper: object
    mechanical: object


@dataclass(frozen=True, eq=False)
class ActuatorSet:
    """The actuators of a robot, one per actuated velocity coordinate in order."""

    actuators: tuple[Actuator, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "actuators", tuple(self.actuators))
        for k, a in enumerate(self.actuators):
            if not isinstance(a, Actuator):
                from ikopt.errors import ModelError

                raise ModelError(f"actuators[{k}] = {a!r}: expected an Actuator")

    @staticmethod
    def uniform(n: int, actuator: Actuator) -> ActuatorSet:
        """``n`` copies of one actuator."""
        return ActuatorSet((actuator,) * n)

    def __len__(self) -> int:
        return len(self.actuators)

    def _column(self, name: str) -> np.ndarray:
        return np.array([getattr(a, name) for a in self.actuators], dtype=float)

    # -- per-joint coefficients (n,) -------------------------------------------------------------
    @functools.cached_property
    def gear(self) -> np.ndarray:
        return self._column("gear_ratio")

    @functools.cached_property
    def torque_constant(self) -> np.ndarray:
        return self._column("torque_constant")

    @functools.cached_property
    def resistance(self) -> np.ndarray:
        return self._column("resistance")

    @functools.cached_property
    def reflected_inertia(self) -> np.ndarray:
        """G^2 J_m [kg m^2]."""
        return self.gear**2 * self._column("rotor_inertia")

    @functools.cached_property
    def viscous(self) -> np.ndarray:
        return self._column("viscous_friction")

    @functools.cached_property
    def coulomb(self) -> np.ndarray:
        return self._column("coulomb_friction")

    @functools.cached_property
    def efficiency(self) -> np.ndarray:
        return self._column("efficiency")

    @functools.cached_property
    def regeneration(self) -> np.ndarray:
        return self._column("regeneration")

    @functools.cached_property
    def max_current(self) -> np.ndarray:
        return self._column("max_current")

    @functools.cached_property
    def max_voltage(self) -> np.ndarray:
        return self._column("max_voltage")

    @functools.cached_property
    def current_per_torque(self) -> np.ndarray:
        """1 / (G k_t) [A / (N m)]."""
        return 1.0 / (self.gear * self.torque_constant)

    @functools.cached_property
    def supply_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """(r eta, w) of the supply power r eta P + w max(P, 0) [-], w = 1/eta - r eta >= 0."""
        eta, r = self.efficiency, self.regeneration
        return r * eta, 1.0 / eta - r * eta

    def with_regeneration(self, r: float) -> ActuatorSet:
        """The same actuators with regeneration efficiency ``r`` [-] on every joint."""
        import dataclasses

        return ActuatorSet(tuple(dataclasses.replace(a, regeneration=r) for a in self.actuators))

    # -- the motor equations ---------------------------------------------------------------------
    def state(self, tau, qd, qdd, smoothing: Smoothing | None = None) -> MotorState:
        """Motor quantities from the rigid-body torques ``tau`` [N m], ``qd`` [rad/s] and ``qdd``
        [rad/s^2] of the actuated joints (exact, or smoothed Coulomb friction)."""
        c = _coef(tau)
        torque = (
            tau + c(self.reflected_inertia) * qdd + c(self.viscous) * qd
            + c(self.coulomb) * sign(qd, None if smoothing is None else smoothing.velocity)
        )  # fmt: skip
        current = c(self.current_per_torque) * torque
        voltage = c(self.torque_constant * self.gear) * qd + c(self.resistance) * current
        copper = c(self.resistance) * current * current
        mechanical = torque * qd
        return MotorState(torque, current, voltage, mechanical + copper, copper, mechanical)

    def supply_parts(self, power):
        """(linear part [W], weights w [-], clipped quantity [W]) of the supply power
        ``linear + w max(clipped, 0)`` for terminal powers ``power`` [W]."""
        a, w = self.supply_coefficients
        return _coef(power)(a) * power, w, power

    def supply_power(self, power):
        """Power drawn from the supply [W] for terminal powers ``power`` [W] (exact)."""
        linear, w, clipped = self.supply_parts(power)
        return linear + _coef(power)(w) * positive_part(clipped)

    def describe(self) -> list[dict]:
        import dataclasses

        return [
            {k: (v if not (isinstance(v, float) and math.isinf(v)) else None)
             for k, v in dataclasses.asdict(a).items()}
            for a in self.actuators
        ]  # fmt: skip


# -- smooth and exact non-smooth pieces ----------------------------------------------------------
def sign(x, width: float | None):
    """sign(x), or tanh(x / width) when ``width`` [unit of x] is given."""
    lib = _lib(x)
    return lib.sign(x) if width is None else lib.tanh(x / width)


def positive_part(x):
    """max(x, 0) (numpy, or CasADi's fmax: evaluated, never differentiated by the NLPs, which
    lift it)."""
    lib = _lib(x)
    return np.maximum(x, 0.0) if lib is np else lib.fmax(x, 0)


def torque_smoothing_error(coulomb: np.ndarray, qd: np.ndarray, width: float) -> np.ndarray:
    """|f_c (tanh(qd / w) - sign(qd))| [N m] = f_c (1 - tanh(|qd| / w)) for qd != 0, 0 at qd = 0;
    times |qd| it is at most 0.2785 f_c w (the largest u (1 - tanh u))."""
    qd = np.asarray(qd, dtype=float)
    return np.where(qd == 0.0, 0.0, coulomb * (1.0 - np.tanh(np.abs(qd) / width)))


def _lib(x):
    if isinstance(x, np.ndarray):
        return np
    import casadi

    return casadi


def _coef(like):
    """Per-joint coefficient vectors in the shape ``like`` broadcasts with."""
    if isinstance(like, np.ndarray):
        return lambda v: v
    import casadi

    return lambda v: casadi.DM(v)
