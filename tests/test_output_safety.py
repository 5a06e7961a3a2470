"""Output safety as a user trips over it: ``--out`` onto a folder of user files, onto a regular
file, onto the config's own folder, an export into a result folder, ``--resume`` onto another
kind of folder: every byte of the tree unchanged (SHA-256 of every file, before and after) and
exit status 2 with one line. SIGTERM or SIGHUP mid-write: the old result byte-identical, no
staging folder left, exit status 128 + the signal. File-system errors (a full disk, a path
under a file) are one line naming the path; an unusable cache folder is a warning; a corrupt
task record is named and computed again."""

from __future__ import annotations

import errno
import hashlib
import json
import logging
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

from ikopt import files
from ikopt.cli import main
from ikopt.errors import OutputError
from ikopt.execution import ExecutionError, InProcessExecutor, RecordStore, run_tasks
from tests.helpers import CONFIGS, PROBLEMS

ROOT = Path(__file__).resolve().parents[1]
REPLAY_CSV = CONFIGS / "data" / "quickstart_lsv.csv"
#: Generous deadline [s] for a subprocess to reach a condition or to exit (never a fixed sleep).
DEADLINE_S = 180.0


def tree(root: Path) -> dict[str, str]:
    """Every entry under ``root``: a file's SHA-256, a folder's or a link's kind (and target)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            rel = str(p.relative_to(root))
            if p.is_symlink():
                out[rel] = f"link {os.readlink(p)}"
            elif p.is_dir():
                out[rel] = "dir"
            else:
                out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def replay_config(folder: Path, name: str = "replay.yaml") -> Path:
    """A run config replaying a stored trajectory on the validation line (no optimisation)."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    doc = {"problem": str(PROBLEMS / "validation_line.yaml"),
           "planner": {"kind": "replay", "trajectory": str(REPLAY_CSV)},
           "output": {"figures": False}}  # fmt: skip
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


def user_folder(path: Path) -> Path:
    """A folder of a user's files (a thesis, a sub-folder of data)."""
    (path / "data").mkdir(parents=True)
    (path / "thesis.tex").write_text("\\documentclass{book}\n", encoding="utf-8")
    (path / "data" / "measurements.csv").write_text("t,q\n0,1\n", encoding="utf-8")
    return path


def run(out: Path, config: Path, *extra: str) -> int:
    return main(["run", str(config), "--out", str(out), "--no-view", *extra])


#: A progress line of ikopt's off a terminal ("replay: 1/1 done (100%) in 0.0 s"): the work
#: the command did before it failed, not a message about the failure.
PROGRESS = re.compile(r"^[\w-]+: \d+/\d+ done \(\d+%\) in [\d.]+ s$")


def messages(err: str) -> list[str]:
    """stderr's lines but the progress lines."""
    return [line for line in err.strip().splitlines() if not PROGRESS.match(line)]


def one_error_line(err: str, *needles: str) -> None:
    lines = messages(err)
    assert len(lines) == 1 and lines[0].startswith("ikopt: error: "), err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


@pytest.fixture
def config(tmp_path) -> Path:
    return replay_config(tmp_path / "configs")


# -- --out onto what ikopt did not write -----------------------------------------------------
@pytest.mark.parametrize("overwrite", [False, True], ids=["plain", "overwrite"])
def test_out_onto_a_regular_file_is_refused(tmp_path, config, capsys, overwrite):
    """A regular file at --out stays byte for byte, nothing is made beside it, even with
    --overwrite (ikopt never replaces a file)."""
    target = tmp_path / "notes.txt"
    target.write_text("my notes\n", encoding="utf-8")
    before = tree(tmp_path)
    assert run(target, config, *(["--overwrite"] if overwrite else [])) == 2
    one_error_line(capsys.readouterr().err, str(target), "is a file")
    assert tree(tmp_path) == before


def test_out_onto_a_folder_of_user_files_is_refused(tmp_path, config, capsys):
    """A folder holding a user's files is not replaced: exit 2, one line naming it and what it
    holds, every byte unchanged."""
    target = user_folder(tmp_path / "thesis")
    before = tree(tmp_path)
    assert run(target, config) == 2
    one_error_line(capsys.readouterr().err, str(target), "not an ikopt output", "thesis.tex")
    assert tree(tmp_path) == before


