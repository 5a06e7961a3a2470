"""Robot models: a ``pinocchio.Model`` with numeric and exact symbolic kinematics and dynamics."""

from ikopt.model.builtin import load_builtin
from ikopt.model.chain import BaseKind, BodySpec, ChainSpec, JointType, LinkSpec, build_chain
from ikopt.model.robot import JointLimits, Robot, TaskSpace
from ikopt.model.symbolic import SymbolicFunctions, active_backend_name
from ikopt.model.urdf import load_urdf

__all__ = [
    "BaseKind",
    "BodySpec",
    "ChainSpec",
    "JointLimits",
    "JointType",
    "LinkSpec",
    "Robot",
    "SymbolicFunctions",
    "TaskSpace",
    "active_backend_name",
    "build_chain",
    "load_builtin",
    "load_urdf",
]
