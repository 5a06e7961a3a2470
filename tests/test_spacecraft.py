"""A spacecraft with an arm (ikopt.model.spacecraft) and its free-floating kinematics on SO(3)
(ikopt.model.floating): checked against Pinocchio's own free-flyer forward dynamics (ABA
integrated with no force on the base), its centroidal momentum, and finite differences on the
configuration manifold (pin.integrate)."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pinocchio as pin
import pytest

from ikopt.errors import ModelError
from ikopt.model import load_builtin
from ikopt.model.builtin import spacecraft_base, spacecraft_wheels
from ikopt.model.floating import (
    build_floating_functions,
    constrained_jacobian,
    floating_split,
    floating_terms,
    full_velocity,
)
from ikopt.model.spacecraft import FloatingBase, ReactionWheel, build_spacecraft
from ikopt.task import Line, PositionTask, SmoothProfile

Q_ARM = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])  # [rad] a Panda posture


@functools.cache
def craft(wheels: bool = True, momentum: tuple = (0.0,) * 6):
    """The shipped Panda spacecraft, with or without its wheels, with the base's centre of mass
    off its origin (generality) and a given system momentum."""
    base = dataclasses.replace(spacecraft_base(), com=(0.03, -0.02, 0.01), momentum=momentum)
    return build_spacecraft(load_builtin("panda"), base, spacecraft_wheels() if wheels else ())


def world_momentum(rob, q, v) -> np.ndarray:
    """Pinocchio's system momentum (6) about the inertial origin: centroidal momentum shifted
    from the centre of mass."""
    data = rob.model.createData()
    pin.computeCentroidalMomentum(rob.model, data, q, v)
    h, c = data.hg, data.com[0]
    return np.concatenate([h.linear, h.angular + np.cross(c, h.linear)])


def start(rob, seed: int):
    rng = np.random.default_rng(seed)
    quat = rng.standard_normal(4)
    q = np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat),
                        Q_ARM + rng.uniform(-0.3, 0.3, 7), np.zeros(len(rob.wheels))])  # fmt: skip
    u = rng.uniform(-0.5, 0.5, rob.n_actuated)
    return q, u


def task():
    return PositionTask(Line(np.zeros(3), np.array([1.0, 0, 0]), SmoothProfile(0.1, 1.0)))


def ee_position(rob, q):
    return rob.frame_placement(q).translation


def test_spacecraft_model_sizes_mass_and_zero_gravity():
    """nq = 7 + 7 + 3, nv = 6 + 7 + 3, six unactuated base coordinates, zero gravity, and the
    system mass is the base's plus the arm's (its root link, fixed to the world in the arm's
    model, rides on the base) to 1e-12 kg."""
    rob = craft()
    arm = load_builtin("panda")
    assert (rob.nq, rob.nv, rob.n_actuated) == (17, 16, 10)
    assert not rob.actuated[:6].any() and rob.actuated[6:].all()
    assert np.all(rob.model.gravity.vector == 0)
    total = pin.computeTotalMass(rob.model)
    assert abs(total - (200.0 + pin.computeTotalMass(arm.model) + arm.model.inertias[0].mass)) < 1e-12
    s = floating_split(rob)
    assert s.arm.tolist() == list(range(7)) and s.momentum_only.tolist() == [7, 8, 9]
    assert s.attitude_rows.tolist() == [0, 1, 2]


def test_arm_mount_places_the_arm_on_the_base():
    """At the base's identity pose the end effector is the fixed arm's, shifted by the mount, to
    1e-12 m; the base's pose moves it rigidly."""
    rob, arm = craft(), load_builtin("panda")
    q = np.concatenate([np.zeros(3), [0, 0, 0, 1], Q_ARM, np.zeros(3)])
    p_arm = arm.frame_placement(Q_ARM).translation
    assert np.max(np.abs(ee_position(rob, q) - (p_arm + np.array([0, 0, 0.6])))) < 1e-12
    M = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 1.0), np.array([1.0, 2.0, 3.0]))
    q[:7] = pin.SE3ToXYZQUAT(M)
    assert np.max(np.abs(ee_position(rob, q) - M.act(p_arm + np.array([0, 0, 0.6])))) < 1e-12


