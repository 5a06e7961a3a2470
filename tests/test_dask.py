"""The studies on a real Dask cluster: a ``dask scheduler`` and two ``dask worker`` processes on
127.0.0.1 (free ports, stopped by the fixture even on failure) run a reduced workspace study
and a reduced campaign; their tables must be byte-identical to the serial (in-process) run,
also when a worker is SIGKILLed mid-run, and after a client interrupted by SIGINT is resumed
(only the unfinished tasks computed, counted). IBGKP's multi-start (the quick start) on the
cluster finds the optima of the local run."""

from __future__ import annotations

import csv
import importlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from ikopt.cli import main
from tests.dask_cluster import local_cluster
from tests.helpers import CONFIGS, PROBLEMS
from tests.test_output_safety import default_signals

pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[1]
#: Polling of a condition: at most this long [s] (generous: a loaded machine is slow, and only
#: a failing test waits that long), every POLL_S.
WAIT_S, POLL_S = 180.0, 0.05
#: Deadline [s] for a client (the tests' and the studies' own, ``executor.timeout``) to reach
#: the scheduler: generous, since a loaded 2-core machine can take more than the 10 s default
#: to start a client process and answer its handshake (only a failing test waits that long).
CONNECT_S = 120.0
#: The reduced workspace study: 2 configurations x LMKE, 12 lines of at most 0.4 s in
#: batches of 2 (12 tasks).
WORKSPACE = {
    "start": [0.4678, 0.0],
    "configurations": {"1": [0.4021229176, -0.6236483796, 0],
                       "4": [-0.2014, 0.6027588142, -0.6478515673]},
    "methods": ["lmke"],
    "ki_method": "lmke",
    "directions": 12,
    "max_duration": 0.4,
    "log_every": 10,
    "lines_per_batch": 2,
    "output": {"figures": False},
    "executor": {"timeout": CONNECT_S},
}  # fmt: skip
WORKSPACE_TABLES = ("lines.csv", "tables.md", "correlation.csv", "canonical.csv", "ki.yaml")
CHAPTER6 = PROBLEMS / "chapter6"
#: The reduced campaign: a 0.10 m line and a circle, LSV and LMKE, a small IBGKP comparison
#: (2 local + 1 global tasks).
CAMPAIGN = {
    "problems": [str(CHAPTER6 / f) for f in
                 ("c4_line_7_8pi_010.yaml", "c4_circle_010.yaml")],
    "baseline": "lsv",
    "methods": {"lsv": {"method": "lsv"}, "lmke": {"method": "lmke"}},
    "global_optimum": {"first_dt": 0.1, "final_dt": 0.05, "initial_configurations": 4,
                       "candidates": 16, "n_runs": 2, "max_optima": 2},
    "output": {"figures": False},
    "executor": {"timeout": CONNECT_S},
}  # fmt: skip
CAMPAIGN_TABLES = ("records.csv", "tables.md", "table_rectilinear.csv", "table_circular.csv")


def write(path: Path, doc: dict) -> Path:
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def records(out: Path) -> int:
    return len(list((out / "tasks").glob("*.pkl")))


def wait_for(condition, what: str) -> None:
    deadline = time.monotonic() + WAIT_S
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{what} not within {WAIT_S} s")
        time.sleep(POLL_S)


def assert_same_tables(a: Path, b: Path, names) -> None:
    """Byte-identical files (ki.yaml: but for its description, which names the config file)."""
    for name in names:
        lines = [
            [ln for ln in (f / name).read_bytes().splitlines() if not ln.startswith(b"description")]
            for f in (a, b)
        ]
        assert lines[0] == lines[1], name


def workspace_rows(out: Path) -> list[dict]:
    """workspaces.csv without its CPU time column (which no two runs share)."""
    with (out / "workspaces.csv").open(encoding="utf-8") as stream:
        return [{k: v for k, v in r.items() if k != "cpu_s"} for r in csv.DictReader(stream)]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    from distributed import Client

    with local_cluster(2, tmp_path_factory.mktemp("dask_logs")) as c:
        with Client(c.address, timeout=f"{CONNECT_S}s", set_as_default=False) as client:
            client.run(importlib.import_module, "ikopt.studies.campaign")  # import once
            client.run(importlib.import_module, "ikopt.studies.workspace")
            client.run(importlib.import_module, "ikopt.planners.ibgkp")
        yield c


