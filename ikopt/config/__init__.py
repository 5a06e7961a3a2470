"""Reading problems and run configs from YAML."""

from ikopt.config.loader import (
    RunConfig,
    load_any,
    load_problem,
    load_run,
    register_planner_settings,
)

__all__ = ["RunConfig", "load_any", "load_problem", "load_run", "register_planner_settings"]