@pytest.mark.parametrize("overwrite", [False, True], ids=["plain", "overwrite"])
def test_out_onto_the_configs_own_folder_is_refused(tmp_path, config, capsys, overwrite):
    """The folder holding the config being run is never replaced, even with --overwrite."""
    before = tree(tmp_path)
    assert run(config.parent, config, *(["--overwrite"] if overwrite else [])) == 2
    one_error_line(capsys.readouterr().err, str(config.parent), "an input of this command")
    assert tree(tmp_path) == before


def test_out_onto_the_working_folder_is_refused_even_with_overwrite(tmp_path, config, capsys,
                                                                     monkeypatch):  # fmt: skip
    work = user_folder(tmp_path / "work")
    monkeypatch.chdir(work)
    before = tree(tmp_path)
    assert run(Path("."), config, "--overwrite") == 2
    one_error_line(capsys.readouterr().err, "the working folder")
    assert tree(tmp_path) == before


def test_overwrite_replaces_a_folder_of_user_files(tmp_path, config):
    """--overwrite: the folder is replaced by the result (what the option is for)."""
    target = user_folder(tmp_path / "scratch")
    assert run(target, config, "--overwrite") == 0
    assert not (target / "thesis.tex").exists()
    assert (target / "result.json").is_file()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_a_symbolic_link_at_out_is_refused(tmp_path, config, capsys):
    real = user_folder(tmp_path / "real")
    (tmp_path / "link").symlink_to(real)
    before = tree(tmp_path)
    assert run(tmp_path / "link", config, "--overwrite") == 2
    one_error_line(capsys.readouterr().err, "symbolic link")
    assert tree(tmp_path) == before


def test_out_under_a_regular_file_is_one_line(tmp_path, config, capsys):
    """--out FILE/sub (a folder that cannot be made): one line naming the file, exit 2."""
    (tmp_path / "plain").write_text("x", encoding="utf-8")
    before = tree(tmp_path)
    assert run(tmp_path / "plain" / "sub", config) == 2
    one_error_line(capsys.readouterr().err, str(tmp_path / "plain"), "is a file")
    assert tree(tmp_path) == before


# -- an older output of the same kind --------------------------------------------------------
def test_an_older_result_is_replaced_and_marked(tmp_path, config):
    out = tmp_path / "res"
    assert run(out, config) == 0
    marker = json.loads((out / files.MARKER).read_text(encoding="utf-8"))
    assert marker["kind"] == "run" and "result.json" in marker["entries"]
    (out / "result.json").write_text("{}", encoding="utf-8")  # ikopt's own file, changed
    assert run(out, config) == 0
    assert json.loads((out / "result.json").read_text(encoding="utf-8"))["planner"] == "replay"


def test_an_older_result_holding_a_user_file_is_refused(tmp_path, config, capsys):
    """A user's file added to an older result would go with it: refused, naming the file."""
    out = tmp_path / "res"
    assert run(out, config) == 0
    capsys.readouterr()  # the setup's own output (its progress lines)
    (out / "my_analysis.py").write_text("print(1)\n", encoding="utf-8")
    before = tree(tmp_path)
    assert run(out, config) == 2
    one_error_line(capsys.readouterr().err, str(out), "my_analysis.py")
    assert tree(tmp_path) == before


def test_a_result_written_before_markers_is_still_replaced(tmp_path, config):
    """A result folder of an earlier ikopt (no marker, only the files a run writes)."""
    out = tmp_path / "res"
    assert run(out, config) == 0
    (out / files.MARKER).unlink()
    assert files.read_output(out).kind == "run"
    assert run(out, config) == 0
    assert (out / files.MARKER).is_file()


def test_another_kind_of_output_is_refused(tmp_path, config, capsys):
    """A run onto an export's folder (another kind): refused without --overwrite."""
    out = tmp_path / "res"
    assert run(out, config) == 0
    capsys.readouterr()  # the setup's own output (its progress lines)
    assert main(["export", str(out), "--rate", "50", "--out", str(tmp_path / "exp")]) == 0
    capsys.readouterr()  # the setup's own output (its progress lines)
    capsys.readouterr()
    before = tree(tmp_path)
    assert run(tmp_path / "exp", config) == 2
    one_error_line(capsys.readouterr().err, "an ikopt export output, not a run one")
    assert tree(tmp_path) == before


