"""The thesis's reference arms (Tables 3-1 and 3-2 as ERRATA.md reads them) and the
example-robot-data arms, by name."""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass
from pathlib import Path

from ikopt.errors import ModelError
from ikopt.model.chain import BaseKind, BodySpec, ChainSpec, JointType, LinkSpec, build_chain, rod
from ikopt.model.robot import Robot, TaskSpace

# Table 3-1: mass [kg], length [m], inertia about the centre of mass [kg m^2], centre of mass [m]
PLANAR3R_TABLE = (
    (0.615, 0.176, 0.001811, 0.0950),
    (0.615, 0.176, 0.003173, 0.0717),
    (0.307, 0.1375, 0.002103, 0.0526),
)
# Table 3-2 (links), base and reaction wheel.
FLOATING_TABLE = (
    (0.815, 0.176, 0.003173, 0.0717),
    (0.815, 0.176, 0.003173, 0.0717),
    (0.507, 0.1375, 0.002103, 0.0526),
)
FLOATING_BASE = BodySpec(
    mass=2.136, com=(0.0, -0.0870, 0.0), inertia=((0, 0, 0), (0, 0, 0), (0, 0, 0.1455))
)
FLOATING_WHEEL_INERTIA = 0.002


def planar_links(table) -> tuple[LinkSpec, ...]:
    """Revolute-z links along x from rows (mass, length, inertia, centre of mass)."""
    return tuple(
        LinkSpec(joint=JointType.REVOLUTE_Z, body=rod(m, c, i), offset=(length, 0.0, 0.0))
        for (m, length, i, c) in table
    )


def planar3r_spec() -> ChainSpec:
    return ChainSpec(links=planar_links(PLANAR3R_TABLE), name="planar3r")


def planar3r_floating_spec() -> ChainSpec:
    return ChainSpec(
        links=planar_links(FLOATING_TABLE),
        base=BaseKind.PLANAR_FLOATING,
        base_body=FLOATING_BASE,
        reaction_wheel_inertia=FLOATING_WHEEL_INERTIA,
        name="planar3r_floating",
    )


@dataclass(frozen=True)
class ExampleArm:
    """An arm shipped by example-robot-data: URDF path inside its share folder, end-effector
    frame, and joints locked at zero (grippers)."""

    urdf: str
    ee_frame: str
    locked: tuple[str, ...] = ()


EXAMPLE_ARMS = {
    "panda": ExampleArm(
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        ("panda_finger_joint1", "panda_finger_joint2"),
    ),
    "ur5": ExampleArm("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": ExampleArm("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "z1": ExampleArm("z1_description/urdf/z1.urdf", "link06"),
    "xarm7": ExampleArm("xarm_description/urdf/xarm7.urdf", "link_eef"),
}

#: The shipped spacecraft with an arm: the Panda on a 200 kg base. The base is a uniform box
#: 1.0 m x 1.0 m x 1.2 m (z) of 200 kg, a small servicing spacecraft's size class (illustrative,
#: not a given mission's): I = m (b^2 + c^2) / 12 about each axis [kg m^2]; the arm's root at the
#: centre of the +z face. Three orthogonal reaction wheels of 0.1 kg m^2 rotor inertia, 600
#: rad/s (5,730 rpm) and 5 N m: sized to hold the attitude against the arm's reaction in a 2-3 s
#: motion (larger than a small satellite's wheels; illustrative).
SPACECRAFT_BASE_MASS = 200.0  # [kg]
SPACECRAFT_BASE_SIZE = (1.0, 1.0, 1.2)  # [m]
SPACECRAFT_MOUNT = (0.0, 0.0, 0.6)  # [m] the arm's root in the base frame
SPACECRAFT_WHEEL = (0.1, 600.0, 5.0)  # rotor inertia [kg m^2], speed [rad/s], torque [N m]


def box_inertia(mass: float, size: tuple[float, float, float]) -> tuple[tuple[float, ...], ...]:
    """Inertia [kg m^2] of a uniform box of ``mass`` [kg] and edge lengths ``size`` [m] about its
    centre, box axes."""
    a, b, c = size
    d = (b * b + c * c, a * a + c * c, a * a + b * b)
    return tuple(tuple(mass * d[i] / 12.0 if i == j else 0.0 for j in range(3)) for i in range(3))


def spacecraft_base():
    """The shipped spacecraft's base (see :data:`SPACECRAFT_BASE_MASS`)."""
    from ikopt.model.spacecraft import FloatingBase

    return FloatingBase(mass=SPACECRAFT_BASE_MASS,
                        inertia=box_inertia(SPACECRAFT_BASE_MASS, SPACECRAFT_BASE_SIZE),
                        mount_translation=SPACECRAFT_MOUNT)  # fmt: skip


def spacecraft_wheels():
    """The shipped spacecraft's three orthogonal reaction wheels."""
    from ikopt.model.spacecraft import ReactionWheel

    inertia, speed, torque = SPACECRAFT_WHEEL
    axes = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    return tuple(ReactionWheel(a, inertia, speed, torque, f"wheel_{n}")
                 for a, n in zip(axes, "xyz"))  # fmt: skip


def load_spacecraft(name: str) -> Robot:
    """``panda_spacecraft`` (the Panda on the shipped base, no wheels) or
    ``panda_spacecraft_wheels`` (with the three reaction wheels)."""
    from ikopt.model.spacecraft import build_spacecraft

    wheels = spacecraft_wheels() if name.endswith("_wheels") else ()
    return build_spacecraft(load_builtin("panda"), spacecraft_base(), wheels, name=name)


SPACECRAFT = ("panda_spacecraft", "panda_spacecraft_wheels")
BUILTIN = ("planar3r", "planar3r_floating", *SPACECRAFT)


def example_robot_data_path(relative: str) -> Path:
    """Absolute path of a file in example-robot-data's ``robots`` folder."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelError(
            "example-robot-data is not installed (pip install example-robot-data)"
        ) from exc
    for prefix in (
        "cmeel.prefix/share/example-robot-data/robots",
        "share/example-robot-data/robots",
    ):
        path = Path(str(dist.locate_file(f"{prefix}/{relative}")))
        if path.exists():
            return path
    raise ModelError(f"example-robot-data has no file {relative}")


def load_builtin(name: str) -> Robot:
    """A built-in (``planar3r``, ``planar3r_floating``, the spacecraft ``panda_spacecraft``,
    ``panda_spacecraft_wheels``) or example-robot-data arm by name."""
    from ikopt.model.urdf import load_urdf

    if name == "planar3r":
        return build_chain(planar3r_spec(), source="built-in planar3r (Table 3-1)")
    if name == "planar3r_floating":
        return build_chain(
            planar3r_floating_spec(), source="built-in planar3r_floating (Table 3-2)"
        )
    if name in SPACECRAFT:
        return load_spacecraft(name)
    if name in EXAMPLE_ARMS:
        arm = EXAMPLE_ARMS[name]
        path = example_robot_data_path(arm.urdf)
        return load_urdf(path, arm.ee_frame, TaskSpace.XYZ, locked=arm.locked, name=name)
    known = ", ".join((*BUILTIN, *EXAMPLE_ARMS))
    raise ModelError(f"unknown robot {name!r} (known: {known})")
