"""A study run again WITHOUT ``--resume`` into its own earlier output, as a user does it: the
earlier output (its tables and its task records, ``tasks/``) stays byte for byte until the new
study has finished and replaces it whole; a rerun interrupted mid-way (Ctrl-C, SIGTERM) leaves
the earlier output byte-identical (SHA-256 of every file before and after) and nothing beside it.
"""

from __future__ import annotations

import pickle
import shutil
import signal
from pathlib import Path

import pytest
import yaml

from ikopt import files
from ikopt.cli import main
from ikopt.execution import RecordStore
from tests.helpers import PROBLEMS
from tests.test_output_safety import (
    WORKSPACE,
    interrupt_when_ready,
    messages,
    tree,
)

#: The smallest study of each kind (a few tasks each, seconds on one process, no figures).
STUDIES = {
    "workspace": WORKSPACE,
    "campaign": {
        "problems": [str(PROBLEMS / "chapter6" / "c4_line_7_8pi_010.yaml")],
        "baseline": "lsv", "methods": {"lsv": {"method": "lsv"}},
        "global_optimum": {"first_dt": 0.1, "final_dt": 0.05, "initial_configurations": 2,
                           "candidates": 8, "n_runs": 1, "max_optima": 1},
        "processes": 1, "output": {"figures": False},
    },
    "pareto": {
        "problem": str(PROBLEMS / "global" / "case_1b.yaml"),
        "objectives": ["kinetic_energy", "torque"], "points": 2, "method": "epsilon",
        "planner": {"first_dt": 0.1, "final_dt": 0.1, "initial_configurations": 2,
                    "n_runs": 1, "candidates": 8},
        "processes": 1, "seed": 0, "output": {"figures": False},
    },
}  # fmt: skip


def config(tmp_path: Path, kind: str, **changes) -> Path:
    path = tmp_path / "cfg" / f"{kind}.yaml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(yaml.safe_dump({**STUDIES[kind], **changes}), encoding="utf-8")
    return path


def study(kind: str, cfg: Path, out: Path, *extra: str) -> int:
    return main([kind, str(cfg), "--out", str(out), *extra])


@pytest.fixture(scope="module", params=sorted(STUDIES))
def finished(request, tmp_path_factory):
    """A finished study of each kind (run once): (kind, its output folder)."""
    kind = request.param
    base = tmp_path_factory.mktemp(kind)
    out = base / "out"
    assert study(kind, config(base, kind), out) == 0
    assert files.read_output(out).kind == kind and list((out / "tasks").glob("*.pkl"))
    return kind, out


@pytest.fixture
def earlier(finished, tmp_path, capsys):
    """A copy of the finished study in ``results/out`` (its config in ``cfg/``): (kind,
    config, out)."""
    kind, done = finished
    out = tmp_path / "results" / "out"
    shutil.copytree(done, out)
    capsys.readouterr()
    return kind, config(tmp_path, kind), out


def test_an_interrupted_rerun_leaves_the_earlier_output_byte_identical(
    earlier, monkeypatch, capsys
):
    """Ctrl-C after the rerun has finished a task: exit 130, the earlier output (tables and
    task records) byte for byte, no staging folder beside it; the new record was written, but
    not among the earlier ones."""
    kind, cfg, out = earlier
    before = tree(out.parent)
    homes = []
    real_write = RecordStore.write

    def write_then_interrupt(self, key, value):
        real_write(self, key, value)
        homes.append(self.folder.parent)
        raise KeyboardInterrupt

    monkeypatch.setattr(RecordStore, "write", write_then_interrupt)
    assert study(kind, cfg, out) == 130
    assert homes and homes[0] != out  # the new record went to a staging folder
    assert tree(out.parent) == before
    assert messages(capsys.readouterr().err)[-1].startswith("ikopt: interrupted (SIGINT)")


