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
import os
import pickle
import re
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ikopt.execution.base import ExecutionError
from ikopt.files import atomic_write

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

    ``open(..., resume=False)`` starts empty (earlier records are removed);
    ``resume=True`` keeps them if the manifest's study and fingerprint match, and refuses
    otherwise (a record of other inputs must never enter the tables)."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)

    @classmethod
    def open(
        cls, out_dir: Path, study: str, fingerprint: str, keys: Iterable[str], resume: bool
    ) -> RecordStore:
        store = cls(Path(out_dir) / RECORDS)
        keys = [check_key(k) for k in keys]
        manifest = {"study": study, "fingerprint": fingerprint, "tasks": len(keys)}
        path = store.folder / MANIFEST
        if resume and path.is_file():
            old = json.loads(path.read_text(encoding="utf-8"))
            if old.get("study") != study or old.get("fingerprint") != fingerprint:
                raise ExecutionError(
                    f"--resume: {store.folder} holds the records of other inputs "
                    f"({old.get('study')} {old.get('fingerprint', '')[:12]}, this run "
                    f"{study} {fingerprint[:12]}): run without --resume to start again"
                )
        elif store.folder.exists():
            shutil.rmtree(store.folder)
        store.folder.mkdir(parents=True, exist_ok=True)
        for stale in store.folder.glob(".*.tmp"):
            stale.unlink(missing_ok=True)
        atomic_write(path, json.dumps({**manifest, "keys": keys}, indent=1).encode(), durable=True)
        return store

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
