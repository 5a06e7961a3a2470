"""Every script under scripts/ (a file with a ``__main__`` entry) answers ``--help``: it imports
(so a renamed ikopt name it uses fails here, not in a long reproduction run) and parses its
arguments, exit 0 with its usage, in a fresh process, writing nothing."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.helpers import ROOT

SCRIPTS = sorted(
    p for p in (ROOT / "scripts").rglob("*.py") if '__name__ == "__main__"' in p.read_text("utf-8")
)


def test_the_scripts_are_found():
    """The glob finds the scripts (a moved folder would silently test nothing)."""
    assert len(SCRIPTS) >= 25


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: str(p.relative_to(ROOT / "scripts")))
def test_script_help(script, tmp_path):
    """``python SCRIPT --help`` exits 0 and prints its usage; nothing is written."""
    done = subprocess.run(
        [sys.executable, str(script), "--help"], capture_output=True, text=True, cwd=tmp_path,
        timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "usage:" in done.stdout
    assert not any(tmp_path.iterdir())
