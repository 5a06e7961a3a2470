"""Exact symbolic kinematics and dynamics as named CasADi ``Function``s over a ``pinocchio.Model``.

Pinocchio's own CasADi bindings (``pinocchio.casadi``) are used when they import; the PyPI wheels do
not ship them, and then ikopt's own recursive Newton-Euler algorithm, written here on CasADi SX in
Pinocchio's conventions, is used over the same model. ``IKOPT_SYMBOLIC_BACKEND=ikopt`` forces the
latter. Either way every function is built once per robot from SX expressions, so derivatives are
exact and evaluation is compiled-graph fast.

Robot functions (:class:`SymbolicFunctions`, inputs and outputs are named):

==================== ================= =========================================================
name                 inputs            output
==================== ================= =========================================================
``mass_matrix``      q                 M [kg m^2] joint-space inertia (nv x nv)
``nonlinear``        q, qd             n [N m] Coriolis, centrifugal and gravity torques (nv)
``gravity``          q                 g [N m] gravity torques (nv)
``inverse_dynamics`` q, qd, qdd        tau [N m] rigid-body torques, no friction (nv)
``kinetic_energy``   q, qd             E [J] from the links' spatial velocities
==================== ================= =========================================================

Frame functions (:class:`FrameFunctions`, one set per frame, built on demand), all in the
world-aligned frame at the frame's origin (Pinocchio's ``LOCAL_WORLD_ALIGNED``):

==================== ================= =========================================================
``placement``        q                 p [m] world position (3), R world orientation (3 x 3)
``velocity``         q, qd             v (6): [linear [m/s]; angular [rad/s]] velocity
``jacobian``         q                 J (6 x nv): [linear [m/rad]; angular [rad/rad]] velocity
``drift``            q, qd             a (6): classical acceleration at qdd = 0, [m/s^2; rad/s^2]
==================== ================= =========================================================

Tasks (:mod:`ikopt.task`) select and combine these; nothing here knows a task space.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from ikopt.errors import ModelError
from ikopt.model import spatial

log = logging.getLogger(__name__)

_AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]), "Z": np.array([0.0, 0, 1])}


def _joint_motion(joint, qj):
    """Placement ``(R, p)`` of a joint's child frame and its motion subspace ``S`` (6 x nv)."""
    kind = joint.shortname()
    zero3 = ca.DM.zeros(3, 1)
    if kind.startswith("JointModelRUB"):
        axis = _AXES[kind[-1]]
        R = spatial.rotation_about(axis, qj[0], qj[1])
        return (R, zero3), ca.DM(np.concatenate([np.zeros(3), axis]).reshape(6, 1))
    if kind in ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"):
        axis = _AXES[kind[-1]] if kind != "JointModelRevoluteUnaligned" else joint.extract().axis
        R = spatial.rotation_about(axis, ca.cos(qj[0]), ca.sin(qj[0]))
        return (R, zero3), ca.DM(np.concatenate([np.zeros(3), axis]).reshape(6, 1))
    if kind in ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"):
        axis = _AXES[kind[-1]] if kind != "JointModelPrismaticUnaligned" else joint.extract().axis
        return (ca.DM.eye(3), ca.DM(axis) * qj[0]), ca.DM(
            np.concatenate([axis, np.zeros(3)]).reshape(6, 1)
        )
    if kind == "JointModelPlanar":
        R = spatial.rotation_about(_AXES["Z"], qj[2], qj[3])
        S = np.zeros((6, 3))
        S[0, 0] = S[1, 1] = S[5, 2] = 1.0
        return (R, ca.vertcat(qj[0], qj[1], 0)), ca.DM(S)
    if kind == "JointModelFreeFlyer":
        R = spatial.quaternion_rotation(qj[3], qj[4], qj[5], qj[6])
        return (R, qj[:3]), ca.DM.eye(6)
    raise ModelError(
        f"joint type {kind} is not supported by ikopt's symbolic backend "
        "(revolute, continuous, prismatic, planar and free-flyer joints are)"
    )


def _placement(se3: pin.SE3):
    return (ca.DM(se3.rotation), ca.DM(se3.translation.reshape(3, 1)))


@dataclass(frozen=True)
class _Kinematics:
    oMi: list
    v: list
    a: list
    liMi: list