def simulate(rob, q, u, steps: int, dt: float):
    """Pinocchio's free-flyer forward dynamics (ABA) from (q, v) with v's base part the
    momentum-conserving one of ikopt, arm and wheel torques a smooth function of time, zero
    force on the base; RK4 on the configuration manifold. Returns lists of q, v."""
    model, data = rob.model, rob.model.createData()
    v = full_velocity(rob, q, u)
    freq = np.linspace(1.0, 3.0, rob.n_actuated)

    def accel(t, q, v):
        tau = np.zeros(rob.nv)
        tau[rob.actuated] = 2.0 * np.sin(freq * t)
        return pin.aba(model, data, q, v, tau)

    Q, V = [q], [v]
    for k in range(steps):
        t = k * dt
        a1 = accel(t, q, v)
        q2, v2 = pin.integrate(model, q, 0.5 * dt * v), v + 0.5 * dt * a1
        a2 = accel(t + dt / 2, q2, v2)
        q3, v3 = pin.integrate(model, q, 0.5 * dt * v2), v + 0.5 * dt * a2
        a3 = accel(t + dt / 2, q3, v3)
        q4, v4 = pin.integrate(model, q, dt * v3), v + dt * a3
        a4 = accel(t + dt, q4, v4)
        q = pin.integrate(model, q, dt / 6 * (v + 2 * v2 + 2 * v3 + v4))
        v = v + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        Q.append(q), V.append(v)
    return Q, V


@pytest.mark.parametrize("wheels", [False, True])
@pytest.mark.parametrize("momentum", [(0.0,) * 6, (0.4, -0.2, 0.1, 0.3, 0.5, -0.8)])
def test_free_flyer_dynamics_conserve_momentum_and_follow_the_generalised_jacobian(wheels,
                                                                                    momentum):
    """Along Pinocchio's own free-flyer motion (no force on the base, 0.2 s, RK4 at 1 ms) the
    momentum stays h_0 to 1e-9 relative, the simulated base velocity is ikopt's G qd_m + b and
    the end-effector velocity is J* qd_m + J_b b to 1e-9 relative (b: the momentum's part)."""
    rob = craft(wheels, momentum)
    q, u = start(rob, 1)
    Q, V = simulate(rob, q, u, 200, 1e-3)
    h0 = np.asarray(momentum)
    s = floating_split(rob)
    scale = max(np.linalg.norm(h0), np.linalg.norm(world_momentum(rob, q, V[0] * rob.actuated)))
    for q, v in zip(Q[::20], V[::20]):
        assert np.linalg.norm(world_momentum(rob, q, v) - h0) <= 1e-9 * scale
        ft = floating_terms(rob, q, task())
        vb = ft.G @ v[s.actuated] + ft.b
        assert np.linalg.norm(vb - v[s.base]) <= 1e-9 * np.linalg.norm(v[s.base])
        pin.forwardKinematics(rob.model, rob.data, q, v)
        xd = pin.getFrameVelocity(rob.model, rob.data, rob.ee_id,
                                  pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear  # fmt: skip
        pred = ft.Jstar @ v[s.actuated] + ft.xb
        assert np.linalg.norm(pred - xd) <= 1e-9 * np.linalg.norm(xd)
        w = rob.data.oMi[s.base_joint].rotation @ v[3:6]
        assert np.linalg.norm(ft.W @ v[s.actuated] + ft.wb - w) <= 1e-9 * np.linalg.norm(w)


@pytest.mark.parametrize("wheels", [False, True])
def test_generalised_jacobian_and_attitude_rows_match_finite_differences(wheels):
    """J* u and W u equal the central differences of the end-effector position and of the base
    rotation (log of R(-h)^T R(+h), inertial axes) along the zero-momentum motion on the
    manifold, to 1e-7."""
    rob = craft(wheels)
    model = rob.model
    for seed in range(3):
        q, u = start(rob, seed)
        h = 1e-5

        def flow(q, step, u=u):  # RK4 of the zero-momentum motion with u held
            k1 = full_velocity(rob, q, u)
            k2 = full_velocity(rob, pin.integrate(model, q, 0.5 * step * k1), u)
            k3 = full_velocity(rob, pin.integrate(model, q, 0.5 * step * k2), u)
            k4 = full_velocity(rob, pin.integrate(model, q, step * k3), u)
            return pin.integrate(model, q, step / 6 * (k1 + 2 * k2 + 2 * k3 + k4))

        qp, qm = flow(q, h), flow(q, -h)
        ft = floating_terms(rob, q, task())
        fd = (ee_position(rob, qp) - ee_position(rob, qm)) / (2 * h)
        assert np.max(np.abs(ft.Jstar @ u - fd)) < 1e-7
        Rp, Rm = rob.base_pose(qp).rotation, rob.base_pose(qm).rotation
        w_fd = pin.log3(Rp @ Rm.T) / (2 * h)
        assert np.max(np.abs(ft.W @ u - w_fd)) < 1e-7
        A = constrained_jacobian(rob, task(), q, wheel=wheels)
        assert A.shape == (6, rob.n_actuated if wheels else 7)


@pytest.mark.parametrize("wheels", [False, True])
def test_symbolic_floating_functions_match_the_numeric_ones(wheels):
    """The CasADi geometry (J*, W, G, H*) equals Pinocchio's numerics to 1e-9, and its drift
    d/dt([J*; W] u) the central difference of [J*; W] u along the zero-momentum motion to 1e-5."""
    rob = craft(wheels)
    fns = build_floating_functions(rob, task())
    for seed in range(2):
        q, u = start(rob, seed)
        _, Jstar, W, G, H, _ = (np.array(a) for a in fns.geometry(q))
        ft = floating_terms(rob, q, task())
        for a, b in ((Jstar, ft.Jstar), (W, ft.W), (G, ft.G), (H, ft.H)):
            assert np.max(np.abs(a - b)) < 1e-9 * max(1.0, np.max(np.abs(b)))
        _, drift = (np.array(a).ravel() for a in fns.dynamics(q, u))
        h = 1e-6
        v = full_velocity(rob, q, u)

        def Au(qq, u=u):
            f = floating_terms(rob, qq, task())
            return np.concatenate([f.Jstar @ u, f.W @ u])

        fd = (Au(pin.integrate(rob.model, q, h * v)) - Au(pin.integrate(rob.model, q, -h * v)))
        assert np.max(np.abs(drift - fd / (2 * h))) < 1e-5


def test_generalised_inertia_is_the_system_kinetic_energy():
    """1/2 u^T H* u equals Pinocchio's kinetic energy at the zero-momentum velocity to 1e-10 J."""
    rob = craft()
    q, u = start(rob, 3)
    E = pin.computeKineticEnergy(rob.model, rob.model.createData(), q, full_velocity(rob, q, u))
    assert abs(0.5 * u @ floating_terms(rob, q, task()).H @ u - E) < 1e-10


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"mass": 0.0}, "base mass = 0.0 kg"),
        ({"inertia": ((1, 0, 0), (0, 1, 0), (0, 0, 0))}, "positive definite"),
        ({"mount_rotation": ((1, 0, 0), (0, 1, 0), (0, 0, 2))}, "not a rotation"),
        ({"momentum": (0.0,) * 5}, "base momentum"),
    ],
)
def test_bad_base_is_one_clear_model_error(change, words):
    """A bad base value is a ModelError naming it."""
    base = dataclasses.replace(spacecraft_base(), **change)
    with pytest.raises(ModelError, match=words):
        build_spacecraft(load_builtin("panda"), base)