def test_a_finished_rerun_replaces_the_earlier_output_whole(earlier, capsys):
    """A rerun with other inputs (another seed or a line more) that finishes: the folder is the
    new study's (its manifest's fingerprint is the new one, every record is the new run's), and
    while it ran, the earlier folder was untouched."""
    kind, cfg, out = earlier
    old_manifest = (out / "tasks" / "manifest.json").read_bytes()
    before = tree(out)
    seen = []
    real_write = RecordStore.write

    def write(self, key, value):
        seen.append(tree(out))
        real_write(self, key, value)

    changed = {"workspace": {"max_duration": 0.2}, "campaign": {"seed": 1}, "pareto": {"seed": 1}}
    cfg = config(cfg.parent.parent, kind, **changed[kind])
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(RecordStore, "write", write)
        assert study(kind, cfg, out) == 0
    capsys.readouterr()
    assert seen and all(snapshot == before for snapshot in seen)
    assert (out / "tasks" / "manifest.json").read_bytes() != old_manifest
    assert files.read_output(out).kind == kind and not files.foreign_entries(out)
    assert [p.name for p in out.parent.iterdir()] == ["out"]  # no staging folder left


def test_resume_after_an_interrupted_rerun_continues_the_earlier_output(
    tmp_path, capsys, monkeypatch
):
    """The earlier output survives an interrupted rerun whole, so ``--resume`` afterwards finds
    every one of its records and computes nothing."""
    cfg = config(tmp_path, "workspace")
    out = tmp_path / "out"
    assert study("workspace", cfg, out) == 0
    records = {p.name: p.read_bytes() for p in (out / "tasks").glob("*.pkl")}
    with monkeypatch.context() as mp:
        mp.setattr(RecordStore, "write", lambda self, key, value: (_ for _ in ()).throw(
            KeyboardInterrupt))  # fmt: skip
        assert study("workspace", cfg, out) == 130
    capsys.readouterr()
    assert study("workspace", cfg, out, "--resume") == 0
    assert f"{len(records)} from an earlier run, 0 computed" in capsys.readouterr().out
    assert {p.name: p.read_bytes() for p in (out / "tasks").glob("*.pkl")} == records
    assert all(pickle.loads(b) is not None for b in records.values())


#: ``ikopt workspace`` held after its first task record (named in the flag file), so the
#: signal lands mid-study every time.
HOLD_RECORD = """
import sys, time
from pathlib import Path
from ikopt.execution import RecordStore
flag = Path(sys.argv[1])
real = RecordStore.write
def hold(self, key, value):
    real(self, key, value)
    tmp = flag.with_suffix(".tmp")
    tmp.write_text(str(self.path(key)))
    tmp.replace(flag)  # whole when it appears
    while True:
        time.sleep(0.05)
RecordStore.write = hold
from ikopt.cli import main
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_mid_rerun_leaves_the_earlier_study_byte_identical(tmp_path, capsys, sig):
    """``kill`` (or Ctrl-C) of a rerun after its first new record: exit 128 + the signal, one
    line, the earlier study byte for byte and no staging folder left beside it."""
    cfg = config(tmp_path, "workspace")
    out = tmp_path / "results" / "out"
    assert study("workspace", cfg, out) == 0
    capsys.readouterr()
    before = tree(out.parent)
    flag = tmp_path / "record.txt"

    def staged():
        record = Path(flag.read_text())
        assert record.is_file() and out not in record.parents  # staged, not in the old study

    status, err = interrupt_when_ready(HOLD_RECORD, flag, ["workspace", str(cfg), "--out", str(out)],
                                       tmp_path, "the first task record", sig, staged)  # fmt: skip
    record = Path(flag.read_text())
    assert status == 128 + sig, err
    assert messages(err) == [f"ikopt: interrupted ({signal.Signals(sig).name}): no "
                                      "output replaced, the staging folder removed"]  # fmt: skip
    assert tree(out.parent) == before
    assert not record.exists()


def test_an_unreachable_scheduler_leaves_no_folder_behind(tmp_path, capsys):
    """``ikopt workspace --scheduler`` at a server that never answers: exit 2, one line naming
    the address, and no output folder made (it used to be left holding an empty task manifest).
    """
    from tests.test_bounded_input import _serve

    cfg = config(tmp_path, "workspace", executor={"timeout": 1.0})
    out = tmp_path / "results" / "out"
    address, close = _serve(None)
    try:
        code = study("workspace", cfg, out, "--scheduler", address)
    finally:
        close()
    assert code == 2
    lines = messages(capsys.readouterr().err)
    assert len(lines) == 1 and lines[0].startswith("ikopt: error: ") and address in lines[0]
    assert not out.parent.exists()