class IkoptBackend:
    """ikopt's recursive algorithms on SX over a ``pinocchio.Model``."""

    name = "ikopt"

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self.placements = [_placement(model.jointPlacements[i]) for i in range(model.njoints)]
        self.inertias = [ca.DM(model.inertias[i].matrix()) for i in range(model.njoints)]

    def _forward(self, q, v, a, gravity) -> _Kinematics:
        model = self.model
        ident = (ca.DM.eye(3), ca.DM.zeros(3, 1))
        oMi, vs, accs, liMis = [ident], [ca.SX.zeros(6, 1)], [None], [ident]
        a0 = ca.vertcat(-ca.DM(np.asarray(model.gravity.linear)), ca.DM.zeros(3, 1))
        accs[0] = a0 if gravity else ca.SX.zeros(6, 1)
        for i in range(1, model.njoints):
            joint = model.joints[i]
            iq, nq_j, iv, nv_j = joint.idx_q, joint.nq, joint.idx_v, joint.nv
            M_J, S = _joint_motion(joint, q[iq : iq + nq_j])
            liMi = spatial.compose(self.placements[i], M_J)
            parent = model.parents[i]
            vJ = S @ v[iv : iv + nv_j]
            vi = spatial.act_inv_motion(liMi, vs[parent]) + vJ
            ai = spatial.act_inv_motion(liMi, accs[parent]) + spatial.cross_motion(vi, vJ)
            if a is not None:
                ai = ai + S @ a[iv : iv + nv_j]
            oMi.append(spatial.compose(oMi[parent], liMi))
            vs.append(vi)
            accs.append(ai)
            liMis.append(liMi)
        return _Kinematics(oMi=oMi, v=vs, a=accs, liMi=liMis)

    def rnea(self, q, v, a, gravity: bool = True):
        """Joint torques of the rigid-body dynamics (Pinocchio's ``rnea``)."""
        model = self.model
        kin = self._forward(q, v, a, gravity)
        f = [None] * model.njoints
        for i in range(1, model.njoints):
            Iv = self.inertias[i] @ kin.v[i]
            f[i] = self.inertias[i] @ kin.a[i] + spatial.cross_force(kin.v[i], Iv)
        tau = [None] * model.nv
        for i in range(model.njoints - 1, 0, -1):
            joint = model.joints[i]
            _, S = _joint_motion(joint, q[joint.idx_q : joint.idx_q + joint.nq])
            t = S.T @ f[i]
            for k in range(joint.nv):
                tau[joint.idx_v + k] = t[k]
            parent = model.parents[i]
            if parent > 0:
                f[parent] = f[parent] + spatial.act_force(kin.liMi[i], f[i])
        return ca.vertcat(*tau)

    def kinetic_energy(self, q, v):
        """Sum over bodies of one half v_i^T I_i v_i [J]."""
        kin = self._forward(q, v, None, gravity=False)
        return sum(0.5 * kin.v[i].T @ self.inertias[i] @ kin.v[i] for i in range(1, len(kin.v)))

    def frame_kinematics(self, q, v, frame_id: int):
        """World position, rotation, and the world-aligned velocity (linear [m/s]; angular
        [rad/s]) and classical drift acceleration (6) of a frame, at zero joint acceleration."""
        frame = self.model.frames[frame_id]
        kin = self._forward(q, v, None, gravity=False)
        j = frame.parentJoint
        R, p = kin.oMi[j]
        r = ca.DM(frame.placement.translation.reshape(3, 1))
        vl, w = kin.v[j][:3], kin.v[j][3:]
        al, dw = kin.a[j][:3], kin.a[j][3:]
        u = vl + spatial.cross(w, r)
        acc = al + spatial.cross(dw, r) + spatial.cross(w, u)
        # d/dt (R w_j) = R (w_j x w_j) + R dw_j = R dw_j: the world angular acceleration
        vel = ca.vertcat(R @ u, R @ w)
        return R @ r + p, R @ ca.DM(frame.placement.rotation), vel, ca.vertcat(R @ acc, R @ dw)


class PinocchioCasadiBackend:
    """Pinocchio's own CasADi bindings, when the installed build has them."""

    name = "pinocchio.casadi"

    def __init__(self, model: pin.Model) -> None:
        import pinocchio.casadi as cpin

        self.cpin = cpin
        self.model = model
        self.cmodel = cpin.Model(model)
        self.cdata = self.cmodel.createData()

    def rnea(self, q, v, a, gravity: bool = True):
        cmodel = self.cmodel
        if not gravity:
            cmodel = self.cpin.Model(self.model)
            cmodel.gravity.linear = np.zeros(3)
        return self.cpin.rnea(cmodel, cmodel.createData(), q, v, a)

    def kinetic_energy(self, q, v):
        return self.cpin.computeKineticEnergy(self.cmodel, self.cdata, q, v)

    def frame_kinematics(self, q, v, frame_id: int):
        cpin, cm, cd = self.cpin, self.cmodel, self.cdata
        cpin.forwardKinematics(cm, cd, q, v, ca.SX.zeros(self.model.nv))
        cpin.updateFramePlacements(cm, cd)
        oMf = cd.oMf[frame_id]
        lwa = cpin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        vel = cpin.getFrameVelocity(cm, cd, frame_id, lwa).vector
        acc = cpin.getFrameClassicalAcceleration(cm, cd, frame_id, lwa).vector
        return oMf.translation, oMf.rotation, vel, acc