# -- export ----------------------------------------------------------------------------------
@pytest.fixture
def result(tmp_path, config) -> Path:
    out = tmp_path / "res"
    assert run(out, config) == 0
    return out


@pytest.mark.parametrize("where", [".", "trajectory.csv", "..", "tasks_like"],
                         ids=["the-result", "its-csv", "its-parent", "a-new-sub-sub"])  # fmt: skip
@pytest.mark.parametrize("overwrite", [False, True], ids=["plain", "overwrite"])
def test_export_into_the_result_folder_is_refused(tmp_path, result, capsys, where, overwrite):
    """``ikopt export RESULT --out RESULT`` (or its trajectory.csv, or the folder holding it)
    never touches the result's files, even with --overwrite."""
    target = result / where if where != "tasks_like" else result / "new" / "deeper"
    if where == "tasks_like":  # a folder two levels into the result: mixing into its files
        overwrite = False
    capsys.readouterr()
    before = tree(tmp_path)
    argv = ["export", str(result), "--rate", "50", "--out", str(target)]
    assert main(argv + (["--overwrite"] if overwrite else [])) == 2
    one_error_line(capsys.readouterr().err)
    assert tree(tmp_path) == before


def test_export_goes_into_its_own_subfolder_and_replaces_only_itself(tmp_path, result):
    """The default export folder inside the result; a second export replaces only it; the
    result's own files stay byte for byte."""
    own = {k: v for k, v in tree(result).items()}
    assert main(["export", str(result), "--rate", "50"]) == 0
    assert main(["export", str(result), "--rate", "50"]) == 0
    now = tree(result)
    assert {k: now[k] for k in own} == own
    sub = result / "export_50hz_optimum1"
    assert files.read_output(sub).kind == "export"
    assert sorted(p.name for p in sub.iterdir()) == sorted(
        [files.MARKER, "trajectory.csv", "joint_trajectory.json", "report.json"]
    )


# -- resume ----------------------------------------------------------------------------------
WORKSPACE = {"robot": "planar3r", "start": [0.4678, 0.0],
             "configurations": {"1": [0.4021229176, -0.6236483796, 0]}, "methods": ["lmke"],
             "ki_method": "lmke", "directions": 4, "max_duration": 0.1, "log_every": 10,
             "lines_per_batch": 2, "processes": 1, "output": {"figures": False}}  # fmt: skip


@pytest.mark.parametrize("kind", ["run-result", "user-files"])
def test_resume_onto_another_kind_of_folder_is_refused(tmp_path, result, capsys, kind):
    """``ikopt workspace --resume --out`` onto a run result (or a user's folder): exit 2, one
    line naming the folder, the folder byte for byte (its result is not deleted)."""
    cfg = tmp_path / "cfg" / "ws.yaml"
    cfg.parent.mkdir()
    cfg.write_text(yaml.safe_dump(WORKSPACE), encoding="utf-8")
    target = result if kind == "run-result" else user_folder(tmp_path / "mine")
    capsys.readouterr()
    before = tree(tmp_path)
    assert main(["workspace", str(cfg), "--out", str(target), "--resume"]) == 2
    one_error_line(capsys.readouterr().err, str(target))
    assert tree(tmp_path) == before


# -- signals ---------------------------------------------------------------------------------
#: ``ikopt run`` held inside its staging folder (the 3-D view's write waits for a signal, after
#: naming the staging folder in the flag file), so the signal lands mid-write every time.
HOLD = """
import sys, time
from pathlib import Path
import ikopt.report.view as view
flag = Path(sys.argv[1])
def hold(staging, *args, **kwargs):
    tmp = flag.with_suffix(".tmp")
    tmp.write_text(str(staging))
    tmp.replace(flag)  # whole when it appears: never read half-written
    while True:
        time.sleep(0.05)
view.write_view = hold
from ikopt.cli import main
sys.exit(main(sys.argv[2:]))
"""


def default_signals() -> None:
    """In a child before exec: SIGINT, SIGTERM and SIGHUP at their defaults, as from a
    terminal (a test run started in the background or under nohup ignores some, and ikopt
    keeps a signal its caller ignores)."""
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_DFL)


