"""Finished-task records in a study's output folder, written as they arrive, so that a run
killed at any point loses only the tasks that were running and ``--resume`` recomputes only
those.

Layout: ``OUT/tasks/manifest.json`` (the study, a fingerprint of its inputs, the task keys) and
one ``OUT/tasks/<key>.pkl`` per finished task (pickle, protocol 5). Each record is written to a
temporary sibling, flushed to disk and renamed over its name: a record file is whole or absent.
Temporary files an interrupted write leaves are removed when the store is opened.
"""

from __future__ import annotations

import json
import logging
import os
import pickle
import re
import shutil
import weakref
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ikopt import files
from ikopt.execution.base import ExecutionError
from ikopt.files import atomic_write

log = logging.getLogger(__name__)

RECORDS = "tasks"
MANIFEST = "manifest.json"
_KEY = re.compile(r"^[A-Za-z0-9_.=+-]+$")


def check_key(key: str) -> str:
    """A task key names a file: letters, digits and ``_ . = + -``."""
    if not _KEY.match(key) or key.startswith("."):
        raise ExecutionError(f"task key {key!r}: only letters, digits and _ . = + - (a file name)")
    return key


class RecordStore:
    """The records of one study in ``folder`` (``OUT/tasks``).

    ``open(..., resume=False)`` starts empty; ``resume=True`` keeps the records in ``OUT``
    if the manifest's study and fingerprint match, and refuses otherwise (a record of other
    inputs must never enter the tables). ``OUT`` is checked as an output of the study's kind
    (:func:`ikopt.files.check_target`); a new (or empty) ``OUT`` is made and marked as the
    study's (unfinished) output, and the records go straight into it. Where ``OUT`` already
    holds something and the study is not resumed (an earlier output of the study, or a folder
    replaced with ``overwrite``), the records go to a private staging sibling instead
    (``private``; removed by :meth:`release`, at the latest when the process ends), never into
    that folder: it stays byte for byte as it was until the finished study replaces it whole."""

    def __init__(self, folder: Path, private: Path | None = None) -> None:
        self.folder = Path(folder)
        self.private = private
        if private is not None:  # removed with the store, at the latest when the process ends
            self._finalizer = weakref.finalize(self, shutil.rmtree, private, ignore_errors=True)

    @classmethod
    def open(
        cls,
        out_dir: Path,
        study: str,
        fingerprint: str,
        keys: Iterable[str],
        resume: bool,
        overwrite: bool = False,
    ) -> RecordStore:
        out_dir = Path(out_dir)
        keys = [check_key(k) for k in keys]
        if resume:
            _check_resumable(out_dir, study)
        files.check_target(out_dir, study, overwrite)
        home = _records_home(out_dir, study, resume)
        store = cls(home / RECORDS, private=None if home == out_dir else home)
        manifest = {"study": study, "fingerprint": fingerprint, "tasks": len(keys)}
        path = store.folder / MANIFEST
        if resume and path.is_file():
            try:
                old = json.loads(path.read_text(encoding="utf-8"))
                old_study, old_fp = old.get("study"), str(old.get("fingerprint", ""))
            except (OSError, ValueError, AttributeError) as exc:
                raise ExecutionError(
                    f"{path}: not a readable record manifest ({exc}): run without --resume "
                    "to start again"
                ) from None
            if old_study != study or old_fp != fingerprint:
                raise ExecutionError(
                    f"--resume: {store.folder} holds the records of other inputs "
                    f"({old_study} {old_fp[:12]}, this run "
                    f"{study} {fingerprint[:12]}): run without --resume to start again"
                )
        elif store.folder.exists():
            shutil.rmtree(store.folder)
        store.folder.mkdir(parents=True, exist_ok=True)
        for stale in store.folder.glob(".*.tmp"):
            stale.unlink(missing_ok=True)
        atomic_write(path, json.dumps({**manifest, "keys": keys}, indent=1).encode(), durable=True)
        return store

    def release(self) -> None:
        """Remove the private staging folder of the records, if they had one."""
        if self.private is not None:
            self._finalizer()

    def path(self, key: str) -> Path:
        return self.folder / f"{check_key(key)}.pkl"

    def done(self) -> set[str]:
        """Keys of every stored record."""
        return {p.stem for p in self.folder.glob("*.pkl")}

    def write(self, key: str, value: Any) -> None:
        atomic_write(self.path(key), pickle.dumps(value, protocol=5), durable=True)

    def read(self, key: str) -> Any:
        with self.path(key).open("rb") as stream:
            return pickle.load(stream)

    def read_finished(self, keys: Iterable[str]) -> dict[str, Any]:
        """The values of the stored records among ``keys``; a record that does not load
        (truncated, corrupt, written by an incompatible version) is logged naming its file and
        removed, so that its task is computed again."""
        values = {}
        for key in sorted(self.done() & set(keys)):
            try:
                values[key] = self.read(key)
            except Exception as exc:  # any unreadable record is recomputed
                log.warning("%s: the record does not load (%s): its task is computed again",
                            self.path(key), f"{type(exc).__name__}: {exc}")  # fmt: skip
                self.path(key).unlink(missing_ok=True)
        return values

    def link_into(self, folder: Path) -> None:
        """Hard-link (or copy, across file systems) every record into ``folder/tasks`` of a
        staging folder, so that swapping the staging folder in keeps them."""
        target = Path(folder) / RECORDS
        target.mkdir(parents=True, exist_ok=True)
        for p in self.folder.iterdir():
            if p.name.startswith("."):
                continue
            try:
                os.link(p, target / p.name)
            except OSError:
                shutil.copy2(p, target / p.name)


def _check_resumable(out_dir: Path, study: str) -> None:
    """``--resume`` continues only a folder of this study's kind (or starts a new one)."""
    if not out_dir.is_dir() or out_dir.is_symlink() or not any(out_dir.iterdir()):
        return
    kind = files.read_output(out_dir).kind
    if kind != study:
        what = f"an ikopt {kind} output" if kind else "not an ikopt output"
        raise files.OutputError(out_dir, f"--resume: {what}, not the folder of a {study} "
                                         "study: give the --out of the interrupted study")  # fmt: skip


def _records_home(out_dir: Path, study: str, resume: bool) -> Path:
    """The folder whose ``tasks/`` holds the records: ``out_dir`` when it is new (made and
    marked), empty, or resumed (an output of ``study`` holding only what ikopt wrote); else a
    private staging sibling (an earlier output stays whole until the new one replaces it)."""
    if not out_dir.exists() or (out_dir.is_dir() and not any(out_dir.iterdir())):
        out_dir.mkdir(parents=True, exist_ok=True)
        files.remove_leftovers(out_dir.parent)
        files.write_marker(out_dir, study, [RECORDS], partial=True)
        return out_dir
    out = files.read_output(out_dir)
    if resume and out.kind == study and not files.foreign_entries(out_dir):
        return out_dir
    return files.private_folder(out_dir, study)


def fingerprint(doc: Any) -> str:
    """SHA-256 of a study's inputs (numbers, strings, arrays, Enums, paths, dataclasses, in
    sorted-key JSON): what ``--resume`` compares."""
    return _sha(json.dumps(doc, sort_keys=True, default=_plain))


def _sha(text: str) -> str:
    import hashlib

    return hashlib.sha256(text.encode()).hexdigest()


def _plain(value: Any):
    import dataclasses
    from enum import Enum

    import numpy as np

    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, Path):
        return str(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    if isinstance(value, (set, frozenset)):
        return sorted(value)
    return repr(value)
