"""``.ci/run`` removes only a venv it made itself: run in a contributor's checkout that holds
their own ``.venv``, it refuses in one line and leaves that venv byte for byte."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_run_refuses_a_venv_it_did_not_make(tmp_path):
    (tmp_path / ".ci").mkdir()
    shutil.copy(ROOT / ".ci" / "run", tmp_path / ".ci" / "run")
    mine = tmp_path / ".venv" / "bin" / "python"
    mine.parent.mkdir(parents=True)
    mine.write_bytes(b"a contributor's venv")
    done = subprocess.run(["bash", str(tmp_path / ".ci" / "run")], capture_output=True,
                          text=True, timeout=60, env={"PATH": "/usr/bin:/bin"})  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "not made by .ci/run" in done.stderr
    assert f"{tmp_path}/.venv" in done.stderr
    assert mine.read_bytes() == b"a contributor's venv"
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")) == [
        ".ci", ".ci/run", ".venv", ".venv/bin", ".venv/bin/python"]
