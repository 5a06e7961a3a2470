"""ikopt: energy-optimal motion of redundant robot arms along an end-effector path.

The flow is model and task -> :class:`Problem` (robot + task + costs + constraints + boundary
conditions) -> a planner -> :class:`Result` -> report. Everything a user needs is here::

    import ikopt

    robot = ikopt.load_robot("planar3r")
    path = ikopt.Line(start=[0.3, 0.0], direction=[0.0, 1.0],
                      profile=ikopt.SmoothProfile(length=0.2, duration=1.0))
    problem = ikopt.Problem("line", robot, ikopt.PositionTask(path, axes=(0, 1)),
                            costs=[ikopt.KineticEnergy()])
    result = ikopt.plan(problem, "ibgkp", final_dt=0.02)
    result.save("results/line")

or from files: ``ikopt.load_problem("problems/validation_line.yaml")``, ``ikopt.load_run(...)``,
which also take the name of a problem or config shipped with the package
(``ikopt.load_problem("validation_line")``, ``ikopt.load_run("quickstart")``).
Names are imported on first use, so ``import ikopt`` stays fast.
"""

from __future__ import annotations

import importlib

from ikopt.errors import ConfigError, IkoptError, ModelError, ProblemError, SolverError, TaskError

__version__ = "0.1.0"

#: public name -> module that defines it (imported lazily, PEP 562)
_EXPORTS = {
    # robots
    "Robot": "ikopt.model.robot",
    "JointLimits": "ikopt.model.robot",
    "TaskSpace": "ikopt.model.robot",
    "load_robot": "ikopt.api",
    # actuators (motor, gearhead, friction, drive: the electrical energy)
    "Actuator": "ikopt.model.actuators",
    "ActuatorSet": "ikopt.model.actuators",
    "Smoothing": "ikopt.model.actuators",
    # a spacecraft with an arm (free-floating base, reaction wheels)
    "Spacecraft": "ikopt.model.spacecraft",
    "FloatingBase": "ikopt.model.spacecraft",
    "ReactionWheel": "ikopt.model.spacecraft",
    "build_spacecraft": "ikopt.model.spacecraft",
    # tasks and their references
    "Task": "ikopt.task",
    "PositionTask": "ikopt.task",
    "PoseTask": "ikopt.task",
    "PositionAxisTask": "ikopt.task",
    "PlanarTask": "ikopt.task",
    "ConstantOrientation": "ikopt.task",
    "SlerpOrientation": "ikopt.task",
    "read_waypoints": "ikopt.task",
    "SplinePath": "ikopt.task",
    "SplineOrientation": "ikopt.task",
    "Line": "ikopt.task",
    "Circle": "ikopt.task",
    "SmoothProfile": "ikopt.task",
    "ConstantSpeedProfile": "ikopt.task",
    "solve_ik": "ikopt.task",
    # costs and constraints
    "Cost": "ikopt.costs",
    "KineticEnergy": "ikopt.costs",
    "SquaredTorque": "ikopt.costs",
    "SquaredTorqueFriction": "ikopt.costs",
    "WeightedSum": "ikopt.costs",
    "ElectricalEnergy": "ikopt.costs",
    "PositiveWork": "ikopt.costs",
    "CopperLosses": "ikopt.costs",
    "Constraint": "ikopt.constraints",
    "Scheme": "ikopt.model.central",
    "JointPositionLimit": "ikopt.constraints",
    "JointVelocityLimit": "ikopt.constraints",
    "JointTorqueLimit": "ikopt.constraints",
    "JointPowerLimit": "ikopt.constraints",
    "MotorCurrentLimit": "ikopt.constraints",
    "MotorVoltageLimit": "ikopt.constraints",
    "ObstacleClearance": "ikopt.constraints",
    # obstacles
    "Scene": "ikopt.scene",
    "Box": "ikopt.scene",
    "Sphere": "ikopt.scene",
    "Capsule": "ikopt.scene",
    "HalfSpace": "ikopt.scene",
    # the problem
    "Problem": "ikopt.problem",
    "InitialCondition": "ikopt.problem",
    "FinalCondition": "ikopt.problem",
    "InitialKind": "ikopt.problem",
    "FixedTiming": "ikopt.problem",
    "FreeTiming": "ikopt.problem",
    "minimum_time": "ikopt.planners.minimum_time",
    "MinimumTime": "ikopt.planners.minimum_time",
    # planners, results, evaluation
    "plan": "ikopt.planners",
    "make_planner": "ikopt.planners",
    "register_planner": "ikopt.planners",
    "register_local_method": "ikopt.planners",
    "MethodSettings": "ikopt.planners",
    "PLANNERS": "ikopt.planners",
    "Planner": "ikopt.planners",
    "Result": "ikopt.planners",
    "Solution": "ikopt.planners.base",
    "Status": "ikopt.planners",
    "IbgkpPlanner": "ikopt.planners",
    "IbgkpSettings": "ikopt.planners",
    "LocalPlanner": "ikopt.planners",
    "LocalSettings": "ikopt.planners",
    "VariationalPlanner": "ikopt.planners",
    "VariationalSettings": "ikopt.planners",
    "ReplayPlanner": "ikopt.planners",
    "ReplaySettings": "ikopt.planners",
    "NlpPlanner": "ikopt.planners",
    "NlpSettings": "ikopt.planners",
    "evaluate": "ikopt.evaluation",
    "improve": "ikopt.results.improve",
    "Improvement": "ikopt.results.improve",
    "Evaluation": "ikopt.evaluation",
    "JointTrajectory": "ikopt.evaluation",
    # simulation in MuJoCo (pip install 'ikopt[sim]')
    "simulate": "ikopt.simulation.api",
    # files (the YAML adapter)
    "load_problem": "ikopt.config.loader",
    "load_run": "ikopt.config.loader",
    "load_pareto": "ikopt.config.loader",
    "load_campaign": "ikopt.config.loader",
    "load_workspace": "ikopt.config.loader",
    "register_cost": "ikopt.config.registry",
    "register_task_space": "ikopt.config.task_spaces",
}

__all__ = [
    "ConfigError",
    "IkoptError",
    "ModelError",
    "ProblemError",
    "SolverError",
    "TaskError",
    "__version__",
    *_EXPORTS,
]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'ikopt' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