@pytest.fixture(scope="module")
def serial_workspace(tmp_path_factory):
    """The reduced workspace study run in-process: its config and reference folder."""
    base = tmp_path_factory.mktemp("serial_ws")
    config = write(base / "ws.yaml", WORKSPACE)
    doc = {**WORKSPACE, "executor": {"kind": "inprocess"}}
    assert main(["workspace", str(write(base / "ws_serial.yaml", doc)), "--out",
                 str(base / "ws")]) == 0  # fmt: skip
    return {"ws_config": config, "ws": base / "ws"}


@pytest.fixture(scope="module")
def serial_campaign(tmp_path_factory):
    """The reduced campaign run in-process: its config and reference folder."""
    base = tmp_path_factory.mktemp("serial_cam")
    config = write(base / "campaign.yaml", CAMPAIGN)
    doc = {**CAMPAIGN, "executor": {"kind": "inprocess"}}
    assert main(["campaign", str(write(base / "cam_serial.yaml", doc)), "--out",
                 str(base / "cam")]) == 0  # fmt: skip
    return {"cam_config": config, "cam": base / "cam"}


def test_workspace_on_dask_equals_serial(cluster, serial_workspace, tmp_path, capsys):
    """Two workers: the same lines, tables, correlations and KI file, byte for byte; the
    dashboard's address is printed."""
    serial = serial_workspace
    out = tmp_path / "ws"
    assert main(["workspace", str(serial["ws_config"]), "--out", str(out), "--scheduler",
                 cluster.address]) == 0  # fmt: skip
    assert_same_tables(out, serial["ws"], WORKSPACE_TABLES)
    assert workspace_rows(out) == workspace_rows(serial["ws"])
    assert f"dashboard http://127.0.0.1:{cluster.dashboard_port}/status" in capsys.readouterr().err
    assert records(out) == 12


def test_campaign_on_dask_equals_serial(cluster, serial_campaign, tmp_path):
    """Two workers: the same records (local methods and IBGKP gaps) and tables."""
    serial = serial_campaign
    out = tmp_path / "cam"
    assert main(["campaign", str(serial["cam_config"]), "--out", str(out), "--scheduler",
                 cluster.address]) == 0  # fmt: skip
    assert_same_tables(out, serial["cam"], CAMPAIGN_TABLES)


def suspicious(address: str, prefix: str) -> int:
    """How many tasks of ``prefix`` the scheduler saw lost with their worker (it reschedules
    them: its ``suspicious`` count)."""
    from distributed import Client

    def count(dask_scheduler) -> int:
        p = dask_scheduler.task_prefixes.get(prefix)
        return 0 if p is None else p.suspicious

    with Client(address, timeout=f"{CONNECT_S}s", set_as_default=False) as client:
        return client.run_on_scheduler(count)


def run_killing_a_worker(cluster, argv: list[str], module: str, steps: tuple[str, ...],
                         flag: Path) -> int:  # fmt: skip
    """``main(argv)`` in a thread; its first worker holds the first task it gets (the task's
    ``steps``, functions of ``module`` it calls, replaced on that worker by a wait that names
    the moment in ``flag``) and is SIGKILLed then, so it dies holding a task however fast the
    tasks are; the other worker finishes. Returns main's exit status; a dead worker is
    replaced afterwards (for the other tests)."""
    from distributed import Client

    status: dict = {}

    def client_run():
        try:
            status["rc"] = main(argv)
        except BaseException as exc:  # reported below
            status["error"] = exc

    def hold(module_name, names, flag_path):  # pickled by value: run on the victim
        import importlib as importlib_
        import pathlib
        import time as time_

        def held(*args, **kwargs):
            pathlib.Path(flag_path).write_text("held")
            while True:
                time_.sleep(0.05)

        target = importlib_.import_module(module_name)
        for name in names:
            setattr(target, name, held)

    thread = threading.Thread(target=client_run, daemon=True)
    try:
        with Client(cluster.address, timeout=f"{CONNECT_S}s", set_as_default=False) as client:
            victim = next(a for a, w in client.scheduler_info(n_workers=-1)["workers"].items()
                          if w["name"] == cluster.names[0])  # fmt: skip
            client.run(hold, module, steps, str(flag), workers=[victim])
            thread.start()
            wait_for(flag.exists, "w0 holding a task")
            cluster.kill_worker(0)
            thread.join(WAIT_S)
        assert not thread.is_alive(), "the study did not finish"
        assert "error" not in status, status
        return status["rc"]
    finally:
        cluster.replace_dead_workers()


