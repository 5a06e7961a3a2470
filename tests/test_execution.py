"""ikopt.execution without a cluster: task seeds, executors against the serial reference, the
record store (atomic records, resume, refused resume, interruption), bad executor specs and a
run config's executor (IBGKP's multi-start)."""

from __future__ import annotations

import hashlib
import pickle

import numpy as np
import pytest
import yaml

from ikopt.cli import main
from ikopt.config import load_run
from ikopt.execution import (
    ExecutionError,
    ExecutorKind,
    ExecutorSpec,
    InProcessExecutor,
    ProcessExecutor,
    RecordStore,
    make_executor,
    run_tasks,
    task_seed,
)
from tests.dask_cluster import free_port
from tests.helpers import PROBLEMS

KEYS = [f"task_{k:03d}" for k in range(12)]


def draw(context: dict, item: tuple[str, int]) -> np.ndarray:
    """A task: ``context['n']`` normal draws seeded from the task's key."""
    key, seed = item
    return np.random.default_rng(task_seed(seed, key)).normal(size=context["n"])


def items(seed: int = 7) -> dict:
    return {k: (k, seed) for k in KEYS}


def test_task_seed_is_sha256_of_seed_and_key():
    """The seed is the first 8 bytes of SHA-256("seed/key") (little endian) shifted right by
    one: recomputed here with hashlib, different for another key or base seed."""
    digest = hashlib.sha256(b"3/global_0001_line").digest()
    assert task_seed(3, "global_0001_line") == int.from_bytes(digest[:8], "little") >> 1
    assert task_seed(3, "global_0002_line") != task_seed(3, "global_0001_line")
    assert task_seed(4, "global_0001_line") != task_seed(3, "global_0001_line")


def test_processes_give_the_serial_values():
    """Two forked processes (results in any order) return exactly the in-process values."""
    serial = dict(InProcessExecutor().run(draw, {"n": 5}, items()))
    parallel = dict(ProcessExecutor(2).run(draw, {"n": 5}, items()))
    assert set(parallel) == set(KEYS)
    for k in KEYS:
        np.testing.assert_array_equal(parallel[k], serial[k])


def test_every_record_is_stored_and_read_back(tmp_path):
    """run_tasks writes one record per task and returns the stored values, in key order."""
    store = RecordStore.open(tmp_path, "campaign", "fp", KEYS, resume=False)
    ran = run_tasks(InProcessExecutor(), draw, {"n": 3}, items(), store)
    assert list(ran.values) == KEYS and store.done() == set(KEYS)
    assert ran.counts() == {"tasks": 12, "reused": 0, "computed": 12}
    for k in KEYS:
        with (tmp_path / "tasks" / f"{k}.pkl").open("rb") as stream:
            np.testing.assert_array_equal(pickle.load(stream), ran.values[k])


def test_resume_computes_only_the_missing_tasks(tmp_path):
    """With 3 records removed, a resumed run computes those 3 (counted by the task function's
    calls), its progress starts at the 9 finished ones, and it returns the same values as the
    complete run."""
    store = RecordStore.open(tmp_path, "campaign", "fp", KEYS, resume=False)
    first = run_tasks(InProcessExecutor(), draw, {"n": 3}, items(), store).values
    for k in KEYS[4:7]:
        (tmp_path / "tasks" / f"{k}.pkl").unlink()
    calls = []

    def counting(context, item):
        calls.append(item[0])
        return draw(context, item)

    store = RecordStore.open(tmp_path, "campaign", "fp", KEYS, resume=True)
    progress = []
    again = run_tasks(InProcessExecutor(), counting, {"n": 3}, items(), store,
                      lambda done, total: progress.append((done, total)))  # fmt: skip
    assert sorted(calls) == KEYS[4:7]
    assert progress == [(9, 12), (10, 12), (11, 12), (12, 12)]  # one bar over all tasks
    assert again.counts() == {"tasks": 12, "reused": 9, "computed": 3}
    for k in KEYS:
        np.testing.assert_array_equal(again.values[k], first[k])


def test_resume_refuses_the_records_of_other_inputs(tmp_path):
    """A store written under another fingerprint is not resumed (ExecutionError naming it)."""
    store = RecordStore.open(tmp_path, "campaign", "fp-a", KEYS, resume=False)
    run_tasks(InProcessExecutor(), draw, {"n": 3}, items(), store)
    with pytest.raises(ExecutionError, match="holds the records of other inputs"):
        RecordStore.open(tmp_path, "campaign", "fp-b", KEYS, resume=True)
    assert len(store.done()) == 12  # nothing removed


def test_a_fresh_run_starts_from_zero(tmp_path):
    """Without resume, the records of an earlier run are removed."""
    store = RecordStore.open(tmp_path, "campaign", "fp", KEYS, resume=False)
    run_tasks(InProcessExecutor(), draw, {"n": 3}, items(), store)
    assert RecordStore.open(tmp_path, "campaign", "fp", KEYS, resume=False).done() == set()


