"""Run a study's tasks on an executor, each finished task's record stored as it arrives, and
the values read back from the store (so the tables come from the stored records)."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ikopt.execution.base import Executor, TaskFunction
from ikopt.execution.store import RecordStore

log = logging.getLogger(__name__)

#: progress(done, total) over all tasks of the run (earlier runs' records count as done).
Progress = Callable[[int, int], None]


@dataclass
class TaskRun:
    """Values by key (in the order of ``items``), how many were read from an earlier run
    (``reused``) and computed now (``computed``), and the wall time [s] of the computation."""

    values: dict[str, Any]
    reused: int
    computed: int
    wall_s: float

    def counts(self) -> dict:
        return {"tasks": len(self.values), "reused": self.reused, "computed": self.computed}


def run_tasks(
    executor: Executor,
    fn: TaskFunction,
    context: Any,
    items: Mapping[str, Any],
    store: RecordStore | None = None,
    progress: Progress | None = None,
) -> TaskRun:
    """``fn(context, item)`` for every item whose key has no record in ``store``; every value
    is written to the store as it arrives; the values returned are the stored ones (or, without
    a store, the computed ones)."""
    start = time.perf_counter()
    stored = store.read_finished(items) if store is not None else {}
    finished = set(stored)
    todo = {k: v for k, v in items.items() if k not in finished}
    total = len(items)
    if finished:
        log.info("resuming: %d of %d tasks already finished", len(finished), total)
    if progress is not None:
        progress(len(finished), total)
    values: dict[str, Any] = {}
    done = len(finished)
    for key, value in executor.run(fn, context, todo):
        if store is not None:
            store.write(key, value)
        else:
            values[key] = value
        done += 1
        if progress is not None:
            progress(done, total)
    if store is not None:
        values = {k: stored[k] if k in stored else store.read(k) for k in items}
    else:
        values = {k: values[k] for k in items}
    return TaskRun(values, len(finished), len(todo), time.perf_counter() - start)
