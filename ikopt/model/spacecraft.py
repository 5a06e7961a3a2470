"""A spacecraft carrying an arm (thesis §3.2.2, §5.5, §7.5): a 6-D free-floating base (a rigid body
of given mass and inertia, Pinocchio's free-flyer root joint) with any arm mounted on it and
optional reaction wheels, in zero gravity, with a given system momentum.

The model's configuration is ``q = [p_b (3) [m], quat_b (4) (x, y, z, w), q_arm [rad], q_wheels
[rad]]`` and its velocity ``v = [v_b (6): linear [m/s], angular [rad/s] of the base in the base
frame, qd_arm [rad/s], qd_wheels [rad/s]]`` (Pinocchio's free-flyer conventions: the attitude is
a unit quaternion on SO(3), never Euler angles). The base coordinates are unactuated; the arm's
joints and the wheels are. The arm is any fixed-base :class:`~ikopt.model.robot.Robot` (a URDF,
an example-robot-data arm or a chain): its model is appended under the base at ``mount``.

A reaction wheel is a rotor spinning about a fixed ``axis`` of the base, with a speed [rad/s] and
a torque [N m] limit. Its mass belongs to the base's; the rotor is modelled as a thin disc, its
inertia I_w about the axis and I_w / 2 about the transverse axes, the transverse part taken out of
the base's given inertia (a rotor symmetric about its axis carries it as the base would, so the
dynamics are those of the given base inertia plus the rotors' spin; and every body is a physical
rigid body, as MuJoCo requires).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ikopt.errors import ModelError
from ikopt.model.robot import JointLimits, LinkInfo, Robot

#: Name of the base's free-flyer joint and of its body frame.
BASE_JOINT = "base"
BASE_FRAME = "base_body"


@dataclass(frozen=True)
class ReactionWheel:
    """A reaction wheel: ``axis`` (3) [-] its spin axis in the base frame (normalised),
    ``inertia`` [kg m^2] the rotor's about it, ``speed`` [rad/s] and ``torque`` [N m] its limits
    (inf: none), ``name`` its joint's name."""

    axis: tuple[float, float, float]
    inertia: float
    speed: float = np.inf
    torque: float = np.inf
    name: str = ""


@dataclass(frozen=True)
class FloatingBase:
    """The spacecraft's base body and the arm's mount.

    mass [kg]; inertia (3 x 3) [kg m^2] about the centre of mass in the base frame; com (3) [m]
    the centre of mass in the base frame; mount_translation (3) [m] and mount_rotation (3 x 3)
    [-]: the arm's root frame in the base frame; momentum (6): the system's linear [N s] and
    angular [N m s] momentum (about the inertial origin, inertial axes), zero by default, which
    every motion conserves.
    """

    mass: float
    inertia: tuple[tuple[float, float, float], ...]
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mount_translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mount_rotation: tuple[tuple[float, float, float], ...] = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
    momentum: tuple[float, ...] = (0.0,) * 6

    def check(self, name: str) -> None:
        """ModelError naming the first bad field (``name``: the robot, for the message)."""
        if not (np.isfinite(self.mass) and self.mass > 0):
            raise ModelError(f"spacecraft {name}: base mass = {self.mass} kg: must be positive")
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise ModelError(f"spacecraft {name}: base inertia: expected a finite 3x3 [kg m^2]")
        if not np.allclose(inertia, inertia.T) or np.min(np.linalg.eigvalsh(inertia)) <= 0:
            raise ModelError(
                f"spacecraft {name}: base inertia = {inertia.tolist()} kg m^2: must be symmetric "
                "positive definite (a free-floating base has inertia about every axis)"
            )
        R = np.asarray(self.mount_rotation, dtype=float)
        if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(
            R
        ) < 0:
            raise ModelError(f"spacecraft {name}: mount rotation is not a rotation matrix")
        for key, value, n in (("com", self.com, 3), ("mount translation", self.mount_translation,
                              3), ("momentum", self.momentum, 6)):  # fmt: skip
            v = np.asarray(value, dtype=float)
            if v.shape != (n,) or not np.all(np.isfinite(v)):
                raise ModelError(f"spacecraft {name}: base {key} = {value}: expected {n} finite "
                                 "numbers")  # fmt: skip


@dataclass(eq=False)
class Spacecraft(Robot):
    """A :class:`Robot` whose root is a free-floating base (see the module docstring):
    ``base`` its :class:`FloatingBase`, ``wheels`` its :class:`ReactionWheel` s, ``arm_dof``
    the arm's joint count; ``momentum`` (6) [N s, N m s] the conserved system momentum."""

    base: FloatingBase | None = None
    wheels: tuple[ReactionWheel, ...] = field(default=())
    arm_dof: int = 0

    @property
    def momentum(self) -> np.ndarray:
        """The conserved system momentum (6): linear [N s], angular about the origin [N m s]."""
        return np.asarray(self.base.momentum, dtype=float)

    @property
    def wheel_velocity_indices(self) -> np.ndarray:
        """Velocity indices of the reaction wheels."""
        return np.arange(self.nv - len(self.wheels), self.nv)

    def base_pose(self, q: np.ndarray) -> pin.SE3:
        """The base's inertial placement (position [m], rotation) at ``q``."""
        return pin.XYZQUATToSE3(np.asarray(q, dtype=float)[:7])