def wait_for(condition, proc: subprocess.Popen, what: str) -> None:
    deadline = time.monotonic() + DEADLINE_S
    while not condition():
        if proc.poll() is not None:
            raise AssertionError(f"exited ({proc.returncode}) before {what}: "
                                 f"{proc.stderr.read().decode()[-2000:]}")  # fmt: skip
        if time.monotonic() > deadline:
            raise TimeoutError(f"{what} not within {DEADLINE_S} s")
        time.sleep(0.05)


def interrupt_when_ready(hold: str, flag: Path, argv: list, cwd: Path, what: str, sig,
                         check=lambda: None) -> tuple[int, str]:
    """``ikopt ARGV`` run under the hold script ``hold`` (it writes ``flag`` at the moment to
    interrupt, then waits), ``check()`` once the flag is there, then ``sig`` sent: the exit
    status and the standard error."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-c", hold, str(flag), *argv], cwd=cwd, env=env,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=default_signals,
    )  # fmt: skip
    try:
        wait_for(flag.exists, proc, what)
        check()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=DEADLINE_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, err.decode()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_signal_mid_write_keeps_the_old_result(tmp_path, config, sig):
    """SIGTERM (or SIGHUP) while the result is being written: exit 128 + the signal's number,
    one line naming the signal, the old result byte-identical, no staging folder left."""
    out = tmp_path / "results" / "res"
    assert run(out, config) == 0
    before = tree(tmp_path / "results")
    flag = tmp_path / "staging.txt"

    def staged():
        staging = Path(flag.read_text())
        assert staging.is_dir() and staging.parent == out.parent

    status, err = interrupt_when_ready(HOLD, flag, ["run", str(config), "--out", str(out)],
                                       tmp_path, "the staging folder", sig, staged)  # fmt: skip
    staging = Path(flag.read_text())
    assert status == 128 + sig, err
    lines = messages(err)
    assert lines == [f"ikopt: interrupted ({signal.Signals(sig).name}): no output replaced, "
                     "the staging folder removed"]  # fmt: skip
    assert tree(tmp_path / "results") == before
    assert not staging.exists()


def test_stale_staging_folders_of_a_dead_process_are_removed(tmp_path, config):
    """The next run into the same parent removes ikopt's staging folders whose process is gone
    (recognised by name and marker); a user's hidden folder and a live process's staging stay."""
    parent = tmp_path / "results"
    parent.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = parent / f".old.ikopt-staging-{dead.pid}-abc123"
    stale.mkdir()
    files.write_marker(stale, "run", [], partial=True)
    (stale / "result.json").write_text("{}", encoding="utf-8")
    live = parent / f".other.ikopt-staging-{os.getpid()}-xyz789"
    live.mkdir()
    files.write_marker(live, "run", [], partial=True)
    mine = parent / f".backup.ikopt-staging-{dead.pid}-mine"  # no marker: not ikopt's
    mine.mkdir()
    (mine / "keep.txt").write_text("keep", encoding="utf-8")
    assert run(parent / "res", config) == 0
    assert not stale.exists()
    assert live.is_dir() and (mine / "keep.txt").read_text(encoding="utf-8") == "keep"


def test_an_output_moved_aside_by_a_killed_swap_is_put_back(tmp_path):
    """A process killed between the swap's two renames: the output it moved aside returns."""
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    aside = tmp_path / f".res.ikopt-old-{dead.pid}-abc123"
    aside.mkdir()
    files.write_marker(aside, "run", ["result.json"])
    (aside / "result.json").write_text("{}", encoding="utf-8")
    files.remove_leftovers(tmp_path)
    assert (tmp_path / "res" / "result.json").read_text(encoding="utf-8") == "{}"
    assert not aside.exists()


# -- file-system errors ----------------------------------------------------------------------
def test_a_full_disk_is_one_line_and_keeps_the_old_result(tmp_path, config, capsys, monkeypatch):
    """ENOSPC while writing the result (simulated in-process: root ignores permissions):
    exit 2, one line naming the output, the old result byte-identical, no staging left."""
    out = tmp_path / "res"
    assert run(out, config) == 0
    capsys.readouterr()  # the setup's own output (its progress lines)
    before = tree(tmp_path)
    capsys.readouterr()

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("ikopt.planners.storage.np.savez", full)
    assert run(out, config) == 2
    one_error_line(capsys.readouterr().err, str(out), "No space left on device")
    assert tree(tmp_path) == before


