"""Atomic file writes and output folders that never touch what ikopt did not write.

Files: the data goes to a hidden temporary sibling (``.NAME.*.tmp``) that is renamed over the
target, so a reader sees the whole old file or the whole new one, never a part.

Output folders (a run's result, a study's tables, an export) are written into a hidden staging
sibling (:func:`staged_folder`, ``.NAME.ikopt-staging-PID-XXXX``) that replaces the target in one
rename. Each carries a marker file, :data:`MARKER` (its kind, the ikopt version, the entries
ikopt wrote), and :func:`check_target` decides what may be replaced:

* nothing yet, or an empty folder: written;
* an ikopt output of the same kind holding only what ikopt wrote (or ikopt outputs nested in
  it, such as a run's exports): replaced whole;
* a folder of another kind, or holding anything ikopt did not write: refused, unless
  ``overwrite`` (the ``--overwrite`` option);
* never, even with ``overwrite``: a regular file or a symbolic link, the file-system root, the
  home folder, the working folder or a folder above it, a folder holding a git repository or an
  input of the command (its config, the result being exported); nor a new output inside another
  ikopt output (but an export inside a run result, beside the run's own files).

Staging folders a killed process left behind (their process gone) are removed by the next write
into the same parent; an output moved aside for the swap and orphaned by a crash is put back.
"""

from __future__ import annotations

import contextlib
import fnmatch
import json
import os
import re
import shutil
import signal
import sys
import tempfile
import threading
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ikopt.errors import ConfigError, OutputError

#: The marker file of every ikopt output folder (JSON: kind, ikopt version, entries written).
MARKER = ".ikopt-output.json"
#: Output kinds: one per command that writes a folder.
KINDS = ("run", "pareto", "campaign", "workspace", "export", "simulation", "improve", "timing_front")
#: The outputs that may stand directly inside an output of each kind, beside its files: a run
#: result's exports and simulation, an audit's (``ikopt improve``) two result folders.
NESTED = {"run": ("export", "simulation"), "improve": ("run",)}
#: Marker format number.
FORMAT = 1
_STAGING = "ikopt-staging"
_ASIDE = "ikopt-old"
_LEFTOVER = re.compile(
    rf"^\.(?P<name>.+)\.(?P<what>{_STAGING}|{_ASIDE})-(?P<pid>\d+)-[A-Za-z0-9_]+$"
)
#: Outputs written before markers existed: the document that names each kind and the entries
#: each kind writes (a folder holding anything else is not recognised as one).
_UNMARKED = {
    "run": ("result.json", ("result.json", "trajectory.npz", "trajectory.csv", "optima.npz",
                            "energy.png", "joints.png", "motors.png", "view.html", "problem.yaml",
                            "rebuild.json")),
    "pareto": ("pareto.json", ("pareto.json", "points.csv", "pareto.png", "tasks")),
    "campaign": ("campaign.json", ("campaign.json", "records.csv", "tables.md", "table_*.csv",
                                   "campaign.png", "tasks")),
    "workspace": ("workspace.json", ("workspace.json", "lines.csv", "workspaces.csv",
                                     "correlation.csv", "canonical.csv", "tables.md", "ki.yaml",
                                     "figures", "points", "tasks")),
    "export": ("report.json", ("report.json", "trajectory.csv", "joint_trajectory.json")),
    "simulation": ("simulation.json", ("simulation.json", "simulation.csv", "simulation.png",
                                       "model_error.*")),
    "improve": ("improve.json", ("improve.json", "savings.md", "savings.png", "nearest",
                                 "global")),
}  # fmt: skip


