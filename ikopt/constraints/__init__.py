"""Path constraints evaluated at every node: lower <= h(q, qd, qdd) <= upper.

Joint position limits (eq. 4-11) become variable bounds in the NLPs; the others (eqs. 4-12 to
4-14) are mapped over the nodes. Add a constraint by subclassing :class:`Constraint`.
"""

from ikopt.constraints.base import Constraint, JointBound
from ikopt.constraints.clearance import ObstacleClearance
from ikopt.constraints.joint_position import JointPositionLimit
from ikopt.constraints.joint_power import JointPowerLimit
from ikopt.constraints.joint_torque import JointTorqueLimit
from ikopt.constraints.joint_velocity import JointVelocityLimit
from ikopt.constraints.motor_current import MotorCurrentLimit
from ikopt.constraints.motor_voltage import MotorVoltageLimit

__all__ = [
    "Constraint",
    "JointBound",
    "JointPositionLimit",
    "JointPowerLimit",
    "JointTorqueLimit",
    "JointVelocityLimit",
    "MotorCurrentLimit",
    "MotorVoltageLimit",
    "ObstacleClearance",
]