def test_bad_wheel_is_one_clear_model_error():
    """A zero axis or a non-positive rotor inertia is a ModelError naming the wheel."""
    arm = load_builtin("panda")
    with pytest.raises(ModelError, match="axis"):
        build_spacecraft(arm, spacecraft_base(), (ReactionWheel((0, 0, 0), 0.1),))
    with pytest.raises(ModelError, match=r"inertia = -0\.1"):
        build_spacecraft(arm, spacecraft_base(), (ReactionWheel((0, 0, 1), -0.1),))


def test_a_floating_arm_cannot_be_mounted():
    with pytest.raises(ModelError, match="already has a floating base"):
        build_spacecraft(load_builtin("planar3r_floating"), FloatingBase(1.0, np.eye(3)))


def test_wheels_add_only_their_spin():
    """With the wheels locked (zero wheel rates) the spacecraft's inertia over base and arm is
    that of the wheel-less spacecraft whose base carries the rotors' axial inertia I_w a a^T
    (their transverse part is inside the given base inertia), to 1e-12 kg m^2."""
    wheels = spacecraft_wheels()
    base = spacecraft_base()
    axial = sum(w.inertia * np.outer(w.axis, w.axis) for w in wheels)
    locked = dataclasses.replace(base, inertia=tuple(map(tuple, np.array(base.inertia) + axial)))
    arm = load_builtin("panda")
    a, b = build_spacecraft(arm, base, wheels), build_spacecraft(arm, locked)
    for seed in range(3):
        q, _ = start(a, seed)
        n = b.nv
        assert np.max(np.abs(a.mass_matrix(q)[:n, :n] - b.mass_matrix(q[: b.nq]))) < 1e-12
