"""The :class:`Problem` and its boundary conditions."""

from ikopt.problem.problem import FinalCondition, InitialCondition, InitialKind, Problem
from ikopt.problem.timing import FixedTiming, FreeTiming, Timing

__all__ = [
    "FinalCondition",
    "FixedTiming",
    "FreeTiming",
    "InitialCondition",
    "InitialKind",
    "Problem",
    "Timing",
]
