"""ikopt: energy-optimal motion of redundant robot arms along an end-effector path.

The flow is YAML -> :class:`~ikopt.problem.Problem` -> a planner -> :class:`~ikopt.planners.Result`
-> report (files and figures).
"""

from ikopt.errors import ConfigError, IkoptError, ModelError, SolverError, TaskError

__version__ = "0.1.0"

__all__ = ["ConfigError", "IkoptError", "ModelError", "SolverError", "TaskError", "__version__"]
