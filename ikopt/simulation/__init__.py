"""Plans executed in an independent physics engine: a MuJoCo model written from the problem's own
Pinocchio model (:mod:`ikopt.simulation.mjcf`), the exported trajectory replayed on it under a
joint controller (:mod:`ikopt.simulation.controllers`, :mod:`ikopt.simulation.replay`), the
model-error study (:mod:`ikopt.simulation.study`) and the ``simulation/`` folder
(:mod:`ikopt.simulation.files`). Needs the optional extra ``pip install 'ikopt[sim]'``.

Above the result folders in the layers: it reads them (:mod:`ikopt.results`)."""

from __future__ import annotations

__all__ = ["simulate"]


def __getattr__(name: str):
    if name == "simulate":  # imported on use: ``ikopt simulate --help`` stays fast
        from ikopt.simulation.api import simulate

        return simulate
    raise AttributeError(f"module 'ikopt.simulation' has no attribute {name!r}")
