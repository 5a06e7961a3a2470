"""Local redundancy resolution (LSV, LMKE, LSE, weighted pseudoinverse) on a batched engine."""

from ikopt.local.avoidance import AvoidanceSettings
from ikopt.local.engine import (
    SINGULARITY_RULES,
    WORKSPACE_RULES,
    BatchRun,
    EngineSettings,
    RuleKind,
    StopRule,
    run_batch,
)
from ikopt.local.indices import INDEX_NAMES, kinematic_indices
from ikopt.local.methods import LMKE, LSE, LSV, METHODS, Level, LocalMethod, WeightedPseudoinverse

__all__ = [
    "INDEX_NAMES",
    "LMKE",
    "LSE",
    "LSV",
    "METHODS",
    "SINGULARITY_RULES",
    "WORKSPACE_RULES",
    "AvoidanceSettings",
    "BatchRun",
    "EngineSettings",
    "Level",
    "LocalMethod",
    "RuleKind",
    "StopRule",
    "WeightedPseudoinverse",
    "kinematic_indices",
    "run_batch",
]

# the compiled march registers itself with the engine (engine.COMPILED_MARCH)
from ikopt.local import compiled_march as _compiled_march  # noqa: F401
