"""Atomic file writes, shared by the result folders, the studies' record store and the derivative
cache: the data goes to a hidden temporary sibling (``.NAME.*.tmp``) that is renamed over the
target, so a reader sees the whole old file or the whole new one, never a part. Whole folders
(a run's result, a study's tables) the same way: written into a hidden staging sibling
(:func:`staged_folder`) that replaces the target in one rename."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def atomic_write(path: Path, data: bytes, durable: bool = False) -> None:
    """Write ``data`` to ``path`` through a temporary sibling and ``os.replace``; ``durable``
    also flushes it to disk first (a record that must survive a crash); the temporary file is
    removed when writing fails."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as stream:
            stream.write(data)
            if durable:
                stream.flush()
                os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextmanager
def staged_folder(out_dir: Path) -> Iterator[Path]:
    """A hidden staging sibling of ``out_dir`` (``.NAME.*``, its parent made) to write into;
    swapped in whole (:func:`swap_in`) when the block ends, removed when the block raises, so
    ``out_dir`` is the whole old folder or the whole new one."""
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    try:
        yield staging
        swap_in(staging, out_dir)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def swap_in(staging: Path, target: Path) -> None:
    """Rename ``staging`` to ``target``; an existing ``target`` is moved aside first and
    removed after."""
    old = None
    if target.exists():
        old = target.with_name(f".{target.name}.old-{os.getpid()}")
        os.replace(target, old)
    os.replace(staging, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
