"""Bounds on what a planner may allocate, checked before anything large is built: a grid step
of 1e-9 s or a million candidates is a typing error, not a plan. Each bound names the setting
that causes it, with the size it would have needed."""

from __future__ import annotations

import math

from ikopt.settings import SettingsError

#: Grid nodes of one NLP (IBGKP level, variational check) [-].
MAX_NLP_NODES = 20_000
#: Decision variables of one NLP [-].
MAX_NLP_VARIABLES = 200_000
#: Steps of one local-method or shooting run [-].
MAX_STEPS = 10_000_000
#: Multi-start runs and start configurations [-].
MAX_STARTS = 100_000
#: Memory of one batch of logged trajectories or candidates [bytes].
MAX_BATCH_BYTES = 4 * 2**30


def check_count(settings, key: str, count: int, limit: int, what: str) -> None:
    """Raise :class:`SettingsError` on ``key`` when ``count`` exceeds ``limit``."""
    if count > limit:
        raise SettingsError(
            type(settings).__name__, key, getattr(settings, key),
            f"{what}: {count:,} (at most {limit:,})",
        )  # fmt: skip


def check_bytes(settings, key: str, nbytes: float, what: str) -> None:
    """Raise :class:`SettingsError` on ``key`` when ``nbytes`` exceeds :data:`MAX_BATCH_BYTES`."""
    if nbytes > MAX_BATCH_BYTES:
        raise SettingsError(
            type(settings).__name__, key, getattr(settings, key),
            f"{what} would need {nbytes / 2**30:.3g} GiB (at most {MAX_BATCH_BYTES / 2**30:g} GiB)",
        )  # fmt: skip


#: How far duration / step may be from a whole number of intervals [-] (relative).
GRID_RTOL = 1e-6


def check_grid(settings, key: str, duration: float, minimum: int = 1) -> int:
    """The number of intervals of the uniform grid of step ``settings.key`` [s] on
    ``duration`` [s]; :class:`SettingsError` on ``key`` when the step does not divide the
    duration (it would be rounded to another step, silently) or leaves fewer than ``minimum``
    intervals."""
    step = float(getattr(settings, key))
    count = duration / step
    if not math.isfinite(count) or count > 2**53:  # beyond the whole numbers floats hold
        raise SettingsError(
            type(settings).__name__, key, step,
            f"intervals of the grid on the task's duration {duration:g} s: {count:.3g} (far "
            "more than any grid may have)",
        )  # fmt: skip
    whole = round(count)
    if whole < minimum:
        raise SettingsError(
            type(settings).__name__, key, step,
            f"the grid step must be at most the task's duration {duration:g} s / {minimum} "
            f"(it would give {count:.4g} intervals)",
        )  # fmt: skip
    if abs(count - whole) > GRID_RTOL * max(1.0, count):
        fewer, more = max(1, math.floor(count)), math.ceil(count)
        near = sorted({round(duration / more, 12), round(duration / fewer, 12)})
        raise SettingsError(
            type(settings).__name__, key, step,
            f"the grid step must divide the task's duration {duration:g} s (it gives "
            f"{count:.6g} intervals; e.g. {' or '.join(f'{v:.6g}' for v in near)} s)",
        )  # fmt: skip
    return whole