def test_an_unusable_cache_folder_is_a_warning_and_runs_uncached(tmp_path, monkeypatch, caplog):
    """IKOPT_CACHE_DIR under a regular file: one warning naming it, the function uncompiled."""
    from ikopt.model import cache

    (tmp_path / "plain").write_text("x", encoding="utf-8")
    folder = tmp_path / "plain" / "cache"
    monkeypatch.setenv("IKOPT_CACHE_DIR", str(folder))
    x = ca.SX.sym("x")
    fn = ca.Function("square", [x], [x * x])
    with caplog.at_level(logging.WARNING, logger="ikopt.model.cache"):
        assert cache.compiled(fn) is fn
        assert cache.compiled(fn) is fn
    warnings = [r.getMessage() for r in caplog.records]
    assert len(warnings) == 1 and str(folder) in warnings[0], warnings
    assert "without the cache" in warnings[0]


def draw(context, item):
    return np.full(3, float(item))


def test_a_corrupt_record_is_named_and_computed_again(tmp_path, caplog):
    """A truncated task record: a warning naming its file, that task computed again (counted),
    the others reused."""
    keys = [f"k{i}" for i in range(4)]
    items = {k: i for i, k in enumerate(keys)}
    store = RecordStore.open(tmp_path / "out", "campaign", "fp", keys, resume=False)
    run_tasks(InProcessExecutor(), draw, None, items, store)
    bad = store.path("k2")
    bad.write_bytes(bad.read_bytes()[:5])
    calls = []

    def counting(context, item):
        calls.append(item)
        return draw(context, item)

    store = RecordStore.open(tmp_path / "out", "campaign", "fp", keys, resume=True)
    with caplog.at_level(logging.WARNING, logger="ikopt.execution.store"):
        again = run_tasks(InProcessExecutor(), counting, None, items, store)
    assert calls == [2]
    assert again.counts() == {"tasks": 4, "reused": 3, "computed": 1}
    np.testing.assert_array_equal(again.values["k2"], np.full(3, 2.0))
    assert str(bad) in caplog.text and "computed again" in caplog.text


def test_a_corrupt_manifest_is_refused_with_the_way_out(tmp_path):
    keys = ["a", "b"]
    store = RecordStore.open(tmp_path / "out", "campaign", "fp", keys, resume=False)
    (store.folder / "manifest.json").write_text("{not json", encoding="utf-8")
    with pytest.raises(ExecutionError, match=r"manifest\.json.*run without --resume"):
        RecordStore.open(tmp_path / "out", "campaign", "fp", keys, resume=True)


def test_the_python_api_refuses_a_user_folder(tmp_path):
    """Result.save onto a folder of user files raises OutputError; overwrite=True replaces it."""
    from ikopt.planners.storage import write_result_folder

    target = user_folder(tmp_path / "mine")
    before = tree(tmp_path)
    with pytest.raises(OutputError, match="not an ikopt output"):
        write_result_folder(target, None, None, {})
    assert tree(tmp_path) == before


def test_a_signal_during_the_swap_is_delivered_after_it():
    """SIGTERM between the swap's two renames waits until both are done, then reaches the
    handler that was in place."""
    got = []

    def handler(signum, frame):
        got.append(signum)
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, handler)
    try:
        with pytest.raises(KeyboardInterrupt), files._signals_held():
            signal.raise_signal(signal.SIGTERM)  # to this thread, at once (not another's)
            inside = list(got)
    finally:
        signal.signal(signal.SIGTERM, old)
    assert inside == [] and got == [signal.SIGTERM]