def active_backend_name() -> str:
    """Name of the symbolic backend :func:`build_functions` will use."""
    forced = os.environ.get("IKOPT_SYMBOLIC_BACKEND", "").strip()
    if forced == "ikopt":
        return "ikopt"
    try:
        import pinocchio.casadi  # noqa: F401

        return "pinocchio.casadi"
    except ImportError:
        return "ikopt"


def make_backend(model: pin.Model, name: str | None = None):
    """The symbolic backend ``name`` (default: the active one, :func:`active_backend_name`)
    over ``model``."""
    if (name or active_backend_name()) == "pinocchio.casadi":
        return PinocchioCasadiBackend(model)
    return IkoptBackend(model)


class SymbolicFunctions:
    """The named CasADi dynamics functions of one robot; see the module docstring. Each is
    built on first use (a cost or a method needs one or two of them: building all five took
    0.10 s of IBGKP's 0.35 s on planar3r, where the kinetic-energy cost needs one)."""

    #: The functions it builds on first use (each an attribute of the same name).
    NAMES = ("mass_matrix", "nonlinear", "gravity", "inverse_dynamics", "kinetic_energy")

    def __init__(self, model: pin.Model) -> None:
        self._model = model
        self._built: dict[str, ca.Function] = {}
        self.backend = active_backend_name()

    def __getattr__(self, name: str) -> ca.Function:
        if name not in SymbolicFunctions.NAMES:
            raise AttributeError(name)
        built = self.__dict__.setdefault("_built", {})
        if name not in built:
            built[name] = _build_function(make_backend(self._model, self.backend), name)
        return built[name]

    def __getstate__(self) -> dict:
        return {"_model": self._model, "_built": dict(self._built), "backend": self.backend}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)


@dataclass(frozen=True)
class FrameFunctions:
    """The named CasADi kinematics functions of one frame; see the module docstring."""

    frame: str
    placement: ca.Function
    velocity: ca.Function
    jacobian: ca.Function
    drift: ca.Function


_OPTS = {"cse": True}


def build_functions(model: pin.Model) -> SymbolicFunctions:
    """The symbolic dynamics functions of ``model`` (each built on first use)."""
    return SymbolicFunctions(model)


def _build_function(backend, name: str) -> ca.Function:
    """One of :class:`SymbolicFunctions`'s functions, from ``backend``."""
    model = backend.model
    q = ca.SX.sym("q", model.nq)
    qd = ca.SX.sym("qd", model.nv)
    qdd = ca.SX.sym("qdd", model.nv)
    zero = ca.SX.zeros(model.nv)
    if name == "mass_matrix":
        M = ca.jacobian(backend.rnea(q, zero, qdd, False), qdd)
        return ca.Function("mass_matrix", [q], [0.5 * (M + M.T)], ["q"], ["M"], _OPTS)
    if name == "nonlinear":
        n = backend.rnea(q, qd, zero, True)
        return ca.Function("nonlinear", [q, qd], [n], ["q", "qd"], ["n"], _OPTS)
    if name == "gravity":
        g = backend.rnea(q, zero, zero, True)
        return ca.Function("gravity", [q], [g], ["q"], ["g"], _OPTS)
    if name == "inverse_dynamics":
        tau = backend.rnea(q, qd, qdd, True)
        return ca.Function(
            "inverse_dynamics", [q, qd, qdd], [tau], ["q", "qd", "qdd"], ["tau"], _OPTS
        )
    E = backend.kinetic_energy(q, qd)
    return ca.Function("kinetic_energy", [q, qd], [E], ["q", "qd"], ["E"], _OPTS)


def build_frame_functions(model: pin.Model, frame_id: int) -> FrameFunctions:
    """Build the symbolic kinematics functions of frame ``frame_id`` of ``model``."""
    backend = make_backend(model)
    q = ca.SX.sym("q", model.nq)
    qd = ca.SX.sym("qd", model.nv)
    pos, rot, vel, acc = backend.frame_kinematics(q, qd, frame_id)
    J = ca.jacobian(vel, qd)
    # the drift is linear-quadratic in qd; built independently of J as a check of both
    name = model.frames[frame_id].name
    return FrameFunctions(
        frame=name,
        placement=ca.Function("frame_placement", [q], [pos, rot], ["q"], ["p", "R"], _OPTS),
        velocity=ca.Function("frame_velocity", [q, qd], [vel], ["q", "qd"], ["v"], _OPTS),
        jacobian=ca.Function("frame_jacobian", [q], [J], ["q"], ["J"], _OPTS),
        drift=ca.Function("frame_drift", [q, qd], [acc], ["q", "qd"], ["a"], _OPTS),
    )
