"""Atomic folder writes (ikopt.files.staged_folder): the target is the whole old folder or the
whole new one, and no staging folder is left behind."""

from __future__ import annotations

import pytest

from ikopt.files import MARKER, staged_folder


def make_old(tmp_path):
    """An older run output holding old.txt (written by ikopt, so it may be replaced)."""
    out = tmp_path / "out"
    with staged_folder(out, "run") as staging:
        (staging / "old.txt").write_text("old", encoding="utf-8")
    return out


def names(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name != MARKER)


def siblings(tmp_path) -> list[str]:
    return sorted(p.name for p in tmp_path.iterdir())


def test_a_finished_block_replaces_the_whole_folder(tmp_path):
    out = make_old(tmp_path)
    with staged_folder(out, "run") as staging:
        (staging / "new.txt").write_text("new", encoding="utf-8")
        assert not (out / "new.txt").exists()  # nothing visible before the block ends
    assert names(out) == ["new.txt"]
    assert siblings(tmp_path) == ["out"]


def test_a_failing_block_keeps_the_old_folder_and_leaves_no_staging(tmp_path):
    out = make_old(tmp_path)
    with pytest.raises(RuntimeError, match="half-way"), staged_folder(out, "run") as staging:
        (staging / "new.txt").write_text("new", encoding="utf-8")
        raise RuntimeError("half-way")
    assert names(out) == ["old.txt"]
    assert siblings(tmp_path) == ["out"]


def test_the_parent_folder_is_made(tmp_path):
    out = tmp_path / "a" / "b" / "out"
    with staged_folder(out, "run") as staging:
        (staging / "x.txt").write_text("x", encoding="utf-8")
    assert (out / "x.txt").read_text(encoding="utf-8") == "x"


def test_read_bounded_refuses_each_bad_file_in_one_line_naming_it(tmp_path):
    """The bounded read both the YAML configs and the waypoint files use: a file of exactly
    the limit is read, one byte more is refused with the caller's reason; bytes that are not
    UTF-8 and (when asked) a NUL byte are refused naming the byte; a missing file is named."""
    from ikopt.errors import ConfigError
    from ikopt.files import read_bounded

    path = tmp_path / "in.txt"
    path.write_bytes(b"a" * 10)
    assert read_bounded(path, 10, "too big", "not text") == "a" * 10
    path.write_bytes(b"a" * 11)
    with pytest.raises(ConfigError) as info:
        read_bounded(path, 10, "too big", "not text")
    assert (info.value.key, info.value.value, info.value.reason) == ("<file>", "over 10 bytes",
                                                                     "too big")  # fmt: skip
    path.write_bytes(b"ab\xff")
    with pytest.raises(ConfigError, match=r"<file> = 'byte 2': not text"):
        read_bounded(path, 10, "too big", "not text")
    path.write_bytes(b"a\x00b")
    assert read_bounded(path, 10, "too big", "not text") == "a\x00b"
    with pytest.raises(ConfigError, match=r"<file> = 'byte 1': has a NUL"):
        read_bounded(path, 10, "too big", "not text", nul="has a NUL")
    with pytest.raises(ConfigError, match=r"no such file"):
        read_bounded(tmp_path / "missing.txt", 10, "too big", "not text")


def test_an_atomic_write_has_the_permissions_of_a_plain_write(tmp_path):
    """A file written atomically (a task record, a marker) is readable as a plain ``open``
    would leave it (0666 less the umask), not private to its writer like the temporary file
    it was."""
    import os
    import stat

    from ikopt.files import atomic_write

    plain = tmp_path / "plain.txt"
    plain.write_bytes(b"x")
    atomic_write(tmp_path / "atomic.txt", b"x", durable=True)
    modes = [stat.S_IMODE(os.stat(p).st_mode) for p in (plain, tmp_path / "atomic.txt")]
    assert modes[1] == modes[0]


@pytest.mark.parametrize("mask", [0o022, 0o077])
def test_a_staged_folder_has_the_permissions_of_a_plain_mkdir(tmp_path, mask):
    """An output folder swapped in whole (a run, an export, a simulation) has the mode a plain
    ``mkdir`` and ``open`` would give its folder and files under the user's umask: readable by
    others under 022, private under 077 (not mkdtemp's private 0700, nor a fixed 0755)."""
    import os
    import stat

    old = os.umask(mask)
    try:
        with staged_folder(tmp_path / "out", "run") as stage:
            (stage / "a.txt").write_text("x", encoding="utf-8")
        (tmp_path / "plain").mkdir()
        (tmp_path / "plain" / "a.txt").write_text("x", encoding="utf-8")
    finally:
        os.umask(old)
    modes = [stat.S_IMODE(os.stat(tmp_path / d / n).st_mode)
             for d in ("out", "plain") for n in ("", "a.txt", )]  # fmt: skip
    assert modes[:2] == modes[2:] == [0o777 & ~mask, 0o666 & ~mask]
