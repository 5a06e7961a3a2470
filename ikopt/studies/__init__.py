"""Studies drive planners over many problems or settings: Pareto fronts, workspace maps,
campaigns. They never reach around the planners."""