def atomic_write(path: Path, data: bytes, durable: bool = False) -> None:
    """Write ``data`` to ``path`` through a temporary sibling and ``os.replace``; ``durable``
    also flushes it to disk first (a record that must survive a crash); the temporary file is
    removed when writing fails. The file gets the permissions a plain ``open`` would give it
    (0666 less the umask), not the temporary file's private 0600."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as stream:
            stream.write(data)
            if durable:
                stream.flush()
                os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_bounded(
    path: Path, limit: int, too_large: str, not_text: str, nul: str | None = None
) -> str:
    """The UTF-8 text of the input file ``path``, at most ``limit`` [bytes] read (a larger file
    is refused before it is read whole). Each refusal is a :class:`ConfigError` naming the
    file (key ``<file>``): missing, unreadable, over ``limit`` (``too_large``: the reason), not
    UTF-8 (``not_text``), or holding a NUL byte (``nul``; None: allowed)."""
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise ConfigError(where, "<file>", where, "no such file")
    try:
        with path.open("rb") as stream:
            raw = stream.read(limit + 1)
    except OSError as exc:
        raise ConfigError(where, "<file>", where, f"cannot be read ({exc.strerror})") from None
    if len(raw) > limit:
        raise ConfigError(where, "<file>", f"over {limit} bytes", too_large)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(where, "<file>", f"byte {exc.start}", not_text) from None
    if nul is not None and "\x00" in text:
        raise ConfigError(where, "<file>", f"byte {raw.index(0)}", nul)
    return text


# -- markers ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Output:
    """What a folder is to ikopt: its ``kind`` (None: not an ikopt output), the entries ikopt
    wrote (``entries``; patterns for an unmarked older output) and ``partial`` (a study's
    folder holding only its task records, the study not finished)."""

    kind: str | None
    entries: tuple[str, ...] = ()
    partial: bool = False
    version: str = ""
    #: every path below the entries (relative, ``/``-separated; None: not recorded)
    below: frozenset[str] | None = None


def _version() -> str:
    return str(getattr(sys.modules.get("ikopt"), "__version__", "unknown"))


def write_marker(
    folder: Path,
    kind: str,
    entries: Iterable[str],
    partial: bool = False,
    below: Iterable[str] | None = None,
) -> None:
    """Mark ``folder`` as an ikopt output of ``kind`` holding ``entries`` (names in it) and,
    in its sub-folders, the paths ``below`` (None: those found there now, but the task
    records, which a study adds as they finish)."""
    if kind not in KINDS:
        raise ValueError(f"unknown output kind {kind!r} (known: {', '.join(KINDS)})")
    entries = sorted(e for e in entries if e != MARKER)
    if below is None:
        below = _paths_below(Path(folder), entries)
    doc = {"kind": kind, "ikopt": _version(), "format": FORMAT, "partial": partial,
           "entries": entries, "below": sorted(below)}  # fmt: skip
    path = Path(folder) / MARKER
    atomic_write(path, (json.dumps(doc, indent=1) + "\n").encode())
    os.chmod(path, 0o666 & ~_umask())


#: The task records' folder of a study, and the names in it that are ikopt's.
_RECORDS, _RECORD_NAMES = "tasks", ("*.pkl", "manifest.json", ".*.tmp")


def _paths_below(folder: Path, entries: Iterable[str]) -> list[str]:
    """Every path inside the sub-folders ``entries`` of ``folder`` (not the task records)."""
    out = []
    for name in entries:
        top = folder / name
        if name == _RECORDS or top.is_symlink() or not top.is_dir():
            continue
        for dirpath, dirnames, filenames in os.walk(top):
            for n in dirnames + filenames:
                out.append((Path(dirpath) / n).relative_to(folder).as_posix())
    return out


def _umask() -> int:
    """The process's umask: read from /proc where Linux shows it (setting it to read it back
    would change it for an instant under every other thread's new files), else so."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def add_entry(folder: Path, name: str) -> None:
    """Record in ``folder``'s marker that ikopt wrote ``name`` there later (a rebuilt view)."""
    out = read_output(folder)
    if out.kind is not None and (Path(folder) / MARKER).is_file() and name not in out.entries:
        below = None if out.below is None else sorted(out.below)
        write_marker(folder, out.kind, (*out.entries, name), out.partial, below)


def read_output(folder: Path) -> Output:
    """What ``folder`` is (an existing folder; its marker, else the signature of an output
    written before markers existed)."""
    folder = Path(folder)
    path = folder / MARKER
    if path.is_file() and not path.is_symlink():
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
            kind, entries = doc["kind"], tuple(str(e) for e in doc["entries"])
            below = doc.get("below")
            below = None if below is None else frozenset(str(b) for b in below)
        except (OSError, ValueError, KeyError, TypeError):
            return Output(None)
        if kind in KINDS:
            return Output(kind, entries, bool(doc.get("partial")), str(doc.get("ikopt", "")),
                          below)  # fmt: skip
        return Output(None)
    for kind, (document, patterns) in _UNMARKED.items():
        if (folder / document).is_file():
            names = [p.name for p in folder.iterdir()]
            nested = [n for n in names if _is_nested_output(folder / n)]
            if all(n in nested or any(fnmatch.fnmatch(n, p) for p in patterns) for n in names):
                return Output(kind, patterns, version="(no marker)")
    return Output(None)


def _is_nested_output(path: Path) -> bool:
    if not path.is_dir() or path.is_symlink():
        return False
    out = read_output(path)
    return out.kind is not None and not _foreign(path, out)


def foreign_entries(folder: Path) -> list[str]:
    """The entries of the folder ``folder`` that ikopt did not write."""
    return _foreign(Path(folder), read_output(folder))


