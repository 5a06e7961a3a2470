"""Scripts that reproduce the thesis, benchmark ikopt, hold the independent reference solvers
and generate inputs. Run each from the repository root as ``python -m scripts.GROUP.NAME``
(``--help`` for its options)."""
