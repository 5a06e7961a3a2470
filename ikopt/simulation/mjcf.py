"""A MuJoCo model written from a robot's own Pinocchio model (MJCF XML), so that the simulated
plant has exactly the bodies, joint axes and placements, inertias, viscous joint friction and
gravity that ikopt planned with, and nothing else.

One MuJoCo body per Pinocchio joint, placed at the joint's placement in its parent's frame
(``model.jointPlacements``), carrying the joint's whole inertia (``model.inertias``: the bodies
Pinocchio merged onto it, centre of mass [m] and rotational inertia about it [kg m^2] in the
joint frame); revolute joints become ``hinge`` and prismatic ones ``slide`` joints about or along
the same axis; the robot's viscous friction [N m s/rad] is the joint ``damping``; Pinocchio's
``armature`` [kg m^2] the joint ``armature``; the model's gravity [m/s^2] the option ``gravity``.
Every Pinocchio frame that is not a joint frame (links, tool frames, the end effector) becomes a
``site`` of its joint's body at the same placement. Joint limits are not written as MuJoCo
limits (a limit would add constraint forces): the simulation reports their violations instead.
Contacts are disabled unless collision geometry is added (:mod:`ikopt.simulation.contacts`).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from ikopt.errors import ModelError
from ikopt.model.robot import Robot

log = logging.getLogger(__name__)

#: Pinocchio joint kinds -> (MuJoCo joint type, axis in the joint frame); unaligned joints
#: carry their own axis.
_ALIGNED = {
    "JointModelRX": ("hinge", (1.0, 0.0, 0.0)),
    "JointModelRY": ("hinge", (0.0, 1.0, 0.0)),
    "JointModelRZ": ("hinge", (0.0, 0.0, 1.0)),
    "JointModelPX": ("slide", (1.0, 0.0, 0.0)),
    "JointModelPY": ("slide", (0.0, 1.0, 0.0)),
    "JointModelPZ": ("slide", (0.0, 0.0, 1.0)),
}
_UNALIGNED = {"JointModelRevoluteUnaligned": "hinge", "JointModelPrismaticUnaligned": "slide"}


@dataclass(frozen=True)
class MjcfOptions:
    """What the MJCF holds besides the robot.

    timestep [s]: MuJoCo's step (one control update per step); integrator: MuJoCo's (``RK4``:
    on the shipped plans at 1 ms its kinetic-energy integral is within 2e-5 of the plan's where
    ``Euler``'s semi-implicit step lags by half a step, 5e-4 to 1.2e-3); contacts: whether contacts are enabled;
    extra_worldbody, extra_bodies, extra_assets: MJCF fragments added to the world body, per
    Pinocchio joint name inside that joint's body (collision geometry, obstacles), and to the
    assets (meshes).
    """

    timestep: float = 1e-3
    integrator: str = "RK4"
    contacts: bool = False
    extra_worldbody: str = ""
    extra_assets: str = ""
    extra_bodies: dict[str, str] = field(default_factory=dict)


def joint_kind(model: pin.Model, j: int) -> tuple[str, np.ndarray]:
    """MuJoCo joint type and unit axis (joint frame) of Pinocchio joint ``j``; a
    :class:`ModelError` for joints MuJoCo has no one-coordinate twin of (free, spherical,
    continuous joints written as cos/sin, composite joints)."""
    joint = model.joints[j]
    kind = joint.shortname()
    if kind in _ALIGNED:
        mj_type, axis = _ALIGNED[kind]
        return mj_type, np.array(axis)
    if kind in _UNALIGNED:
        axis = np.asarray(joint.extract().axis, dtype=float)
        return _UNALIGNED[kind], axis / np.linalg.norm(axis)
    raise ModelError(
        f"joint {model.names[j]!r} ({kind}): simulation supports revolute and prismatic joints "
        "with one coordinate"
    )


def _vec(v) -> str:
    return " ".join(repr(float(x)) for x in np.asarray(v, dtype=float).ravel())


def _quat(R: np.ndarray) -> str:
    q = pin.Quaternion(np.asarray(R, dtype=float))
    q.normalize()
    return _vec((q.w, q.x, q.y, q.z))


#: The smallest mass [kg] written on a moving body (MuJoCo refuses massless ones, such as the
#: x and y stages of a planar floating base); it changes M(q) by about this much times the
#: squared distance to the joints [m^2].
MIN_MASS = 1e-12

#: The smallest principal moment of inertia [kg m^2] written (MuJoCo refuses moments below
#: 1e-15 on a moving body); it changes M(q) by at most this much.
MIN_MOMENT = 1e-12


def physical_moments(moments: np.ndarray) -> np.ndarray:
    """Principal moments [kg m^2] MuJoCo accepts: each at least :data:`MIN_MOMENT`, and the
    two smaller ones raised equally until they satisfy the triangle inequality A + B >= C of a
    rigid body (a thin rod's zero moment about its axis; a planar model's base given only its
    moment about z). The largest moment is never changed, so neither is M(q) whenever the
    raised axes are ones no joint turns about (the planar arms)."""
    m = np.maximum(np.asarray(moments, dtype=float), MIN_MOMENT)
    order = np.argsort(m)
    a, b, c = m[order]
    gap = c - (a + b)
    if gap > 0:
        lift = np.array([0.5 * gap, 0.5 * gap, 0.0])
        m[order] = np.array([a, b, c]) + lift
    return m


def _inertial(inertia: pin.Inertia, name: str = "") -> str:
    """The body's ``inertial``: mass [kg], centre of mass [m], and the rotational inertia
    [kg m^2] as its principal moments and axes (``diaginertia`` and ``quat``: MuJoCo's
    ``fullinertia`` refuses the zero moment of a thin rod about its own axis)."""
    mass = max(float(inertia.mass), MIN_MASS)
    rot = np.asarray(inertia.inertia, dtype=float)
    rot = 0.5 * (rot + rot.T)
    off = np.abs(rot - np.diag(np.diag(rot))).max()
    if off == 0.0:
        moments, axes = np.diag(rot).copy(), np.eye(3)
    else:
        moments, axes = np.linalg.eigh(rot)
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
    lifted = physical_moments(moments)
    if np.max(lifted - moments) > 1e3 * MIN_MOMENT:
        log.warning("body %s: inertia moments %s kg m^2 are not a rigid body's (A + B < C); "
                    "MuJoCo is given %s", name, moments, lifted)  # fmt: skip
    moments = lifted
    return (f'<inertial pos="{_vec(inertia.lever)}" quat="{_quat(axes)}" mass="{mass!r}" '
            f'diaginertia="{_vec(moments)}"/>')  # fmt: skip


def _sites(model: pin.Model, j: int, seen: set[str]) -> list[str]:
    out = []
    for frame in model.frames:
        if frame.parentJoint != j or frame.type == pin.FrameType.JOINT or frame.name in seen:
            continue
        if j == 0 and frame.name == "universe":
            continue
        seen.add(frame.name)
        M = frame.placement
        out.append(f'<site name={quoteattr(frame.name)} pos="{_vec(M.translation)}" '
                   f'quat="{_quat(M.rotation)}" size="0.005"/>')  # fmt: skip
    return out


def robot_mjcf(robot: Robot, options: MjcfOptions | None = None) -> str:
    """The MJCF XML of ``robot`` (see the module's description)."""
    options = options or MjcfOptions()
    model = robot.model
    free_root = model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer"
    if robot.nq != robot.nv + (1 if free_root else 0):
        raise ModelError(f"robot {robot.name}: simulation needs one coordinate per joint "
                         f"(nq = {robot.nq}, nv = {robot.nv})")  # fmt: skip
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(model.parents[j], []).append(j)
    armature = np.asarray(getattr(model, "armature", np.zeros(model.nv)), dtype=float)
    seen: set[str] = set()

    def body(j: int, depth: int) -> list[str]:
        pad = "  " * depth
        name = model.names[j]
        M = model.jointPlacements[j]
        v = model.joints[j].idx_v
        lines = [
            f'{pad}<body name={quoteattr(name)} pos="{_vec(M.translation)}" '
            f'quat="{_quat(M.rotation)}">',
            f"{pad}  {_inertial(model.inertias[j], name)}",
        ]
        if j == 1 and free_root:  # a free-floating base: MuJoCo's free joint, no damping
            lines.append(f"{pad}  <freejoint name={quoteattr(name)}/>")
        else:
            mj_type, axis = joint_kind(model, j)
            lines.append(
                f'{pad}  <joint name={quoteattr(name)} type="{mj_type}" axis="{_vec(axis)}" '
                f'damping="{float(robot.friction[v])!r}" armature="{float(armature[v])!r}" '
                f'limited="false"/>'
            )
        lines += [f"{pad}  {s}" for s in _sites(model, j, seen)]
        if name in options.extra_bodies:
            lines.append(f"{pad}  {options.extra_bodies[name]}")
        for c in children.get(j, []):
            lines += body(c, depth + 1)
        lines.append(f"{pad}</body>")
        return lines

    world = [f"    {s}" for s in _sites(model, 0, seen)]
    if options.extra_worldbody:
        world.append(f"    {options.extra_worldbody}")
    for c in children.get(0, []):
        world += body(c, 2)
    gravity = _vec(model.gravity.linear)
    contact = "enable" if options.contacts else "disable"
    if not math.isfinite(options.timestep) or options.timestep <= 0:
        raise ModelError(f"timestep = {options.timestep!r}: must be a positive time [s]")
    return "\n".join([
        f"<mujoco model={quoteattr(robot.name)}>",
        '  <compiler angle="radian" autolimits="false" balanceinertia="false" '
        'boundmass="0" boundinertia="0"/>',
        f'  <option timestep="{options.timestep!r}" gravity="{gravity}" '
        f'integrator="{options.integrator}">',
        f'    <flag contact="{contact}" energy="enable"/>',
        "  </option>",
        *([f"  <asset>{options.extra_assets}</asset>"] if options.extra_assets else []),
        "  <worldbody>",
        *world,
        "  </worldbody>",
        "</mujoco>",
        "",
    ])  # fmt: skip


def mujoco_module():
    """The ``mujoco`` module, or an :class:`IkoptError` saying in one line how to install it."""
    from ikopt.errors import IkoptError

    try:
        import mujoco
    except ImportError:
        raise IkoptError(
            "simulation needs MuJoCo: pip install 'ikopt[sim]' (or pip install mujoco)"
        ) from None
    return mujoco


def full_mass_matrix(mjmodel, mjdata) -> np.ndarray:
    """M(q) [kg m^2] of the MuJoCo model at ``mjdata``'s state (after ``mj_forward`` or
    ``mj_inverse``), dense (nv, nv)."""
    mujoco = mujoco_module()
    out = np.zeros((mjmodel.nv, mjmodel.nv))
    try:
        mujoco.mj_fullM(mjmodel, mjdata, out)
    except TypeError:  # MuJoCo 3: mj_fullM(m, dst, qM)
        mujoco.mj_fullM(mjmodel, out, mjdata.qM)
    return out


def build_mujoco_model(robot: Robot, options: MjcfOptions | None = None):
    """The compiled ``mujoco.MjModel`` of ``robot`` (a :class:`ModelError` when MuJoCo refuses
    the model, with MuJoCo's message)."""
    mujoco = mujoco_module()
    xml = robot_mjcf(robot, options)
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        raise ModelError(f"robot {robot.name}: MuJoCo cannot compile its model: {exc}") from None