def _foreign_below(folder: Path, top: Path, below: frozenset[str] | None) -> list[str]:
    """The paths inside the output's sub-folder ``top`` that ikopt did not write: not among
    those recorded (``below``; None, an output from before they were: none checked), in the
    task records anything but records."""
    if top.is_symlink() or not top.is_dir():
        return []
    found = []
    for dirpath, dirnames, filenames in os.walk(top):
        for n in dirnames + filenames:
            rel = (Path(dirpath) / n).relative_to(folder).as_posix()
            if top.name == _RECORDS:
                if Path(dirpath) != top or not any(fnmatch.fnmatch(n, r) for r in _RECORD_NAMES):
                    found.append(rel)
            elif below is not None and rel not in below:
                found.append(rel)
    return found


def _foreign(folder: Path, out: Output) -> list[str]:
    """The entries of ``folder`` ikopt did not write (for an output: not among its entries and
    not an ikopt output nested in it, itself free of foreign entries)."""
    if out.kind is None:
        return sorted(p.name for p in folder.iterdir())
    found = []
    for p in folder.iterdir():
        if p.name == MARKER:
            continue
        if any(fnmatch.fnmatch(p.name, e) for e in out.entries):
            found += _foreign_below(folder, p, out.below)
            continue
        if _LEFTOVER.match(p.name) and (p / MARKER).is_file():
            continue  # ikopt's own staging (an export's, into a run result)
        if not _is_nested_output(p):
            found.append(p.name)
    return sorted(found)


# -- what may be written ---------------------------------------------------------------------
def _shown(names: list[str], at_most: int = 3) -> str:
    more = f" and {len(names) - at_most} more" if len(names) > at_most else ""
    return ", ".join(names[:at_most]) + more


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def check_target(
    target: Path, kind: str, overwrite: bool = False, protect: Iterable[Path] = ()
) -> None:
    """Raise :class:`OutputError` unless an output of ``kind`` may be written at ``target``
    (the rules in this module's docstring); ``protect``: the command's inputs (files or
    folders), which no output may replace."""
    target = Path(target)
    if target.is_symlink():
        raise OutputError(target, "is a symbolic link: ikopt would replace the link, not write "
                                  f"into the folder it points to; give that folder ({os.path.realpath(target)}) "
                                  "or another path")  # fmt: skip
    full = Path(os.path.abspath(target))
    _check_parents(full, kind)
    if not target.exists():
        return
    if not target.is_dir():
        raise OutputError(target, "exists and is a file: ikopt never replaces a file; remove it "
                                  "or choose another output folder")  # fmt: skip
    real = Path(os.path.realpath(target))
    guarded = {"the file-system root": Path(real.anchor), "the home folder": Path.home()}
    with contextlib.suppress(OSError):
        guarded["the working folder"] = Path.cwd()
    for what, g in guarded.items():
        g_real = Path(os.path.realpath(g))
        if _inside(g_real, real):
            how = "is" if g_real == real else "holds"
            raise OutputError(target, f"{how} {what} ({g}): ikopt never replaces it, even with "
                                      "--overwrite")  # fmt: skip
    for p in protect:
        p_real = Path(os.path.realpath(p))
        if _inside(p_real, real):
            how = "is" if p_real == real else "holds"
            raise OutputError(target, f"{how} {p}, an input of this command: ikopt never "
                                      "replaces it, even with --overwrite; choose another output "
                                      "folder")  # fmt: skip
    if (target / ".git").exists():
        raise OutputError(target, "holds a git repository (.git): ikopt never replaces it, even "
                                  "with --overwrite")  # fmt: skip
    out = read_output(target)
    if out.kind == kind:
        foreign = _foreign(target, out)
        if foreign and not overwrite:
            raise OutputError(target, f"an ikopt {kind} output, but it also holds what ikopt did "
                                      f"not write ({_shown(foreign)}): move that out, choose "
                                      "another output folder, or --overwrite to replace it all")  # fmt: skip
        return
    if overwrite or not any(target.iterdir()):
        return
    what = (f"an ikopt {out.kind} output, not a {kind} one" if out.kind is not None
            else f"not an ikopt output (it holds {_shown(_foreign(target, out))})")  # fmt: skip
    raise OutputError(target, f"exists and is {what}: choose another output folder, or "
                              "--overwrite to replace it")  # fmt: skip


