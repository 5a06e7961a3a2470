"""Dask distributed: tasks submitted to a running scheduler (``dask scheduler``, a Slurm or
Kubernetes cluster through dask-jobqueue / dask-kubernetes, ...).

The context is scattered once to every worker (``broadcast``), so a worker deserialises it
once and keeps what it caches (CasADi functions of the robot) between tasks. Each task's Dask
key is ``ikopt_<function>-<run id>-<task key>`` (the dashboard's task prefix is
``ikopt_<function>``). A worker lost mid-task (killed, out of memory) has its tasks
rescheduled on the others by the scheduler (up to ``distributed.scheduler.allowed-failures``
times); an exception raised by a task is re-raised here. Leaving the iteration early cancels
what has not finished.

The scattered context is plain data: the scheduler cannot recompute it. When every worker that
held a copy is lost (a worker that joined after the scatter has none, so on a cluster that grew
or was replaced the only copy may sit on the worker that dies), the scheduler forgets it and
cancels every task that depends on it. Those tasks are not failures of the study: the context
is scattered again and the tasks still unfinished are submitted again, up to
:data:`CONTEXT_LOSSES` times, with a warning each time.
"""

from __future__ import annotations

import logging
import time
import uuid
from collections.abc import Iterator, Mapping
from typing import Any

from ikopt.execution.base import (
    ExecutionError,
    Executor,
    ExecutorKind,
    TaskFunction,
    check_address,
)

log = logging.getLogger(__name__)

#: How many times a run scatters its context again after every copy of it was lost.
CONTEXT_LOSSES = 3


def _import_distributed():
    try:
        import distributed
    except ImportError:  # pragma: no cover - the dev install has it
        raise ExecutionError(
            "executor.kind = 'dask': needs dask[distributed] (pip install 'ikopt[dask]')"
        ) from None
    return distributed


def _probe(address: str, timeout: float) -> None:
    """Ask the server at ``address`` who it is, all within ``timeout`` [s] (the connection and
    the handshake: a server that accepts the connection and never answers, or answers in
    another protocol, would otherwise hang the client or crash it on a garbage frame length);
    an :class:`ExecutionError` unless a Dask scheduler answers. Runs in its own thread and
    event loop, so a caller's running loop (a notebook) is no obstacle."""
    import asyncio
    import concurrent.futures

    from distributed.comm import connect

    async def identity():
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    def ask():
        return asyncio.run(asyncio.wait_for(identity(), timeout))

    where = f"executor.address = {address!r}"
    late = (f"{where}: no Dask scheduler reached within {timeout:g} s (no answer to the "
            "connection or its handshake)")  # fmt: skip
    start = time.monotonic()
    pool = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="ikopt-dask-probe")
    try:
        reply = pool.submit(ask).result(timeout + 5.0)  # wait_for ends it at the deadline
    except (TimeoutError, asyncio.TimeoutError, concurrent.futures.TimeoutError):
        raise ExecutionError(late) from None
    except OSError as exc:
        # distributed's own connect deadline (the same) may fire first: then it is the same
        # outcome, whichever of the two timers the event loop ran first
        if time.monotonic() - start >= timeout:
            raise ExecutionError(late) from None
        raise ExecutionError(
            f"{where}: no Dask scheduler reached within {timeout:g} s ({type(exc).__name__})"
        ) from None
    except Exception as exc:  # a server speaking another protocol: any parse failure
        raise ExecutionError(
            f"{where}: the server there is not a Dask scheduler (its answer does not parse: "
            f"{type(exc).__name__})"
        ) from None
    finally:
        pool.shutdown(wait=False)
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        shown = reply.get("type") if isinstance(reply, dict) else type(reply).__name__
        raise ExecutionError(f"{where}: the server there is not a Dask scheduler ({shown!r})")


class DaskExecutor(Executor):
    """A client of the scheduler at ``address`` (``tcp://HOST:PORT``), reached within
    ``timeout`` [s]."""

    kind = ExecutorKind.DASK

    def __init__(self, address: str, timeout: float = 10.0) -> None:
        distributed = _import_distributed()
        self.address = check_address(address)
        deadline = time.monotonic() + timeout
        _probe(self.address, timeout)
        left = max(deadline - time.monotonic(), 0.1)
        try:
            self.client = distributed.Client(
                self.address, timeout=f"{left}s", set_as_default=False
            )
        except (OSError, TimeoutError) as exc:
            raise ExecutionError(
                f"executor.address = {address!r}: no Dask scheduler reached within {timeout:g} s "
                f"({type(exc).__name__})"
            ) from None
        log.info("dask client on %s, dashboard %s", self.address, self.dashboard_link)

    @property
    def workers(self) -> int:
        info = self.client.scheduler_info(n_workers=-1)
        return sum(int(w.get("nthreads", 1)) for w in info.get("workers", {}).values())

    @property
    def dashboard_link(self) -> str | None:
        try:
            return self.client.dashboard_link
        except Exception:  # pragma: no cover - a scheduler without the dashboard
            return None

    def describe(self) -> dict:
        return {**super().describe(), "address": self.address}

    def run(
        self, fn: TaskFunction, context: Any, items: Mapping[str, Any]
    ) -> Iterator[tuple[str, Any]]:
        distributed = _import_distributed()
        # the dashboard groups tasks by the key's leading words: ikopt_<task function>
        prefix = f"ikopt_{fn.__name__.lstrip('_')}-{uuid.uuid4().hex[:8]}"
        pending = dict(items)
        for attempt in range(CONTEXT_LOSSES + 1):
            if not pending:
                return
            if attempt:
                log.warning(
                    "dask: the study's context was lost with every worker that held it; "
                    "scattered again, %d unfinished task(s) submitted again (%d of %d)",
                    len(pending),
                    attempt,
                    CONTEXT_LOSSES,
                )
            round_prefix = f"{prefix}r{attempt}" if attempt else prefix  # keys stay unique
            yield from self._run_round(distributed, fn, context, pending, round_prefix)
        if pending:
            raise ExecutionError(
                f"dask: the study's context was lost {CONTEXT_LOSSES + 1} times with every "
                f"worker that held it; {len(pending)} task(s) unfinished"
            )

    def _share(self, context: Any):
        """The context as one future held by every worker (scattered, replicated; wrapped in
        a list so that a dict or list context stays one object under a fresh key instead of
        one future per element keyed by its own names)."""
        return self.client.scatter([context], broadcast=True, hash=False)[0]

    def _run_round(
        self, distributed, fn: TaskFunction, context: Any, pending: dict, prefix: str
    ) -> Iterator[tuple[str, Any]]:
        """Submit every task of ``pending`` against a freshly scattered context; yield and
        remove each finished one. Tasks the scheduler cancelled (their context forgotten)
        stay in ``pending``; any other exception of a task is re-raised."""
        shared = self._share(context)
        futures = {
            self.client.submit(fn, shared, item, key=f"{prefix}-{key}", pure=False): key
            for key, item in pending.items()
        }
        try:
            for future in distributed.as_completed(list(futures), loop=self.client.loop):
                key = futures.pop(future)
                if future.cancelled():
                    continue  # its context was forgotten: submitted again next round
                value = future.result()
                future.release()
                del pending[key]
                yield key, value
        finally:
            if futures:
                self.client.cancel(list(futures))
            self.client.cancel([shared])

    def close(self) -> None:
        self.client.close()
