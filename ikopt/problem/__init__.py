"""The :class:`Problem` and its boundary conditions."""

from ikopt.problem.problem import FinalCondition, InitialCondition, InitialKind, Problem

__all__ = ["FinalCondition", "InitialCondition", "InitialKind", "Problem"]
