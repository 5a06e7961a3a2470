"""Executors (in-process, local processes, Dask distributed), the finished-task store and
:func:`run_tasks` that joins them. Below the planners: imports no planner, study or config."""

from __future__ import annotations

from ikopt.execution.base import (
    ExecutionError,
    Executor,
    ExecutorKind,
    ExecutorSpec,
    task_seed,
)
from ikopt.execution.inprocess import InProcessExecutor
from ikopt.execution.processes import ProcessExecutor
from ikopt.execution.run import TaskRun, run_tasks
from ikopt.execution.store import RecordStore, fingerprint


def make_executor(spec: ExecutorSpec) -> Executor:
    """The executor ``spec`` names (a Dask one connects to its scheduler)."""
    if spec.kind is ExecutorKind.INPROCESS:
        return InProcessExecutor()
    if spec.kind is ExecutorKind.PROCESSES:
        return ProcessExecutor(spec.processes)
    from ikopt.execution.dask_executor import DaskExecutor

    return DaskExecutor(spec.address, spec.timeout)


def local_executor(processes: int) -> Executor:
    """A study's default executor: ``processes`` local processes when more than one, else the
    calling process."""
    return ProcessExecutor(processes) if processes > 1 else InProcessExecutor()


__all__ = [
    "ExecutionError",
    "Executor",
    "ExecutorKind",
    "ExecutorSpec",
    "InProcessExecutor",
    "ProcessExecutor",
    "RecordStore",
    "TaskRun",
    "fingerprint",
    "local_executor",
    "make_executor",
    "run_tasks",
    "task_seed",
]
