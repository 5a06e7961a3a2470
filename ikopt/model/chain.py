"""Serial chains described by parameters (the YAML ``robot: {chain: ...}`` form), optionally on a
planar floating base with a reaction wheel, built into a :class:`~ikopt.model.robot.Robot`."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
import pinocchio as pin

from ikopt.model.robot import JointLimits, LinkInfo, Robot, TaskSpace


class JointType(Enum):
    """Joint of a chain link, about or along an axis of the link's own frame."""

    REVOLUTE_X = "revolute_x"
    REVOLUTE_Y = "revolute_y"
    REVOLUTE_Z = "revolute_z"
    PRISMATIC_X = "prismatic_x"
    PRISMATIC_Y = "prismatic_y"
    PRISMATIC_Z = "prismatic_z"

    def joint_model(self):
        return {
            JointType.REVOLUTE_X: pin.JointModelRX,
            JointType.REVOLUTE_Y: pin.JointModelRY,
            JointType.REVOLUTE_Z: pin.JointModelRZ,
            JointType.PRISMATIC_X: pin.JointModelPX,
            JointType.PRISMATIC_Y: pin.JointModelPY,
            JointType.PRISMATIC_Z: pin.JointModelPZ,
        }[self]()


@dataclass(frozen=True)
class BodySpec:
    """Rigid body: mass [kg], centre of mass [m] in its joint frame, rotational inertia about the
    centre of mass [kg m^2] (3 x 3, symmetric)."""

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]

    def pinocchio(self) -> pin.Inertia:
        return pin.Inertia(self.mass, np.array(self.com), np.array(self.inertia))


@dataclass(frozen=True)
class LinkSpec:
    """One link of a chain and the joint that moves it.

    offset: position [m] of the next joint (or of the end effector, for the last link) in this
    link's frame; rpy: roll-pitch-yaw [rad] of the next joint's frame in this link's frame.
    lower/upper [rad or m], velocity [rad/s], torque [N m], power [W]: limits (inf = none);
    friction: viscous coefficient [N m s/rad].
    """

    joint: JointType
    body: BodySpec
    offset: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    lower: float = -np.inf
    upper: float = np.inf
    velocity: float = np.inf
    torque: float = np.inf
    power: float = np.inf
    friction: float = 0.0
    name: str = ""


class BaseKind(Enum):
    """How the chain's first joint is held."""

    FIXED = "fixed"  # bolted to the world
    PLANAR_FLOATING = "planar_floating"  # free in the x-y plane: x [m], y [m], yaw [rad]


@dataclass(frozen=True)
class ChainSpec:
    """A serial chain; with a floating base, ``base_body`` is the spacecraft and
    ``reaction_wheel_inertia`` [kg m^2] (about z, its mass counted in the base) adds a wheel."""

    links: tuple[LinkSpec, ...]
    task_space: TaskSpace = TaskSpace.XY
    gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base: BaseKind = BaseKind.FIXED
    base_body: BodySpec | None = None
    reaction_wheel_inertia: float | None = None
    name: str = "chain"


def _placement(offset, rpy) -> pin.SE3:
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(offset, dtype=float))