def test_a_study_with_overwrite_keeps_its_records_out_of_the_replaced_folder(tmp_path, capsys):
    """``ikopt workspace --out USER_FOLDER --overwrite``: the records are kept in a staging
    folder (never written among the user's files), the folder is replaced whole at the end,
    and no hidden folder is left beside it."""
    cfg = tmp_path / "cfg" / "ws.yaml"
    cfg.parent.mkdir()
    cfg.write_text(yaml.safe_dump(WORKSPACE), encoding="utf-8")
    target = user_folder(tmp_path / "scratch")
    before = tree(target)
    seen = []
    real_write = RecordStore.write

    def write(self, key, value):
        seen.append((self.folder.parent, tree(target)))
        real_write(self, key, value)

    RecordStore.write = write
    try:
        assert main(["workspace", str(cfg), "--out", str(target), "--overwrite"]) == 0
        capsys.readouterr()  # the setup's own output (its progress lines)
    finally:
        RecordStore.write = real_write
    assert seen and all(home != target for home, _ in seen)
    assert all(snapshot == before for _, snapshot in seen)  # the user's files untouched
    assert not (target / "thesis.tex").exists() and (target / "lines.csv").is_file()
    assert files.read_output(target).kind == "workspace"
    assert len(list((target / "tasks").glob("*.pkl"))) == 2
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_inside_a_solver_call_is_an_interruption(monkeypatch, capsys, sig):
    """A signal that reaches the handler inside a C call (CasADi's Ipopt re-raises it as a
    SystemError) is still reported as the interruption: one line, 128 + the signal."""
    import ikopt.cli as cli

    def solving(args):
        try:
            signal.raise_signal(sig)
        except KeyboardInterrupt as exc:  # what the C extension turns it into
            raise SystemError("returned a result with an exception set") from exc
        return 0

    monkeypatch.setitem(cli.COMMANDS, "run", solving)
    assert main(["run", "any.yaml"]) == 128 + sig
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"ikopt: interrupted ({signal.Signals(sig).name}): no output replaced, "
                   "the staging folder removed"]  # fmt: skip


def test_a_full_disk_under_the_cache_is_a_warning_and_the_functions_still_come(
    tmp_path, monkeypatch, caplog
):
    """ENOSPC while storing a cache entry (simulated): one warning naming the file; the built
    functions are returned all the same."""
    from ikopt.model import cache

    monkeypatch.setenv("IKOPT_CACHE_DIR", str(tmp_path / "cache"))
    cache.clear_memory()

    def full(path, data, durable=False):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(cache, "atomic_write", full)
    x = ca.SX.sym("x")
    node = ca.Function("node_enospc", [x], [x * x * x])
    built = [ca.Function("d_node_enospc", [x], [3 * x * x])]
    with caplog.at_level(logging.WARNING, logger="ikopt.model.cache"):
        functions, _, how = cache.node_functions(node, ["d_node_enospc"], lambda: built, False)
    cache.clear_memory()
    assert functions is built and how == "built"
    assert "No space left on device" in caplog.text and "not cached" in caplog.text
    assert not list((tmp_path / "cache").glob("*.json"))


def test_a_rebuilt_view_stays_ikopt_s_own(tmp_path, config):
    """``ikopt view --rebuild`` adds view.html to the result's marker, so the next run may
    still replace the folder."""
    out = tmp_path / "res"
    assert run(out, config) == 0
    assert main(["view", str(out), "--rebuild", "--no-open"]) == 0
    assert "view.html" in json.loads((out / files.MARKER).read_text(encoding="utf-8"))["entries"]
    assert run(out, config) == 0


@pytest.mark.parametrize("where", ["figures/notes.txt", "tasks/notes.txt"])
def test_a_user_file_inside_an_outputs_subfolder_is_seen(tmp_path, where):
    """A file dropped into an output's sub-folder (its figures, its task records) makes the
    folder refused, naming that file; the output without it is replaced."""
    out = tmp_path / "ws"
    with files.staged_folder(out, "workspace") as staging:
        (staging / "figures").mkdir()
        (staging / "figures" / "a.png").write_bytes(b"png")
        (staging / "tasks").mkdir()
        (staging / "tasks" / "b0.pkl").write_bytes(b"record")
    files.check_target(out, "workspace")  # only ikopt's files: may be replaced
    (out / where).write_text("mine", encoding="utf-8")
    before = tree(tmp_path)
    with pytest.raises(OutputError, match=where):
        files.check_target(out, "workspace")
    files.check_target(out, "workspace", overwrite=True)
    assert tree(tmp_path) == before


@pytest.mark.parametrize("code", [errno.EACCES, errno.EROFS, errno.ENOSPC, errno.ELOOP],
                         ids=["permission", "read-only", "full", "loop"])  # fmt: skip
def test_a_refused_staging_folder_is_one_line(tmp_path, config, capsys, monkeypatch, code):
    """The file system refusing the staging folder (simulated in-process: root ignores
    permissions): exit 2, one line naming the path and the system's reason, nothing made."""
    out = tmp_path / "results" / "res"
    out.parent.mkdir()

    def refused(prefix="", dir=None, **kwargs):
        raise OSError(code, os.strerror(code), str(Path(dir) / prefix))

    monkeypatch.setattr(files.tempfile, "mkdtemp", refused)
    before = tree(tmp_path)
    assert run(out, config) == 2
    one_error_line(capsys.readouterr().err, str(out.parent), os.strerror(code))
    assert tree(tmp_path) == before


