"""Atomic file writes, shared by the result folders, the studies' record store and the derivative
cache: the data goes to a hidden temporary sibling (``.NAME.*.tmp``) that is renamed over the
target, so a reader sees the whole old file or the whole new one, never a part."""

from __future__ import annotations

import os
import tempfile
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
