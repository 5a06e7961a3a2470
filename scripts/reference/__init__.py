"""Independent reference solvers (no code shared with ikopt's planners) and the comparisons
against them."""