def test_out_onto_the_folder_of_a_replayed_trajectory_is_refused(tmp_path, capsys):
    """The folder holding a file the planner reads (the replayed trajectory) is an input's
    folder: refused, even with --overwrite."""
    data = tmp_path / "data"
    data.mkdir()
    trajectory = data / "lsv.csv"
    trajectory.write_bytes(REPLAY_CSV.read_bytes())
    config = tmp_path / "replay.yaml"
    config.write_text(yaml.safe_dump({
        "problem": str(PROBLEMS / "validation_line.yaml"),
        "planner": {"kind": "replay", "trajectory": str(trajectory)},
        "output": {"figures": False}}), encoding="utf-8")  # fmt: skip
    before = tree(tmp_path)
    assert run(data, config, "--overwrite") == 2
    one_error_line(capsys.readouterr().err, str(data), "an input of this command")
    assert tree(tmp_path) == before


def _worker_handlers(_):
    return (signal.getsignal(signal.SIGTERM) == signal.SIG_DFL,
            signal.getsignal(signal.SIGHUP) == signal.SIG_DFL,
            signal.getsignal(signal.SIGINT) is signal.default_int_handler,
            signal.pthread_sigmask(signal.SIG_BLOCK, []))  # fmt: skip


def test_forked_workers_get_the_default_handlers_back():
    """A pool forked while the CLI handles SIGTERM: its workers have the default handlers and
    no signal held (a pool's terminate ends them at once), the parent its own handler."""
    import multiprocessing

    import ikopt.cli as cli

    with cli._signals_as_interrupts([]):
        mine = signal.getsignal(signal.SIGTERM)
        with multiprocessing.get_context("fork").Pool(2) as pool:
            got = pool.map(_worker_handlers, range(2))
        assert signal.getsignal(signal.SIGTERM) is mine
        assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == set()
    assert got == [(True, True, True, set())] * 2


#: The console script (:mod:`ikopt.entry`) held while it imports the command (a finder that
#: waits on the import of ``ikopt.cli``, after naming the moment in the flag file).
HOLD_IMPORT = """
import sys, time, importlib.abc
from pathlib import Path
flag = Path(sys.argv[1])
class Hold(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == "ikopt.cli":
            flag.write_text("1")
            while True:
                time.sleep(0.05)
        return None
sys.meta_path.insert(0, Hold())
from ikopt.entry import main
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_while_the_command_starts_is_one_line(tmp_path, config, sig):
    """SIGTERM (or Ctrl-C) while ``ikopt`` is still importing its command: exit 128 + the
    signal with one line (not a silent 143 nor a KeyboardInterrupt traceback), nothing made."""
    flag = tmp_path / "importing"
    out = tmp_path / "res"
    status, err = interrupt_when_ready(HOLD_IMPORT, flag, ["run", str(config), "--out", str(out)],
                                       tmp_path, "the import of the command", sig)  # fmt: skip
    assert status == 128 + sig, err
    assert err.splitlines() == [f"ikopt: interrupted ({signal.Signals(sig).name})"]
    assert not out.exists()


def test_the_console_script_is_the_entry_that_handles_signals():
    """pyproject's ``ikopt`` script starts at :func:`ikopt.entry.main` (handlers first)."""
    import tomllib

    doc = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert doc["project"]["scripts"]["ikopt"] == "ikopt.entry:main"


def test_a_signal_the_caller_ignores_stays_ignored(monkeypatch, capsys):
    """``nohup ikopt ...``: SIGHUP ignored by the caller is not turned into an interruption
    (the run goes on when the terminal closes); the disposition is the caller's afterwards."""
    import ikopt.cli as cli

    def solving(args):
        signal.raise_signal(signal.SIGHUP)
        return 0

    monkeypatch.setitem(cli.COMMANDS, "run", solving)
    old = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        assert main(["run", "any.yaml"]) == 0
        assert signal.getsignal(signal.SIGHUP) == signal.SIG_IGN
    finally:
        signal.signal(signal.SIGHUP, old)
    assert capsys.readouterr().err == ""
