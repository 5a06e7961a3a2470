"""Error hierarchy: every message names the offending source, key and value."""

from __future__ import annotations

from typing import Any

#: The characters Python's ``str.splitlines`` breaks lines at.
_LINE_BREAKS = "\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029"
_ESCAPED = {ord(c): c.encode("unicode_escape").decode("ascii") for c in _LINE_BREAKS}


def one_line(text: str) -> str:
    """``text`` with every line break escaped (``\\n``, ``\\x1e``, ...): an error stays one line
    whatever file name, key or value it quotes."""
    return str(text).translate(_ESCAPED)


class IkoptError(Exception):
    """Base class of every error ikopt raises on purpose."""


class ConfigError(IkoptError):
    """A YAML file, a key in it, or a value given to a user-facing entry point is wrong.

    The message has the form ``FILE: KEY = VALUE: what is wrong``.
    """

    def __init__(self, source: str, key: str, value: Any, reason: str) -> None:
        self.source = str(source)
        self.key = key
        self.value = value
        self.reason = reason
        shown = repr(value)
        if len(shown) > 120:
            shown = shown[:117] + "..."
        super().__init__(one_line(f"{self.source}: {key} = {shown}: {reason}"))


class OutputError(IkoptError):
    """An output path ikopt refuses to write, or a file-system error while writing it: the
    message is ``PATH: why``, with the way out (see :mod:`ikopt.files`)."""

    def __init__(self, path: Any, reason: str) -> None:
        self.path, self.reason = str(path), reason
        super().__init__(f"{path}: {reason}")


class ProblemError(ConfigError):
    """A problem (built in Python or from a file) does not fit what is asked of it, for example
    a planner that does not support its cost; ``source`` is the problem's file or name, so YAML
    and Python users read the same line."""


class ModelError(IkoptError):
    """A robot model cannot be built or does not have what a planner needs."""


class TaskError(IkoptError):
    """A task trajectory cannot be built or tracked from the given start."""


class SolverError(IkoptError):
    """A numerical routine failed in a way that cannot be reported as a result."""


class SceneError(IkoptError):
    """An obstacle, a robot collision primitive or a scene does not make sense (a negative
    radius, an unknown link, an obstacle on the path's start)."""
