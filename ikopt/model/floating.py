"""Free-floating kinematics from the model's inertia (thesis §3.2.2, §5.5.2): the generalised
Jacobian (eq. 3-26), the base attitude rows, the attitude-constrained Jacobian (eq. 5-16) and the
reaction-wheel-augmented one (eq. 5-17), and the generalised inertia that weights LMKE.

The velocity vector splits into the unactuated base coordinates v_b (nb) and the actuated joints
qd_m (na; arm joints and momentum-only actuators such as a reaction wheel). With the joint-space
inertia H (Pinocchio's CRBA) partitioned accordingly, the base rows of H v are the system's
momentum about the base coordinates; zero momentum gives

    H_b v_b + H_bm qd_m = 0   =>   v_b = G qd_m,   G = -H_b^-1 H_bm            (eq. 3-25)
    J* = J_m + J_b G                                                           (eq. 3-26)
    W  = Jw_b G          (base angular velocity [rad/s] per joint velocity, world axes)
    H* = H_mm + H_bm^T G (generalised inertia: kinetic energy 1/2 qd_m^T H* qd_m) [kg m^2]
    tau_m = H* qdd_m + n*,  n* = n_m + G^T n_b   (joint torques with no force on the base) [N m]

where J = [J_b J_m] is the end-effector task Jacobian and Jw_b the base body's angular Jacobian.
The attitude-constrained Jacobian stacks J* on the attitude rows W that can be nonzero (one row,
the yaw rate, for a planar base) over the arm joints (eq. 5-16); adding the reaction wheel's
columns gives eq. 5-17. Nothing here is derived for one arm: every term comes from the
Pinocchio model, numerically (:func:`floating_terms`) or symbolically
(:func:`build_floating_functions`, the same formulas on CasADi SX for batched stepping).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from ikopt.errors import ModelError
from ikopt.model.robot import Robot
from ikopt.model.spatial import quaternion_rotation
from ikopt.model.symbolic import make_backend


@dataclass(frozen=True)
class FloatingSplit:
    """Index sets into the velocity vector (nv): ``base`` (unactuated), ``actuated`` (all
    motors, in order), and within ``actuated`` the positions of the ``arm`` joints (those that
    carry the end effector) and of the ``momentum_only`` actuators (reaction wheels: actuated
    joints off the end-effector chain). ``base_joint``/``base_frame``: the base body's joint and
    a frame on it; ``attitude_rows``: which world axes of the base angular velocity can be
    nonzero (z alone for a planar base)."""

    base: np.ndarray
    actuated: np.ndarray
    arm: np.ndarray
    momentum_only: np.ndarray
    base_joint: int
    base_frame: int
    attitude_rows: np.ndarray


def _split_cached(robot: Robot) -> FloatingSplit:
    model = robot.model
    act = np.asarray(robot.actuated, dtype=bool)
    base = np.flatnonzero(~act)
    actuated = np.flatnonzero(act)
    if base.size == 0:
        raise ModelError(
            f"robot {robot.name} has a fixed base (every joint actuated): the free-floating "
            "Jacobians need unactuated base coordinates"
        )
    ee_joint = model.frames[robot.ee_id].parentJoint
    chain = list(model.supports[ee_joint])
    chain_v = set()
    for j in chain[1:]:
        jm = model.joints[j]
        chain_v.update(range(jm.idx_v, jm.idx_v + jm.nv))
    if not set(base.tolist()) <= chain_v:
        raise ModelError(f"robot {robot.name}: unactuated coordinates off the end-effector chain")
    # the base body: the last joint on the end-effector chain that moves only base coordinates
    base_joint = max(
        j
        for j in chain[1:]
        if set(range(model.joints[j].idx_v, model.joints[j].idx_v + model.joints[j].nv))
        <= set(base.tolist())
    )
    frames = [i for i, f in enumerate(model.frames) if f.parentJoint == base_joint]
    arm = np.array([i for i, v in enumerate(actuated) if v in chain_v], dtype=int)
    wheel = np.array([i for i, v in enumerate(actuated) if v not in chain_v], dtype=int)
    # attitude rows: world axes of the base angular velocity that some base motion can excite
    data = model.createData()
    rng = np.random.default_rng(0)
    reach = np.zeros(3)
    for _ in range(3):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        Jb = pin.computeFrameJacobian(
            model, data, q, frames[0], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        reach += np.abs(Jb[3:, base] @ rng.standard_normal(base.size))
    rows = np.flatnonzero(reach > 1e-12)
    return FloatingSplit(base, actuated, arm, wheel, base_joint, frames[0], rows)


def floating_split(robot: Robot) -> FloatingSplit:
    """The base / actuated / arm / reaction-wheel split of ``robot`` (ModelError if fixed)."""
    return _split_cached(robot)


def conserved_momentum(robot: Robot) -> np.ndarray:
    """The system momentum h_0 (6) every motion of ``robot`` conserves: linear [N s] and angular
    about the inertial origin [N m s], inertial axes (zero unless a spacecraft states one)."""
    h0 = getattr(robot, "momentum", None)
    return np.zeros(6) if h0 is None else np.asarray(h0, dtype=float)


def momentum_base_velocity(robot: Robot, q: np.ndarray) -> np.ndarray:
    """b (nb) [m/s, rad/s]: the base velocity at zero joint velocity that carries the conserved
    momentum h_0, H_b b = h_0 expressed at the base (eq. 3-25 with h_0 on the right); zero for
    zero momentum. A nonzero h_0 needs a free-flyer base (its rows are the spatial momentum at
    the base frame)."""
    s = floating_split(robot)
    h0 = conserved_momentum(robot)
    if not np.any(h0):
        return np.zeros(s.base.size)
    if robot.model.joints[s.base_joint].shortname() != "JointModelFreeFlyer":
        raise ModelError(f"robot {robot.name}: a nonzero momentum needs a free-flyer base")
    pin.forwardKinematics(robot.model, robot.data, q)
    oMb = robot.data.oMi[s.base_joint]
    h_base = oMb.actInv(pin.Force(h0[:3], h0[3:])).vector
    H = robot.mass_matrix(q)
    return np.linalg.solve(H[np.ix_(s.base, s.base)], h_base)


@dataclass(frozen=True)
class FloatingTerms:
    """At one configuration: Jstar (m, na) [m/rad], G (nb, na) base velocity per joint velocity,
    W (r, na) [rad/rad] base attitude rows, H (na, na) [kg m^2] generalised inertia; b (nb)
    [m/s, rad/s] the base velocity the conserved momentum carries (v_b = G qd_m + b), with its
    task velocity xb (m) [m/s] = J_b b and attitude rate wb (r) [rad/s] = Jw_b b."""

    Jstar: np.ndarray | None
    G: np.ndarray
    W: np.ndarray
    H: np.ndarray
    b: np.ndarray | None = None
    xb: np.ndarray | None = None
    wb: np.ndarray | None = None


def floating_terms(robot: Robot, q: np.ndarray, task=None) -> FloatingTerms:
    """J*, G, W and H* at ``q`` from Pinocchio numerics (crba and frame Jacobians); J* is the
    generalised Jacobian of ``task`` (an :class:`~ikopt.task.Task`; None without one)."""
    s = floating_split(robot)
    H = robot.mass_matrix(q)
    Hb = H[np.ix_(s.base, s.base)]
    Hbm = H[np.ix_(s.base, s.actuated)]
    G = -np.linalg.solve(Hb, Hbm)
    Jstar = None
    if task is not None:
        J = task.jacobian(robot, q)
        Jstar = J[:, s.actuated] + J[:, s.base] @ G
    Jw = pin.computeFrameJacobian(
        robot.model, robot.data, q, s.base_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )[3:]
    W = Jw[np.ix_(s.attitude_rows, s.base)] @ G
    Hstar = H[np.ix_(s.actuated, s.actuated)] + Hbm.T @ G
    b = momentum_base_velocity(robot, q)
    xb = None if task is None else J[:, s.base] @ b
    wb = Jw[np.ix_(s.attitude_rows, s.base)] @ b
    return FloatingTerms(Jstar=Jstar, G=G, W=W, H=0.5 * (Hstar + Hstar.T), b=b, xb=xb, wb=wb)


def base_velocity_map(robot: Robot, q: np.ndarray) -> np.ndarray:
    """G (nb, na): the base velocity of zero momentum per actuated joint velocity."""
    s = floating_split(robot)
    H = robot.mass_matrix(q)
    return -np.linalg.solve(H[np.ix_(s.base, s.base)], H[np.ix_(s.base, s.actuated)])


def attitude_deviation(robot: Robot, Q: np.ndarray) -> np.ndarray:
    """The base's rotation angle [rad] from its attitude at Q[0], at every row of Q (k, nq): the
    angle of R_0^T R_k on SO(3) (exact, any size)."""
    s = floating_split(robot)
    rotations = []
    for q in np.atleast_2d(Q):
        pin.framesForwardKinematics(robot.model, robot.data, q)
        rotations.append(robot.data.oMf[s.base_frame].rotation.copy())
    return np.array([np.linalg.norm(pin.log3(rotations[0].T @ R)) for R in rotations])


def full_velocity(robot: Robot, q: np.ndarray, qd_m: np.ndarray) -> np.ndarray:
    """The velocity vector (nv) [rad/s, m/s] with the base velocity that conserves the robot's
    momentum (zero unless it states one): v_b = G qd_m + b."""
    s = floating_split(robot)
    v = np.zeros(robot.nv)
    v[s.actuated] = qd_m
    v[s.base] = base_velocity_map(robot, q) @ qd_m + momentum_base_velocity(robot, q)
    return v


def constrained_jacobian(robot: Robot, task, q: np.ndarray, wheel: bool) -> np.ndarray:
    """[J*; W] of ``task`` over the arm joints (eq. 5-16) or over all actuated joints
    (``wheel``, eq. 5-17), shape (m + r, n_arm) or (m + r, na)."""
    s = floating_split(robot)
    ft = floating_terms(robot, q, task)
    A = np.vstack([ft.Jstar, ft.W])
    return A if wheel else A[:, s.arm]


@dataclass(frozen=True)
class FloatingFunctions:
    """CasADi functions of a floating robot (m task rows, r attitude rows, na actuated joints):

    ``geometry(q)`` -> x (m) [m], Jstar (m x na), W (r x na), G (nb x na), H (na x na) [kg m^2],
    R (3 x 3) base orientation;
    ``dynamics(q, u)`` -> n (na) [N m] the reduced nonlinear torques n* at joint velocities u with
    the momentum-conserving base velocity G u + b, drift (m + r) [m/s^2, rad/s^2] =
    d/dt([J*; W] u + c) along that motion;
    ``momentum(q)`` -> b (nb) [m/s, rad/s] the base velocity the conserved momentum carries,
    c (m + r) [m/s, rad/s] its task velocity and attitude rate [J_b b; Jw_b b] (zero for zero
    momentum).
    """

    geometry: ca.Function
    dynamics: ca.Function
    split: FloatingSplit
    momentum: ca.Function | None = None


def base_momentum(robot: Robot, q):
    """h_0 at the base (nb) on CasADi SX: the conserved momentum (linear [N s], angular about
    the inertial origin [N m s]) expressed at the base joint's frame, the right-hand side of the
    base rows of H v (zero for zero momentum; a nonzero one needs a free-flyer root)."""
    s = floating_split(robot)
    h0 = conserved_momentum(robot)
    model = robot.model
    if not np.any(h0):
        return ca.SX.zeros(s.base.size)
    if model.joints[s.base_joint].shortname() != "JointModelFreeFlyer" or s.base_joint != 1:
        raise ModelError(f"robot {robot.name}: a nonzero momentum needs a free-flyer root base")
    P = model.jointPlacements[1]
    R = P.rotation @ quaternion_rotation(q[3], q[4], q[5], q[6])
    p = P.translation + P.rotation @ q[:3]
    f, n = h0[:3], h0[3:]
    return ca.vertcat(R.T @ f, R.T @ (n - ca.cross(p, ca.DM(f))))


def _vee(S):
    return ca.vertcat(S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]) / 2


_FUNCTIONS: dict = {}


def build_floating_functions(robot: Robot, task) -> FloatingFunctions:
    """The symbolic counterparts of :func:`floating_terms` (built once per robot and task
    space)."""
    key = (id(robot), task.signature())
    if key not in _FUNCTIONS:
        _FUNCTIONS[key] = (robot, _build_floating_functions(robot, task))
    return _FUNCTIONS[key][1]


def configuration_rate(model, q, v):
    """dq/dt (nq) of velocity ``v`` (nv) at ``q`` on CasADi SX: v itself when nq == nv; with a
    free-flyer root, its position rate R v_lin [m/s] and quaternion rate 1/2 quat (x) (w, 0)
    (Pinocchio's (x, y, z, w) order and local velocity), the rest v."""
    if model.nq == model.nv:
        return v
    root = model.joints[1]
    if root.shortname() != "JointModelFreeFlyer" or model.nq != model.nv + 1:
        raise ModelError("only a free-flyer root joint may give nq != nv")
    quat = q[3:7]
    R = quaternion_rotation(quat[0], quat[1], quat[2], quat[3])
    w, qv, qw = v[3:6], quat[:3], quat[3]
    dquat = 0.5 * ca.vertcat(qw * w + ca.cross(qv, w), -ca.dot(qv, w))
    return ca.vertcat(R @ v[:3], dquat, v[6:])


def _base_angular_jacobian(robot: Robot, s: FloatingSplit, q):
    """Jw_b (3 x nb): the base angular velocity [rad/s] (inertial axes) per base velocity."""
    model = robot.model
    if model.nq != model.nv:  # a free-flyer: w = R w_local
        R = robot.frame_functions(model.frames[s.base_frame].name).placement(q)[1]
        return ca.horzcat(ca.SX.zeros(3, 3), R)
    # a base of prismatic and revolute joints: w^ = dR/dt R^T
    _, R, _, _ = make_backend(model).frame_kinematics(q, ca.SX.zeros(model.nv), s.base_frame)
    vb = ca.SX.sym("vb", s.base.size)
    qdot_b = ca.SX.zeros(model.nv)
    qdot_b[s.base.tolist()] = vb
    w = _vee(ca.reshape(ca.jtimes(ca.vec(R), q, qdot_b), 3, 3) @ R.T)
    return ca.jacobian(w, vb)


def _build_floating_functions(robot: Robot, task) -> FloatingFunctions:
    s = floating_split(robot)
    model = robot.model
    S = robot.symbolic
    q = ca.SX.sym("q", model.nq)
    u = ca.SX.sym("u", s.actuated.size)
    base, act = s.base.tolist(), s.actuated.tolist()
    H = S.mass_matrix(q)
    Hb, Hbm = H[base, base], H[base, act]
    G = -ca.solve(Hb, Hbm)
    T = task.functions(robot)
    J = T.jacobian(q)
    Jstar = J[:, act] + J[:, base] @ G
    Jw_b = _base_angular_jacobian(robot, s, q)
    R = robot.frame_functions(model.frames[s.base_frame].name).placement(q)[1]
    W = Jw_b[s.attitude_rows.tolist(), :] @ G
    Hstar = H[act, act] + Hbm.T @ G
    Hstar = 0.5 * (Hstar + Hstar.T)
    x = T.value(q)
    b = ca.solve(Hb, base_momentum(robot, q))  # zero for zero momentum
    c = ca.vertcat(J[:, base] @ b, Jw_b[s.attitude_rows.tolist(), :] @ b)
    geometry = ca.Function(
        "floating_geometry", [q], [x, Jstar, W, G, Hstar, R],
        ["q"], ["x", "Jstar", "W", "G", "H", "R"], {"cse": True},
    )  # fmt: skip
    momentum = ca.Function("floating_momentum", [q], [b, c], ["q"], ["b", "c"], {"cse": True})
    v = ca.SX.zeros(model.nv)
    v[act] = u
    v[base] = G @ u + b
    n = S.nonlinear(q, v)
    nstar = n[act] + G.T @ n[base]
    A = ca.vertcat(Jstar, W)
    # d/dt of [J*; W] u + c along the momentum-conserving motion
    drift = ca.jtimes(A @ u + c, q, configuration_rate(model, q, v))
    dynamics = ca.Function(
        "floating_dynamics", [q, u], [nstar, drift], ["q", "u"], ["n", "drift"], {"cse": True}
    )
    return FloatingFunctions(geometry=geometry, dynamics=dynamics, split=s, momentum=momentum)