def test_interruption_keeps_the_finished_records_whole(tmp_path):
    """Ctrl-C (KeyboardInterrupt) in the 6th task: the 5 finished records are stored, each
    loads, and no temporary file is left."""

    def interrupted(context, item):
        if item[0] == KEYS[5]:
            raise KeyboardInterrupt
        return draw(context, item)

    store = RecordStore.open(tmp_path, "campaign", "fp", KEYS, resume=False)
    with pytest.raises(KeyboardInterrupt):
        run_tasks(InProcessExecutor(), interrupted, {"n": 3}, items(), store)
    assert store.done() == set(KEYS[:5])
    assert all(store.read(k).shape == (3,) for k in KEYS[:5])
    assert not list((tmp_path / "tasks").glob(".*"))


def test_a_failed_write_leaves_no_file(tmp_path):
    """A value that cannot be pickled leaves neither a record nor a temporary file."""
    store = RecordStore.open(tmp_path, "campaign", "fp", ["a"], resume=False)
    with pytest.raises((pickle.PicklingError, AttributeError, TypeError)):
        store.write("a", lambda: None)
    assert sorted(p.name for p in (tmp_path / "tasks").iterdir()) == ["manifest.json"]


@pytest.mark.parametrize("address", ["", "tcp://127.0.0.1", "tcp://127.0.0.1:0", "http://h:1"])
def test_bad_scheduler_addresses_are_refused(address):
    """A dask executor needs tcp://HOST:PORT with a port in 1..65535."""
    with pytest.raises(ExecutionError, match=r"executor\.address"):
        ExecutorSpec(ExecutorKind.DASK, address=address)


def test_an_unreachable_scheduler_is_one_error():
    """Nothing listening on the port: ExecutionError within the timeout."""
    spec = ExecutorSpec(ExecutorKind.DASK, address=f"tcp://127.0.0.1:{free_port()}", timeout=1.0)
    with pytest.raises(ExecutionError, match="no Dask scheduler reached within 1 s"):
        make_executor(spec)


def test_cli_refuses_a_dask_executor_without_address(tmp_path, capsys):
    """executor: {kind: dask} without an address: exit 2, one line naming the key; nothing
    written."""
    doc = {"configurations": {"1": [0.4021229176, -0.6236483796, 0]}, "start": [0.4678, 0.0],
           "methods": ["lsv"], "ki_method": "lsv", "directions": 4,
           "executor": {"kind": "dask"}}  # fmt: skip
    path = tmp_path / "ws.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    assert main(["workspace", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "executor.address = None" in err[0], err
    assert not (tmp_path / "out").exists()


def test_cli_refuses_a_bad_scheduler_option(tmp_path, capsys):
    """--scheduler with no port: exit 2, one line naming --scheduler."""
    doc = {"configurations": {"1": [0.4021229176, -0.6236483796, 0]}, "start": [0.4678, 0.0],
           "methods": ["lsv"], "ki_method": "lsv", "directions": 4}  # fmt: skip
    path = tmp_path / "ws.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    assert main(["workspace", str(path), "--scheduler", "tcp://127.0.0.1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "command line: --scheduler = 'tcp://127.0.0.1'" in err[0], err


def run_config(tmp_path, planner: dict, **extra) -> str:
    """A run config of the validation line with ``planner`` (and top-level ``extra`` keys)."""
    doc = {"problem": str(PROBLEMS / "validation_line.yaml"), "planner": planner, **extra}
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return str(path)


def test_run_config_executor_section_is_read(tmp_path):
    """executor: {kind: dask, address} in a run config: IBGKP's multi-start goes there, with
    the planner's processes; without the section the planner keeps its own processes."""
    address = "tcp://10.0.0.7:8786"
    cfg = load_run(run_config(tmp_path, {"kind": "ibgkp", "processes": 3},
                              executor={"kind": "dask", "address": address}))  # fmt: skip
    assert cfg.executor == ExecutorSpec(ExecutorKind.DASK, 3, address, 10.0)
    assert load_run(run_config(tmp_path, {"kind": "ibgkp"})).executor is None


def test_run_scheduler_option_overrides_the_config(tmp_path):
    """--scheduler ADDRESS (load_run's scheduler) makes the run's executor Dask there."""
    cfg = load_run(run_config(tmp_path, {"kind": "ibgkp"}, executor={"kind": "inprocess"}),
                   scheduler="tcp://127.0.0.1:8786")  # fmt: skip
    assert (cfg.executor.kind, cfg.executor.address) == (ExecutorKind.DASK, "tcp://127.0.0.1:8786")


def test_run_executor_for_a_planner_without_multi_start_is_refused(tmp_path, capsys):
    """A local planner has no tasks to distribute: exit 2, one line naming executor.kind;
    nothing written."""
    path = run_config(tmp_path, {"kind": "local", "method": "lsv"},
                      executor={"kind": "dask", "address": "tcp://127.0.0.1:8786"})  # fmt: skip
    assert main(["run", path, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "executor.kind = 'dask': planner local has no multi-start" in err[0]
    assert not (tmp_path / "out").exists()


def test_run_scheduler_for_a_planner_without_multi_start_is_refused(tmp_path, capsys):
    """--scheduler on a local-planner run: exit 2, one line naming --scheduler."""
    path = run_config(tmp_path, {"kind": "local", "method": "lsv"})
    assert main(["run", path, "--out", str(tmp_path / "out"), "--scheduler",
                 "tcp://127.0.0.1:8786"]) == 2  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "command line: --scheduler = 'tcp://127.0.0.1:8786'" in err[0], err
    assert not (tmp_path / "out").exists()
