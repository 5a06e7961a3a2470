"""Planners: each takes a Problem and returns a Result. ``make_planner(kind, settings)``."""

from ikopt.config.loader import register_planner_settings
from ikopt.planners.base import Planner, Result, Status
from ikopt.planners.ibgkp import IbgkpPlanner, IbgkpSettings
from ikopt.planners.local import LocalPlanner, LocalSettings
from ikopt.planners.replay import ReplayPlanner, ReplaySettings
from ikopt.planners.variational import VariationalPlanner, VariationalSettings

PLANNERS: dict[str, type[Planner]] = {
    "replay": ReplayPlanner,
    "local": LocalPlanner,
    "ibgkp": IbgkpPlanner,
    "variational": VariationalPlanner,
}
register_planner_settings("replay", ReplaySettings)
register_planner_settings("local", LocalSettings)
register_planner_settings("ibgkp", IbgkpSettings)
register_planner_settings("variational", VariationalSettings)


def make_planner(kind: str, settings, seed: int = 0) -> Planner:
    """The planner of ``kind`` with its parsed ``settings``."""
    return PLANNERS[kind](settings, seed=seed)


__all__ = ["PLANNERS", "Planner", "Result", "Status", "make_planner"]
