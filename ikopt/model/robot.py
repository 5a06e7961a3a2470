"""The :class:`Robot`: a ``pinocchio.Model`` with an end-effector frame, a task space, limits and
viscous friction, and its kinematics and dynamics both numerically (Pinocchio) and symbolically
(CasADi, see :mod:`ikopt.model.symbolic`)."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import pinocchio as pin

from ikopt.errors import ModelError
from ikopt.model.symbolic import SymbolicFunctions, build_functions


class TaskSpace(Enum):
    """Which world coordinates of the end-effector frame the task prescribes."""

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
        ee_frame: name of the end-effector frame in ``model``.
        task_space: which end-effector coordinates the task prescribes.
        limits: joint limits (see :class:`JointLimits`).
        friction: viscous friction coefficient per velocity coordinate [N m s/rad].
        name: a label for reports.
        actuated: per velocity coordinate, whether a motor drives it (a floating base does not).
        drawing_frames: frame names whose origins the stroboscopic plot joins, base to tip.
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

    def __post_init__(self) -> None:
        if not self.model.existFrame(self.ee_frame):
            raise ModelError(f"robot {self.name}: no frame named {self.ee_frame!r} in the model")
        self.ee_id = self.model.getFrameId(self.ee_frame)
        self.data = self.model.createData()
        self.friction = np.asarray(self.friction, dtype=float).reshape(self.nv)
        if self.actuated is None:
            self.actuated = np.ones(self.nv, dtype=bool)
        if not self.drawing_frames:
            self.drawing_frames = self._default_drawing_frames()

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
    def m(self) -> int:
        """Task dimension."""
        return len(self.task_space.rows)

    @property
    def floating_base(self) -> bool:
        """Whether some velocity coordinate is not actuated (a floating base), or q and qd
        differ in size (a root joint written as a quaternion)."""
        return self.nq != self.nv or not bool(np.all(self.actuated))

    @property
    def redundancy(self) -> int:
        """Degrees of redundancy of the actuated joints with respect to the task."""
        return int(np.sum(self.actuated)) - self.m

    @property
    def joint_names(self) -> list[str]:
        return list(self.model.names)[1:]

    @functools.cached_property
    def symbolic(self) -> SymbolicFunctions:
        """The CasADi functions of this robot (built on first use, then cached)."""
        return build_functions(self.model, self.ee_id, self.task_space.rows)

    # -- numeric kinematics and dynamics (Pinocchio) -----------------------------------------
    def neutral(self) -> np.ndarray:
        return pin.neutral(self.model)

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Task coordinates of the end effector [m]."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.ee_id].translation[list(self.task_space.rows)].copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Task Jacobian (m x nv) [m/rad]: world-aligned linear velocity of the end effector."""
        J = pin.computeFrameJacobian(
            self.model, self.data, q, self.ee_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return J[list(self.task_space.rows), :].copy()

    def jdot_qd(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Drift term dJ/dt qd [m/s^2]: end-effector acceleration at zero joint acceleration."""
        pin.forwardKinematics(self.model, self.data, q, qd, np.zeros(self.nv))
        acc = pin.getFrameClassicalAcceleration(
            self.model, self.data, self.ee_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return acc.linear[list(self.task_space.rows)].copy()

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
