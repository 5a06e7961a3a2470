"""A real Dask cluster on 127.0.0.1 for tests and benchmarks: one ``dask scheduler`` and N
``dask worker`` processes (no nanny: each worker is one process that a test may kill), on free
ports, stopped (terminate, then kill; the workers before the scheduler) when the context ends,
even on failure; each also gets
SIGTERM if the process that started it dies, and a worker whose scheduler is gone exits after
``DEATH_TIMEOUT`` s."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

HOST = "127.0.0.1"
#: Seconds to wait for the scheduler and the workers to come up (generous: a loaded machine
#: starts them slowly; only a failure waits that long), and for each to stop.
START_TIMEOUT = 120.0
STOP_TIMEOUT = 5.0
#: Seconds to wait for a SIGKILLed process to be gone (it cannot refuse; generous for a loaded
#: machine, only a failure waits that long).
KILL_TIMEOUT = 120.0
#: Seconds a worker waits for its scheduler (to join it at start, or once it has vanished)
#: before it exits by itself: generous, since a loaded machine can start a worker slowly
#: (an orphan is also ended with its parent process, and by the cluster's stop).
DEATH_TIMEOUT = 120


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def _dask() -> str:
    return str(Path(sys.executable).parent / "dask")


def _die_with_parent() -> None:
    """In the child, before exec: SIGTERM when the process that started it dies (Linux), so a
    killed test run or benchmark leaves no orphaned scheduler or worker."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _env() -> dict:
    env = dict(os.environ)
    env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1",
               PYTHONUNBUFFERED="1")  # fmt: skip
    return env


@dataclass
class LocalCluster:
    """The scheduler's address, its dashboard's port and the worker processes."""

    address: str
    dashboard_port: int
    scheduler: subprocess.Popen
    workers: list[subprocess.Popen] = field(default_factory=list)
    log_dir: Path | None = None
    #: the workers' names (``--name``), in the order of ``workers``
    names: list[str] = field(default_factory=list)

    def add_worker(self, name: str) -> subprocess.Popen:
        log = open(self.log_dir / f"{name}.log", "wb")  # noqa: SIM115 - closed with the process
        proc = subprocess.Popen(
            [_dask(), "worker", self.address, "--host", HOST, "--nthreads", "1",
             "--no-nanny", "--no-dashboard", "--name", name, "--memory-limit", "0",
             "--death-timeout", str(DEATH_TIMEOUT)],
            stdout=log, stderr=subprocess.STDOUT, env=_env(), preexec_fn=_die_with_parent,
        )  # fmt: skip
        self.workers.append(proc)
        self.names.append(name)
        return proc

    def wait_for_workers(self, count: int, timeout: float = START_TIMEOUT) -> None:
        from distributed import Client

        with Client(self.address, timeout=f"{timeout}s", set_as_default=False) as client:
            client.wait_for_workers(count, timeout=timeout)

    def kill_worker(self, index: int) -> None:
        """SIGKILL one worker (as a lost machine would go)."""
        self.workers[index].send_signal(signal.SIGKILL)
        self.workers[index].wait(KILL_TIMEOUT)

    def replace_dead_workers(self) -> None:
        """Start a new worker for every one that has exited (named ``<old name>b``) and wait
        until they have all joined."""
        dead = [k for k, w in enumerate(self.workers) if w.poll() is not None]
        if not dead:
            return
        for k in reversed(dead):
            self.workers.pop(k)
            name = self.names.pop(k)
            self.add_worker(f"{name}b")
        self.wait_for_workers(len(self.workers))

    def stop(self) -> None:
        """The workers first, while their scheduler still answers (a worker whose scheduler
        closes under it while it closes itself may hang in its shutdown, seen as a 5 s wait
        then SIGKILL), then the scheduler."""
        for group in (self.workers, [self.scheduler]):
            for proc in group:
                if proc.poll() is None:
                    proc.terminate()
            for proc in group:
                try:
                    proc.wait(STOP_TIMEOUT)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(KILL_TIMEOUT)


@contextlib.contextmanager
def local_cluster(workers: int, log_dir: Path):
    """A scheduler and ``workers`` single-threaded workers on 127.0.0.1; yields the
    :class:`LocalCluster` once every worker has joined."""
    log_dir.mkdir(parents=True, exist_ok=True)
    port, dash = free_port(), free_port()
    log = open(log_dir / "scheduler.log", "wb")  # noqa: SIM115 - closed with the process
    scheduler = subprocess.Popen(
        [_dask(), "scheduler", "--host", HOST, "--port", str(port),
         "--dashboard-address", f"{HOST}:{dash}"],
        stdout=log, stderr=subprocess.STDOUT, env=_env(), preexec_fn=_die_with_parent,
    )  # fmt: skip
    cluster = LocalCluster(f"tcp://{HOST}:{port}", dash, scheduler, log_dir=log_dir)
    try:
        _wait_listening(port, scheduler)
        for k in range(workers):
            cluster.add_worker(f"w{k}")
        cluster.wait_for_workers(workers)
        yield cluster
    finally:
        cluster.stop()
        log.close()


def _wait_listening(port: int, proc: subprocess.Popen, timeout: float = START_TIMEOUT) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"the dask scheduler exited with {proc.returncode}")
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.settimeout(0.2)
            if s.connect_ex((HOST, port)) == 0:
                return
        time.sleep(0.1)
    raise TimeoutError(f"no dask scheduler on {HOST}:{port} after {timeout:g} s")
