"""The :class:`Robot`: a ``pinocchio.Model`` with a default end-effector frame and task space, limits
and viscous friction, and its frame kinematics and dynamics both numerically (Pinocchio) and
symbolically (CasADi, see :mod:`ikopt.model.symbolic`). What a task prescribes, and how its error
is measured, is the task's business (:mod:`ikopt.task`); the robot only knows frames."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import pinocchio as pin

from ikopt.errors import ModelError
from ikopt.model.actuators import ActuatorSet
from ikopt.model.symbolic import (
    FrameFunctions,
    SymbolicFunctions,
    build_frame_functions,
    build_functions,
)


class TaskSpace(Enum):
    """The task space a robot's tasks default to (a task may name another): which world
    coordinates of the end-effector frame a position task prescribes."""

    XY = "xy"  # planar position (x, y) [m]
    XYZ = "xyz"  # spatial position (x, y, z) [m]

    @property
    def rows(self) -> tuple[int, ...]:
        return (0, 1) if self is TaskSpace.XY else (0, 1, 2)


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits. Positions are in the configuration vector (nq), the rest per velocity
    coordinate (nv); an unbounded entry is ``inf``.

    lower, upper: joint positions [rad] or [m]; velocity: |qd| bound [rad/s] or [m/s];
    torque: |tau| bound [N m] or [N]; power: |tau_i qd_i| bound [W].
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray
    power: np.ndarray

    @staticmethod
    def unbounded(nq: int, nv: int) -> JointLimits:
        inf_q, inf_v = np.full(nq, np.inf), np.full(nv, np.inf)
        return JointLimits(-inf_q, inf_q.copy(), inf_v, inf_v.copy(), inf_v.copy())


@dataclass(frozen=True)
class LinkInfo:
    """What ``ikopt info`` prints of one body: mass [kg], centre of mass [m] in the joint frame,
    rotational inertia about the centre of mass [kg m^2] and the distance to the next joint [m]."""

    name: str
    mass: float
    com: tuple[float, ...]
    inertia: tuple[tuple[float, ...], ...]
    length: float | None = None


@dataclass(eq=False)
class Robot:
    """A serial (or tree) arm over a ``pinocchio.Model``.

    Args:
        model: the Pinocchio model (its ``gravity`` is the gravity used [m/s^2]).
        ee_frame: name of the default end-effector frame in ``model`` (tasks may name another).
        task_space: the task space tasks on this robot default to.
        limits: joint limits (see :class:`JointLimits`).
        friction: viscous friction coefficient per velocity coordinate [N m s/rad].
        name: a label for reports.
        actuated: per velocity coordinate, whether a motor drives it (a floating base does not).
        drawing_frames: frame names whose origins the stroboscopic plot joins, base to tip.
        actuators: the motor and gearbox of every actuated joint (:mod:`ikopt.model.actuators`),
            or None; settable later (``robot.actuators = ActuatorSet(...)``), checked on setting.
    """

    model: pin.Model
    ee_frame: str
    task_space: TaskSpace
    limits: JointLimits
    friction: np.ndarray
    name: str = "robot"
    actuated: np.ndarray | None = None
    drawing_frames: tuple[str, ...] = ()
    source: str = ""
    links: tuple[LinkInfo, ...] = field(default=())
    actuators: ActuatorSet | None = None

    def __setattr__(self, name: str, value) -> None:
        if name == "actuators" and "ee_id" in self.__dict__:
            self._check_actuators(value)
        super().__setattr__(name, value)

    def _check_actuators(self, value) -> None:
        if value is None:
            return
        if not isinstance(value, ActuatorSet):
            raise ModelError(f"robot {self.name}: actuators = {value!r}: expected an ActuatorSet")
        if len(value) != self.n_actuated:
            raise ModelError(
                f"robot {self.name}: {len(value)} actuators given, the robot has "
                f"{self.n_actuated} actuated joints"
            )

    def __post_init__(self) -> None:
        if not self.model.existFrame(self.ee_frame):
            raise ModelError(f"robot {self.name}: no frame named {self.ee_frame!r} in the model")
        self.ee_id = self.model.getFrameId(self.ee_frame)
        self.data = self.model.createData()
        self._frame_functions: dict[int, FrameFunctions] = {}
        self.friction = np.asarray(self.friction, dtype=float).reshape(self.nv)
        if self.actuated is None:
            self.actuated = np.ones(self.nv, dtype=bool)
        if not self.drawing_frames:
            self.drawing_frames = self._default_drawing_frames()
        self._check_actuators(self.actuators)

    # -- sizes -----------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Size of the configuration vector."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Size of the velocity vector (number of degrees of freedom)."""
        return self.model.nv

    @property
    def floating_base(self) -> bool:
        """Whether some velocity coordinate is not actuated (a floating base), or q and qd
        differ in size (a root joint written as a quaternion)."""
        return self.nq != self.nv or not bool(np.all(self.actuated))

    @property
    def n_actuated(self) -> int:
        """Number of actuated velocity coordinates."""
        return int(np.sum(self.actuated))

    @property
    def joint_names(self) -> list[str]:
        return list(self.model.names)[1:]

    @functools.cached_property
    def angle_coordinates(self) -> np.ndarray:
        """Mask (nq) of the configuration coordinates that are revolute joint angles [rad]
        (one coordinate per joint; q and q + 2 pi are the same joint position)."""
        mask = np.zeros(self.nq, dtype=bool)
        for joint in self.model.joints[1:]:
            kind = joint.shortname()
            if joint.nq == 1 and (kind.startswith("JointModelR") and "UB" not in kind):
                mask[joint.idx_q] = True
        return mask

    def angle_difference(self, qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
        """``qb - qa`` (..., nq) [rad, m] with the revolute angles wrapped into [-pi, pi): the
        shortest joint motion from ``qa`` to ``qb`` (2 pi copies of a position differ by 0)."""
        d = np.asarray(qb, dtype=float) - np.asarray(qa, dtype=float)
        angles = self.angle_coordinates
        d[..., angles] = (d[..., angles] + np.pi) % (2 * np.pi) - np.pi
        return d

    @functools.cached_property
    def symbolic(self) -> SymbolicFunctions:
        """The CasADi functions of this robot (built on first use, then cached)."""
        return build_functions(self.model)

    def frame_id(self, frame: str | None = None) -> int:
        """Pinocchio id of ``frame`` (the end effector by default)."""
        if frame is None:
            return self.ee_id
        if not self.model.existFrame(frame):
            raise ModelError(f"robot {self.name}: no frame named {frame!r} in the model")
        return self.model.getFrameId(frame)

    def frame_functions(self, frame: str | None = None) -> FrameFunctions:
        """The CasADi kinematics functions of ``frame`` (built on first use, then cached)."""
        fid = self.frame_id(frame)
        if fid not in self._frame_functions:
            self._frame_functions[fid] = build_frame_functions(self.model, fid)
        return self._frame_functions[fid]

    def add_tool_frame(self, name: str, parent: str | None, placement: pin.SE3) -> int:
        """Add frame ``name`` at ``placement`` (rotation, translation [m]) relative to frame
        ``parent`` (the end effector when None), on the same joint; returns its id. The cached
        functions are rebuilt on next use."""
        if self.model.existFrame(name):
            raise ModelError(f"robot {self.name}: a frame named {name!r} already exists")
        pid = self.frame_id(parent)
        base = self.model.frames[pid]
        frame = pin.Frame(
            name, base.parentJoint, pid, base.placement * placement, pin.FrameType.OP_FRAME
        )
        fid = self.model.addFrame(frame, False)
        self.invalidate_functions()
        return fid

    def invalidate_functions(self) -> None:
        """Drop the cached symbolic functions (after changing the model, e.g. its gravity)."""
        self.__dict__.pop("symbolic", None)
        self._frame_functions.clear()
        self.data = self.model.createData()

    # -- numeric kinematics and dynamics (Pinocchio) -----------------------------------------
    def neutral(self) -> np.ndarray:
        return pin.neutral(self.model)

    def frame_placement(self, q: np.ndarray, frame: str | None = None) -> pin.SE3:
        """World placement of ``frame`` (position [m], rotation)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.frame_id(frame)].copy()

    def frame_jacobian(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """Frame Jacobian (6 x nv) in the world-aligned frame at the frame's origin: linear
        [m/rad] over angular [rad/rad] rows."""
        return pin.computeFrameJacobian(
            self.model, self.data, q, self.frame_id(frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        ).copy()

    def frame_placement_and_jacobian(
        self, q: np.ndarray, frame: str | None = None
    ) -> tuple[pin.SE3, np.ndarray]:
        """:meth:`frame_placement` and :meth:`frame_jacobian` from one Pinocchio pass (the
        Jacobian pass places the frame as the forward kinematics does: the same numbers)."""
        fid = self.frame_id(frame)
        J = pin.computeFrameJacobian(
            self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        ).copy()
        return self.data.oMf[fid].copy(), J

    def frame_drift(self, q: np.ndarray, qd: np.ndarray, frame: str | None = None) -> np.ndarray:
        """Classical acceleration of ``frame`` at zero joint acceleration (6): dJ/dt qd,
        [m/s^2] over [rad/s^2], world-aligned."""
        pin.forwardKinematics(self.model, self.data, q, qd, np.zeros(self.nv))
        acc = pin.getFrameClassicalAcceleration(
            self.model, self.data, self.frame_id(frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return acc.vector.copy()

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia matrix M(q) [kg m^2]."""
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def nonlinear(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis, centrifugal and gravity torques n(q, qd) [N m]."""
        return pin.nonLinearEffects(self.model, self.data, q, qd).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques g(q) [N m]."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def inverse_dynamics(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, friction: bool = False
    ) -> np.ndarray:
        """Joint torques [N m]; with ``friction`` the viscous term ``friction * qd`` is added."""
        tau = pin.rnea(self.model, self.data, q, qd, qdd).copy()
        return tau + self.friction * qd if friction else tau

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Kinetic energy [J]."""
        return float(pin.computeKineticEnergy(self.model, self.data, q, qd))

    def drawing_points(self, q: np.ndarray) -> np.ndarray:
        """World positions (k x 3) [m] of the frames the stroboscopic plot joins."""
        pin.framesForwardKinematics(self.model, self.data, q)
        ids = [self.model.getFrameId(f) for f in self.drawing_frames]
        return np.array([self.data.oMf[i].translation for i in ids])

    def _default_drawing_frames(self) -> tuple[str, ...]:
        """Joint frames on the path from the root to the end effector, then the end effector."""
        chain, j = [], self.model.frames[self.ee_id].parentJoint
        while j > 0:
            chain.append(j)
            j = self.model.parents[j]
        names = [self.model.names[j] for j in reversed(chain)]
        frames = [n for n in names if self.model.existFrame(n)]
        return (*frames, self.ee_frame)