def build_chain(spec: ChainSpec, source: str = "") -> Robot:
    """Build the Pinocchio model of ``spec`` and wrap it as a :class:`Robot`."""
    model = pin.Model()
    model.name = spec.name
    model.gravity = pin.Motion(np.array(spec.gravity, dtype=float), np.zeros(3))
    lower, upper, vel, torque, power, friction, actuated = [], [], [], [], [], [], []
    parent, place = 0, pin.SE3.Identity()
    drawing: list[str] = []
    if spec.base is BaseKind.PLANAR_FLOATING:
        # A planar root joint as x, y, yaw in sequence, so that q and qd have the same size.
        for axis_name, joint in (("x", pin.JointModelPX()), ("y", pin.JointModelPY())):
            parent = model.addJoint(parent, joint, pin.SE3.Identity(), f"base_{axis_name}")
        parent = model.addJoint(parent, pin.JointModelRZ(), pin.SE3.Identity(), "base_yaw")
        model.addJointFrame(parent)
        if spec.base_body is not None:
            model.appendBodyToJoint(parent, spec.base_body.pinocchio(), pin.SE3.Identity())
        model.addBodyFrame("base", parent, pin.SE3.Identity(), -1)
        for _ in range(3):
            lower.append(-np.inf), upper.append(np.inf), vel.append(np.inf)
            torque.append(0.0), power.append(np.inf), friction.append(0.0), actuated.append(False)
    base_joint = parent
    links_info = []
    if spec.base is BaseKind.PLANAR_FLOATING and spec.base_body is not None:
        b = spec.base_body
        links_info.append(
            LinkInfo("base", b.mass, tuple(b.com), tuple(tuple(r) for r in b.inertia))
        )
    for k, link in enumerate(spec.links):
        name = link.name or f"joint{k + 1}"
        parent = model.addJoint(parent, link.joint.joint_model(), place, name)
        model.addJointFrame(parent)
        model.appendBodyToJoint(parent, link.body.pinocchio(), pin.SE3.Identity())
        model.addBodyFrame(f"link{k + 1}", parent, pin.SE3.Identity(), -1)
        drawing.append(name)
        place = _placement(link.offset, link.rpy)
        lower.append(link.lower), upper.append(link.upper), vel.append(link.velocity)
        torque.append(link.torque), power.append(link.power), friction.append(link.friction)
        actuated.append(True)
        links_info.append(
            LinkInfo(
                name=f"link{k + 1}",
                mass=link.body.mass,
                com=tuple(link.body.com),
                inertia=tuple(tuple(r) for r in link.body.inertia),
                length=float(np.linalg.norm(link.offset)),
            )
        )
    model.addFrame(pin.Frame("ee", parent, place, pin.FrameType.OP_FRAME))
    drawing.append("ee")
    if spec.base is BaseKind.PLANAR_FLOATING and spec.reaction_wheel_inertia is not None:
        wheel = model.addJoint(base_joint, pin.JointModelRZ(), pin.SE3.Identity(), "wheel")
        Iw = spec.reaction_wheel_inertia
        model.appendBodyToJoint(
            wheel, pin.Inertia(0.0, np.zeros(3), np.diag([0.0, 0.0, Iw])), pin.SE3.Identity()
        )
        lower.append(-np.inf), upper.append(np.inf), vel.append(np.inf)
        torque.append(np.inf), power.append(np.inf), friction.append(0.0), actuated.append(True)
        inertia_w = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, Iw))
        links_info.append(LinkInfo("reaction_wheel", 0.0, (0.0, 0.0, 0.0), inertia_w))
    if spec.base is BaseKind.PLANAR_FLOATING:
        drawing.insert(0, "base")
    limits = JointLimits(
        lower=np.array(lower), upper=np.array(upper), velocity=np.array(vel),
        torque=np.array(torque), power=np.array(power),
    )  # fmt: skip
    model.lowerPositionLimit = np.where(np.isfinite(limits.lower), limits.lower, -1e10)
    model.upperPositionLimit = np.where(np.isfinite(limits.upper), limits.upper, 1e10)
    return Robot(
        model=model,
        ee_frame="ee",
        task_space=spec.task_space,
        limits=limits,
        friction=np.array(friction),
        name=spec.name,
        actuated=np.array(actuated),
        drawing_frames=tuple(drawing),
        source=source or "chain parameters",
        links=tuple(links_info),
    )


def rod(mass: float, com: float, inertia_z: float) -> BodySpec:
    """A planar link along x: centre of mass ``com`` [m] on the x axis, ``inertia_z`` [kg m^2]
    about z through it (and about y; a thin rod has none about its own axis)."""
    return BodySpec(
        mass=mass,
        com=(com, 0.0, 0.0),
        inertia=((0.0, 0.0, 0.0), (0.0, inertia_z, 0.0), (0.0, 0.0, inertia_z)),
    )