def _check_parents(full: Path, kind: str) -> None:
    """The target's folders: each existing one a folder, none an ikopt output, but a chain of
    outputs each directly inside one that may hold it (:data:`NESTED`: an export beside a run
    result's files, a run result in an audit)."""
    inner, inner_kind = full, kind
    for parent in full.parents:
        if not os.path.lexists(parent):
            continue
        if not parent.is_dir():
            what = ("a symbolic link that leads to no folder" if parent.is_symlink()
                    else "a file, not a folder")  # fmt: skip
            raise OutputError(full, f"{parent} is {what}: the output folder cannot be made "
                                    "under it")  # fmt: skip
        out = read_output(parent)
        if out.kind is None:
            continue
        if parent == inner.parent and inner_kind in NESTED.get(out.kind, ()):
            if inner == full and any(fnmatch.fnmatch(full.name, e) for e in out.entries):
                raise OutputError(full, f"is one of the files of the ikopt {out.kind} output "
                                        f"{parent}: an {kind} goes into a folder of its own")  # fmt: skip
            inner, inner_kind = parent, out.kind
            continue
        raise OutputError(full, f"is inside the ikopt {out.kind} output {parent}: choose a "
                                "folder outside it")  # fmt: skip


# -- staging and the swap --------------------------------------------------------------------
def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process
        return True
    return True


def remove_leftovers(parent: Path) -> list[Path]:
    """Remove from ``parent`` the staging folders of ikopt processes that are gone (the name
    ``.NAME.ikopt-staging-PID-XXXX`` and a marker inside); an output they had moved aside
    (``.NAME.ikopt-old-PID-XXXX``) is put back when ``NAME`` is missing, else removed. Returns
    the paths removed or restored."""
    done = []
    with contextlib.suppress(OSError):
        for p in Path(parent).iterdir():
            m = _LEFTOVER.match(p.name)
            if m is None or p.is_symlink() or not p.is_dir() or _alive(int(m["pid"])):
                continue
            home = p.with_name(m["name"])
            with contextlib.suppress(OSError):
                if m["what"] == _ASIDE and not os.path.lexists(home):
                    os.replace(p, home)  # what the swap had moved aside goes back
                    done.append(p)
                elif (p / MARKER).is_file():
                    shutil.rmtree(p)
                    done.append(p)
    return done


def private_folder(target: Path, kind: str) -> Path:
    """A new staging sibling of ``target`` (hidden, named for this process, marked as staging
    so that it is recognised and removed once this process is gone); its parent made."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_leftovers(target.parent)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.{_STAGING}-{os.getpid()}-",
                                    dir=target.parent))  # fmt: skip
    os.chmod(staging, 0o777 & ~_umask())  # as a folder made by mkdir (mkdtemp's is private)
    write_marker(staging, kind, (), partial=True)
    return staging


@contextmanager
def staged_folder(
    out_dir: Path, kind: str, overwrite: bool = False, protect: Iterable[Path] = ()
) -> Iterator[Path]:
    """A hidden staging sibling of ``out_dir`` to write an output of ``kind`` into (checked
    first by :func:`check_target`), marked and swapped in whole (:func:`swap_in`) when the block
    ends, removed when the block raises, so ``out_dir`` is the whole old folder or the whole new
    one. A file-system error names the path (:class:`OutputError`)."""
    out_dir = Path(out_dir)
    protect = tuple(protect)
    check_target(out_dir, kind, overwrite, protect)
    staging = None
    try:
        staging = private_folder(out_dir, kind)
        yield staging
        write_marker(staging, kind, [p.name for p in staging.iterdir()])
        swap_in(staging, out_dir, kind, overwrite)
    except OSError as exc:
        raise _named(exc, out_dir) from exc
    finally:
        if staging is not None and os.path.lexists(staging):
            shutil.rmtree(staging, ignore_errors=True)


def _named(exc: OSError, out_dir: Path) -> OutputError:
    return OutputError(
        exc.filename or out_dir, f"{exc.strerror or exc} (while writing the output {out_dir})"
    )


@contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT, SIGTERM and SIGHUP held back while the block runs (recorded by a handler of
    this block, then raised again to the handlers in place before it): the swap's two renames
    are not separated by an interruption. Only in the main thread (where handlers run)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    held = [s for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
            if signal.getsignal(s) is not None]  # fmt: skip
    previous = {s: signal.signal(s, lambda signum, frame: caught.append(signum)) for s in held}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for s in caught:
            signal.raise_signal(s)


def swap_in(staging: Path, target: Path, kind: str, overwrite: bool = False) -> None:
    """Rename ``staging`` to ``target`` (checked again: :func:`check_target`); an existing
    ``target`` is moved aside first and removed after."""
    check_target(target, kind, overwrite)
    old = None
    with _signals_held():
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.{_ASIDE}-{os.getpid()}-",
                                        dir=target.parent))  # fmt: skip
            os.replace(target, old)
        os.replace(staging, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