def test_killed_worker_still_gives_the_serial_tables(cluster, serial_workspace, tmp_path):
    """SIGKILL of a worker while it holds a batch: the scheduler runs its tasks on the other
    worker (counted as suspicious) and the tables are those of the serial run."""
    serial = serial_workspace
    out = tmp_path / "ws"
    before = suspicious(cluster.address, "ikopt_run_batch_task")
    argv = ["workspace", str(serial["ws_config"]), "--out", str(out), "--scheduler",
            cluster.address]  # fmt: skip
    steps = ("line_tasks",)
    assert run_killing_a_worker(cluster, argv, "ikopt.studies.workspace", steps,
                                tmp_path / "held") == 0  # fmt: skip
    assert suspicious(cluster.address, "ikopt_run_batch_task") > before
    assert_same_tables(out, serial["ws"], WORKSPACE_TABLES)


def test_killed_worker_still_gives_the_serial_campaign(cluster, serial_campaign, tmp_path):
    """SIGKILL of a worker while it holds a campaign task (a local method's batch or the
    global solve): rescheduled on the other worker, the serial run's records and tables."""
    serial = serial_campaign
    out = tmp_path / "cam"
    before = suspicious(cluster.address, "ikopt_run_campaign_task")
    argv = ["campaign", str(serial["cam_config"]), "--out", str(out), "--scheduler",
            cluster.address]  # fmt: skip
    steps = ("run_method", "solve_feasibility", "solve_global")
    assert run_killing_a_worker(cluster, argv, "ikopt.studies.campaign", steps,
                                tmp_path / "held") == 0  # fmt: skip
    assert suspicious(cluster.address, "ikopt_run_campaign_task") > before
    assert_same_tables(out, serial["cam"], CAMPAIGN_TABLES)


def test_context_lost_with_its_only_worker_is_scattered_again(cluster, tmp_path, caplog):
    """The context held by one worker only (as after a worker joined late) and that worker
    SIGKILLed by its first task: the scheduler forgets the context and cancels every task;
    the executor scatters it again and the study still returns every task's value, once."""
    from ikopt.execution.dask_executor import DaskExecutor

    marker = tmp_path / "killed"
    victim_name = cluster.names[0]

    def task(context, item):  # pickled by value: the workers cannot import the tests
        import os as os_
        import signal as signal_
        from pathlib import Path as Path_

        from distributed import get_worker

        if get_worker().name == victim_name and not Path_(context["marker"]).exists():
            Path_(context["marker"]).write_text("x")
            os_.kill(os_.getpid(), signal_.SIGKILL)
        return context["scale"] * item

    class OneHolder(DaskExecutor):
        """The first scatter on the victim only; later ones as usual."""

        shares = 0

        def _share(self, context):
            self.shares += 1
            if self.shares > 1:
                return super()._share(context)
            info = self.client.scheduler_info(n_workers=-1)["workers"]
            victim = next(a for a, w in info.items() if w["name"] == victim_name)
            return self.client.scatter([context], workers=[victim], hash=False)[0]

    executor = OneHolder(cluster.address)
    items = {f"t{k}": k for k in range(6)}
    try:
        with caplog.at_level("WARNING", logger="ikopt.execution.dask_executor"):
            got = list(executor.run(task, {"marker": str(marker), "scale": 3}, items))
    finally:
        executor.close()
        cluster.replace_dead_workers()
    assert marker.exists(), "the victim never ran a task"
    assert sorted(k for k, _ in got) == sorted(items)  # every task once
    assert dict(got) == {k: 3 * v for k, v in items.items()}
    assert executor.shares == 2
    assert "scattered again" in caplog.text


#: ``ikopt`` ARGS held after its first stored record: the record store's second write names
#: the moment in the flag file and waits for the signal, so the signal lands mid-run, after
#: exactly one record, however fast or slow the tasks are.
HOLD_AFTER_FIRST_RECORD = """
import sys, time
from pathlib import Path
from ikopt.execution.store import RecordStore
flag, write, written = Path(sys.argv[1]), RecordStore.write, []
def held(self, key, value):
    if written:
        flag.write_text("1")
        while True:
            time.sleep(0.05)
    write(self, key, value)
    written.append(key)
RecordStore.write = held
from ikopt.cli import main
sys.exit(main(sys.argv[2:]))
"""


