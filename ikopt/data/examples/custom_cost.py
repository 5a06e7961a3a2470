"""A cost and a path constraint of your own: one class each, used by every planner.

The cost is the squared joint-acceleration norm [rad^2/s^4] (integral [rad^2/s^3]); the
constraint bounds the end effector's speed [m/s]. IBGKP minimises kinetic energy plus a little
of the cost under the constraint; the evaluation reports both.

Run: python custom_cost.py  (a copy: ikopt examples copy custom_cost)
"""

import casadi as ca
import numpy as np

import ikopt

PROBLEM = "validation_line"  # a shipped problem, by name (ikopt configs lists them)


class SquaredAcceleration(ikopt.Cost):
    """G = ||qdd||^2 [rad^2/s^4]."""

    name = "squared_acceleration"
    unit = "rad^2/s^3"

    def integrand(self, robot, q, qd, qdd):
        return ca.sumsqr(qdd)

    def values(self, series):
        return np.sum(series.qdd**2, axis=1)


class JointSpeedNorm(ikopt.Constraint):
    """||qd|| <= limit [rad/s], as ||qd||^2 <= limit^2 (smooth)."""

    name = "joint_speed_norm"
    unit = "rad^2/s^2"

    def __init__(self, limit: float) -> None:
        self.limit = float(limit)

    def expression(self, robot, q, qd, qdd):
        return ca.sumsqr(qd)

    def bounds(self):
        return np.array([0.0]), np.array([self.limit**2])

    def values(self, series):
        return np.sum(series.qd**2, axis=1, keepdims=True)


def main() -> ikopt.Result:
    base = ikopt.load_problem(PROBLEM)
    problem = ikopt.Problem(
        name="validation_line_custom", robot=base.robot, task=base.task,
        costs=[(1.0, ikopt.KineticEnergy()), (1e-7, SquaredAcceleration())],
        constraints=[JointSpeedNorm(4.2)],  # the free optimum reaches 4.4 rad/s
    )  # fmt: skip
    result = ikopt.plan(problem, "ibgkp", final_dt=0.02, n_runs=16)
    ev = result.evaluation
    print(f"{result.status.value}: {ev.cost_integrals}, violation "
          f"{ev.violations['joint_speed_norm']:.1e}")  # fmt: skip
    return result


if __name__ == "__main__":
    main()
