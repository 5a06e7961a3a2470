"""Problems: robot + task + cost + constraints + boundary conditions."""

from ikopt.problem.problem import CostTerm, InitialCondition, Problem, ProblemLimits

__all__ = ["CostTerm", "InitialCondition", "Problem", "ProblemLimits"]