def _wheel_axis(wheel: ReactionWheel, name: str) -> np.ndarray:
    axis = np.asarray(wheel.axis, dtype=float)
    norm = float(np.linalg.norm(axis)) if axis.shape == (3,) else 0.0
    if not np.isfinite(norm) or norm < 1e-12:
        raise ModelError(f"spacecraft {name}: wheel {wheel.name!r} axis = {wheel.axis}: "
                         "expected a nonzero 3-vector")  # fmt: skip
    if not (np.isfinite(wheel.inertia) and wheel.inertia > 0):
        raise ModelError(f"spacecraft {name}: wheel {wheel.name!r} inertia = {wheel.inertia} "
                         "kg m^2: must be positive")  # fmt: skip
    for key, value, unit in (("speed", wheel.speed, "rad/s"), ("torque", wheel.torque, "N m")):
        if not value > 0:
            raise ModelError(f"spacecraft {name}: wheel {wheel.name!r} {key} = {value} {unit}: "
                             "must be positive")  # fmt: skip
    return axis / norm


def build_spacecraft(
    arm: Robot,
    base: FloatingBase,
    wheels: tuple[ReactionWheel, ...] = (),
    name: str | None = None,
) -> Spacecraft:
    """``arm`` (a fixed-base robot) mounted on the free-floating ``base`` with ``wheels``, in
    zero gravity. The arm's limits, friction, actuators and end-effector frame are kept; the
    base coordinates have no limit and no motor."""
    name = name or f"{arm.name}_spacecraft"
    if arm.floating_base:
        raise ModelError(f"spacecraft {name}: the arm {arm.name} already has a floating base")
    base.check(name)
    axes = [_wheel_axis(w, name) for w in wheels]
    rotors = [w.inertia * (0.5 * (np.eye(3) - np.outer(a, a)) + np.outer(a, a))
              for w, a in zip(wheels, axes)]  # fmt: skip
    body = np.array(base.inertia, float) - sum(R - w.inertia * np.outer(a, a)
                                               for R, w, a in zip(rotors, wheels, axes))
    if wheels and np.min(np.linalg.eigvalsh(body)) <= 0:
        raise ModelError(f"spacecraft {name}: the base inertia is smaller than its wheels' "
                         "transverse inertia (I_w / 2 each)")  # fmt: skip
    root = pin.Model()
    root.name = name
    jb = root.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), BASE_JOINT)
    root.appendBodyToJoint(
        jb, pin.Inertia(base.mass, np.array(base.com, float), body), pin.SE3.Identity()
    )
    root.addJointFrame(jb)
    fb = root.addBodyFrame(BASE_FRAME, jb, pin.SE3.Identity(), -1)
    mount = pin.SE3(np.array(base.mount_rotation, float), np.array(base.mount_translation, float))
    model = pin.appendModel(root, arm.model, fb, mount)
    for k, (wheel, axis, rotor) in enumerate(zip(wheels, axes, rotors)):
        jw = model.addJoint(jb, pin.JointModelRevoluteUnaligned(axis), pin.SE3.Identity(),
                            wheel.name or f"wheel{k + 1}")  # fmt: skip
        model.appendBodyToJoint(jw, pin.Inertia(0.0, np.zeros(3), rotor), pin.SE3.Identity())
    model.gravity = pin.Motion.Zero()
    na, nw = arm.nv, len(wheels)
    inf6, inf7 = np.full(6, np.inf), np.full(7, np.inf)
    w_speed = np.array([w.speed for w in wheels], dtype=float)
    w_torque = np.array([w.torque for w in wheels], dtype=float)
    limits = JointLimits(
        lower=np.concatenate([-inf7, arm.limits.lower, np.full(nw, -np.inf)]),
        upper=np.concatenate([inf7, arm.limits.upper, np.full(nw, np.inf)]),
        velocity=np.concatenate([inf6, arm.limits.velocity, w_speed]),
        torque=np.concatenate([inf6, arm.limits.torque, w_torque]),
        power=np.concatenate([inf6, arm.limits.power, np.full(nw, np.inf)]),
    )
    model.lowerPositionLimit = np.where(np.isfinite(limits.lower), limits.lower, -1e10)
    model.upperPositionLimit = np.where(np.isfinite(limits.upper), limits.upper, 1e10)
    links = (
        LinkInfo(BASE_FRAME, float(base.mass), tuple(float(c) for c in base.com),
                 tuple(tuple(float(v) for v in r) for r in base.inertia)),
        *arm.links,
        *(LinkInfo(model.names[model.njoints - nw + k], 0.0, (0.0, 0.0, 0.0),
                   tuple(tuple(float(v) for v in r) for r in rotor))
          for k, rotor in enumerate(rotors)),
    )  # fmt: skip
    drawing = (BASE_FRAME, *(f for f in arm.drawing_frames if model.existFrame(f)))
    return Spacecraft(
        model=model,
        ee_frame=arm.ee_frame,
        task_space=arm.task_space,
        limits=limits,
        friction=np.concatenate([np.zeros(6), arm.friction, np.zeros(nw)]),
        name=name,
        actuated=np.concatenate([np.zeros(6, bool), np.ones(na + nw, bool)]),
        drawing_frames=drawing,
        source=f"{arm.source or arm.name} on a free-floating base",
        links=links,
        actuators=None,
        base=base,
        wheels=tuple(wheels),
        arm_dof=na,
    )


def spacecraft_configuration(
    q_arm, base_position=(0.0, 0.0, 0.0), base_quaternion=(0.0, 0.0, 0.0, 1.0), q_wheels=None,
    robot: Spacecraft | None = None,
) -> np.ndarray:
    """The configuration vector [p_b [m], quat_b (x, y, z, w), q_arm [rad], q_wheels [rad]]
    (wheels at zero unless given; their count from ``robot``)."""
    quat = np.asarray(base_quaternion, dtype=float)
    quat = quat / np.linalg.norm(quat)
    nw = 0 if robot is None else len(robot.wheels)
    wheels = np.zeros(nw) if q_wheels is None else np.asarray(q_wheels, dtype=float)
    return np.concatenate([np.asarray(base_position, float), quat, np.asarray(q_arm, float),
                           wheels])  # fmt: skip