def interrupt_client(args: list[str], flag: Path) -> tuple[int, bytes]:
    """Start ``ikopt`` ARGS as a client process, SIGINT it once it holds after its first
    finished record (:data:`HOLD_AFTER_FIRST_RECORD`); its exit status and stderr."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", HOLD_AFTER_FIRST_RECORD, str(flag), *args],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=default_signals)  # fmt: skip
    try:
        wait_for(lambda: flag.exists() or proc.poll() is not None, "the hold after a record")
        assert proc.poll() is None, proc.communicate()[1].decode()[-2000:]
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=WAIT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(WAIT_S)
    return proc.returncode, err


def test_interrupted_client_resumes_only_the_unfinished_tasks(
    cluster, serial_workspace, tmp_path, capsys
):
    """SIGINT to a client process after its first record: it exits 130 leaving only whole
    records (no temporary file, no tables); --resume computes exactly the missing tasks and
    gives the serial tables."""
    serial = serial_workspace
    out = tmp_path / "ws"
    args = ["workspace", str(serial["ws_config"]), "--out", str(out), "--scheduler",
            cluster.address]  # fmt: skip
    code, err = interrupt_client(args, tmp_path / "held")
    assert code == 130, err.decode()[-2000:]
    assert records(out) == 1
    assert not [p for p in (out / "tasks").iterdir() if p.name.startswith(".")]
    assert not (out / "lines.csv").exists()
    capsys.readouterr()
    assert main([*args, "--resume"]) == 0
    assert "tasks: 12 total, 1 from an earlier run, 11 computed" in capsys.readouterr().out
    assert_same_tables(out, serial["ws"], WORKSPACE_TABLES)


#: IBGKP's multi-start on the quick start (validation line, 48 starts: 47 tasks after the timed
#: first one): objectives agree to this relative tolerance (the same Ipopt solves from the same
#: guesses; measured identical).
IBGKP_RTOL = 1e-12


def multi_start_tasks(address: str) -> int:
    """How many multi-start tasks (task prefix ``ikopt_solve_guess``) the scheduler has seen
    finish (its count of transitions to memory)."""
    from distributed import Client

    def count(dask_scheduler) -> int:
        prefix = dask_scheduler.task_prefixes.get("ikopt_solve_guess")
        return 0 if prefix is None else prefix.state_counts["memory"]

    with Client(address, timeout=f"{CONNECT_S}s", set_as_default=False) as client:
        return client.run_on_scheduler(count)


def optima(out: Path) -> dict:
    """result.json's first-level objectives and final optima (objective, start [rad])."""
    doc = json.loads((out / "result.json").read_text(encoding="utf-8"))
    d = doc["details"]
    return {"first": d["first_level_objectives"], "executor": d["multi_start_executor"],
            "final": [(o["objective"], o["start_configuration"]) for o in d["optima"]]}  # fmt: skip


def test_ibgkp_multi_start_on_dask_finds_the_local_optima(cluster, tmp_path):
    """ikopt run --scheduler: the 47 multi-start solves run on the cluster (counted by the
    scheduler) and give the first-level objectives and final optima of the local run."""
    doc = yaml.safe_load((CONFIGS / "quickstart.yaml").read_text(encoding="utf-8"))
    doc["problem"] = str((CONFIGS / doc["problem"]).resolve())
    patient = write(tmp_path / "quickstart.yaml", {**doc, "executor": {"timeout": CONNECT_S}})
    flags = ["--no-figures", "--no-view"]
    assert main(["run", str(CONFIGS / "quickstart.yaml"), "--out", str(tmp_path / "local"),
                 *flags]) == 0  # fmt: skip
    before = multi_start_tasks(cluster.address)
    assert main(["run", str(patient), "--out", str(tmp_path / "dask"), *flags, "--scheduler",
                 cluster.address]) == 0  # fmt: skip
    assert multi_start_tasks(cluster.address) - before == 47
    local, dask = optima(tmp_path / "local"), optima(tmp_path / "dask")
    assert dask["executor"]["kind"] == "dask" and local["executor"]["kind"] == "local"
    assert len(dask["first"]) == len(local["first"]) > 0
    assert dask["first"] == pytest.approx(local["first"], rel=IBGKP_RTOL)
    assert len(dask["final"]) == len(local["final"])
    for (fd, qd), (fl, ql) in zip(dask["final"], local["final"]):
        assert fd == pytest.approx(fl, rel=IBGKP_RTOL)
        assert qd == pytest.approx(ql, abs=1e-9)
