"""Typed reading of YAML mappings into frozen dataclasses.

Every field's type drives its check and conversion; an unknown key, a missing required key or a
value of the wrong type raises :class:`~ikopt.errors.ConfigError` naming the file, the dotted key
and the value. Field metadata may carry ``unit`` (shown in messages and docs) and ``check``
(a predicate with a ``reason``).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import types
import typing
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ikopt.errors import ConfigError
from ikopt.files import read_bounded
from ikopt.settings import (
    MISSING,
    SettingsError,
    check_field,
    describe_fields,
    field,
    non_negative,
    positive,
)

__all__ = [
    "Reader",
    "describe_fields",
    "field",
    "non_negative",
    "positive",
    "read_yaml",
]


log = logging.getLogger("ikopt.config")

#: An angle beyond this [rad] (two turns either way) in a config is warned of as degrees.
PLAUSIBLE_ANGLE = 4 * math.pi

#: The largest config file read [bytes]: ikopt's configs are a few kB; a larger file is not one.
MAX_CONFIG_BYTES = 2**20
#: The deepest nesting of mappings and lists in a config [levels].
MAX_DEPTH = 32
#: The most values a config may hold once its aliases (``*name``) are expanded.
MAX_NODES = 100_000

#: libyaml's safe loader when PyYAML is built with it (its wheels are), else the Python one.
_BaseLoader = yaml.CSafeLoader if getattr(yaml, "__with_libyaml__", False) else yaml.SafeLoader


class SafeLoader(_BaseLoader):
    """PyYAML's safe loader (libyaml's when built with it): plain data only, no Python objects."""


def read_yaml(path: Path) -> dict:
    """Read a YAML mapping with a safe loader; errors name the file. Refused before it is
    built: a file over :data:`MAX_CONFIG_BYTES`, nesting deeper than :data:`MAX_DEPTH`, more
    than :data:`MAX_NODES` values once aliases are expanded, and a key given twice in one
    mapping (YAML would keep the last silently)."""
    where = str(path)
    text = read_bounded(
        path, MAX_CONFIG_BYTES,
        too_large=f"larger than a config may be (at most {MAX_CONFIG_BYTES // 2**10} KiB)",
        not_text="not UTF-8 text (is it a YAML file?)", nul="holds a NUL byte (is it a YAML file?)",
    )  # fmt: skip
    _check_flow_depth(text, where)
    try:
        _check_structure(text, where)
        data = yaml.load(text, Loader=SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f"line {mark.line + 1}" if mark is not None else "?"
        raise ConfigError(
            where, "<yaml>", at, f"not valid YAML ({exc.__class__.__name__})"
        ) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(where, "<top>", type(data).__name__, "the file must hold a mapping")
    return data


def _check_flow_depth(text: str, where: str) -> None:
    """Refuse flow nesting (``[[[...`` or ``{{{...``) deeper than :data:`MAX_DEPTH` before the
    parser sees it (its time grows with the square of that depth). A bound from the brackets
    alone: one inside a quoted string counts too, so it may only refuse earlier."""
    depth = 0
    for line_no, line in enumerate(text.splitlines(), start=1):
        for char in line:
            if char in "[{":
                depth += 1
                if depth > MAX_DEPTH:
                    raise ConfigError(where, "<yaml>", f"line {line_no}",
                                      f"nested deeper than {MAX_DEPTH} levels")  # fmt: skip
            elif char in "]}":
                depth = max(0, depth - 1)


def _check_structure(text: str, where: str) -> None:
    """One pass over the parser's events: the nesting depth, the number of values with the
    aliases expanded (a "billion laughs" file is a few lines) and keys given twice in one
    mapping, each refused with its line (and the dotted key)."""
    # one frame per open collection: [is_mapping, size, anchor, {key seen: its line},
    # expecting a key, the dotted key of the collection, the key just read]
    stack: list[list] = []
    sizes: dict[str, int] = {}
    total = 0

    def line(event) -> str:
        return f"line {event.start_mark.line + 1}"

    def close(size: int, anchor) -> None:
        nonlocal total
        if anchor is not None:
            sizes[anchor] = size
        if stack:
            stack[-1][1] += size
        else:
            total += size
        if total + sum(f[1] for f in stack) > MAX_NODES:
            raise ConfigError(where, "<yaml>", f"over {MAX_NODES} values",
                              "too many values once its aliases are expanded")  # fmt: skip

    def child_key() -> str:
        frame = stack[-1] if stack else None
        if frame is None:
            return ""
        if frame[0]:
            return _join(frame[5], str(frame[6]))
        return f"{frame[5]}[]"

    def value_read() -> None:
        """A complete node was read in the collection on top: a mapping alternates keys and
        values."""
        if stack and stack[-1][0]:
            stack[-1][4] = not stack[-1][4]

    for event in yaml.parse(text, Loader=SafeLoader):
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            if stack and stack[-1][0] and stack[-1][4]:
                stack[-1][6] = "<key>"  # a collection as a key
            key = child_key()
            if len(stack) >= MAX_DEPTH:
                raise ConfigError(where, key or "<yaml>", line(event),
                                  f"nested deeper than {MAX_DEPTH} levels")  # fmt: skip
            mapping = isinstance(event, yaml.MappingStartEvent)
            stack.append([mapping, 1, event.anchor, {}, True, key, None])
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            frame = stack.pop()
            close(frame[1], frame[2])
            value_read()
        elif isinstance(event, (yaml.ScalarEvent, yaml.AliasEvent)):
            frame = stack[-1] if stack else None
            if frame is not None and frame[0] and frame[4]:  # a key
                name = event.value if isinstance(event, yaml.ScalarEvent) else f"*{event.anchor}"
                if name != "<<":
                    if name in frame[3]:
                        dotted = _join(frame[5], str(name))
                        raise ConfigError(
                            where, dotted, line(event),
                            f"duplicate key (first at line {frame[3][name]}; YAML would keep "
                            "only the last)",
                        )  # fmt: skip
                    frame[3][name] = event.start_mark.line + 1
                frame[6] = name
            if isinstance(event, yaml.AliasEvent):
                close(sizes.get(event.anchor, 1), None)
            else:
                close(1, event.anchor)
            value_read()


class Reader:
    """Converts raw YAML values; ``source`` is the file name used in messages."""

    def __init__(self, source: str, rename: tuple[str, str] | None = None) -> None:
        self.source = source
        self._rename = rename

    def fail(self, key: str, value: Any, reason: str) -> typing.NoReturn:
        if self._rename is not None and (key + ".").startswith(self._rename[0] + "."):
            key = self._rename[1] + key[len(self._rename[0]) :]
        raise ConfigError(self.source, key, value, reason)

    def warn(self, key: str, value: Any, reason: str) -> None:
        """Log the one-line warning ``FILE: KEY = VALUE: reason`` (the value is taken as given)."""
        log.warning("%s", ConfigError(self.source, key, value, reason))

    def check_angles(self, key: str, values: Any) -> None:
        """Warn when an angle given in [rad] is more than :data:`PLAUSIBLE_ANGLE` (two turns):
        ±90 "rad" is almost surely a value in degrees."""
        array = np.atleast_1d(np.asarray(values, dtype=float))
        big = np.isfinite(array) & (np.abs(array) > PLAUSIBLE_ANGLE)
        if np.any(big):
            self.warn(key, array.tolist() if array.size > 1 else float(array[0]),
                      f"{float(array[big][0]):g} rad is more than two turns: in degrees? "
                      "(taken as radians)")  # fmt: skip

    def renamed(self, old: str, new: str) -> Reader:
        """A reader whose messages name keys under ``old`` (e.g. ``planner``) as under ``new``:
        planner settings checked inside another file's section report that section's key."""
        return Reader(self.source, (old, new))

    def dataclass(self, cls, data: Any, key: str):
        if not isinstance(data, dict):
            self.fail(key or "<top>", data, f"expected a mapping of {cls.__name__} keys")
        hints = typing.get_type_hints(cls)
        fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
        for name in data:
            if name not in fields:
                known = ", ".join(sorted(fields))
                self.fail(_join(key, str(name)), data[name], f"unknown key (known: {known})")
        values = {}
        for name, f in fields.items():
            sub = _join(key, name)
            if name not in data:
                if f.default is MISSING and f.default_factory is MISSING:
                    self.fail(sub, None, "required key is missing")
                continue
            value = self.value(hints[name], data[name], sub)
            reason = check_field(f, value)
            if reason is not None:
                self.fail(sub, data[name], reason)
            values[name] = value
        try:
            return cls(**values)
        except SettingsError as exc:  # a check across fields, the same reason as from Python
            self.fail(_join(key, exc.key), exc.value, exc.reason)

    def value(self, tp, raw: Any, key: str):
        origin = typing.get_origin(tp)
        args = typing.get_args(tp)
        if origin in (typing.Union, types.UnionType):
            if raw is None and type(None) in args:
                return None
            options = [a for a in args if a is not type(None)]
            fitting = [a for a in options if _fits(a, raw)] or options
            errors: list[ConfigError] = []
            for option in fitting:
                try:
                    return self.value(option, raw, key)
                except ConfigError as exc:
                    errors.append(exc)
            if len(errors) == 1 or (len({e.key for e in errors}) == 1 and errors[0].key != key):
                raise errors[0]
            self.fail(key, raw, " or ".join(dict.fromkeys(e.reason for e in errors)))
        if tp is Any:
            return raw
        if origin is tuple:
            if not isinstance(raw, (list, tuple)):
                self.fail(key, raw, "expected a list")
            if len(args) == 2 and args[1] is Ellipsis:
                return tuple(self.value(args[0], r, f"{key}[{i}]") for i, r in enumerate(raw))
            if len(raw) != len(args):
                self.fail(key, raw, f"expected a list of {len(args)} values")
            return tuple(self.value(a, r, f"{key}[{i}]") for i, (a, r) in enumerate(zip(args, raw)))
        if origin is dict:
            if not isinstance(raw, dict):
                self.fail(key, raw, "expected a mapping")
            return {str(k): self.value(args[1], v, _join(key, str(k))) for k, v in raw.items()}
        if dataclasses.is_dataclass(tp):
            return self.dataclass(tp, raw, key)
        if isinstance(tp, type) and issubclass(tp, Enum):
            choices = [e.value for e in tp]
            if raw not in choices:
                self.fail(key, raw, f"expected one of {', '.join(map(str, choices))}")
            return tp(raw)
        if tp is bool:
            if not isinstance(raw, bool):
                self.fail(key, raw, "expected true or false")
            return raw
        if tp is int:
            if isinstance(raw, bool) or not isinstance(raw, int):
                self.fail(key, raw, "expected an integer")
            return raw
        if tp is float:
            if isinstance(raw, str) and raw.strip().lower() in ("inf", ".inf", "+inf"):
                return math.inf
            if isinstance(raw, bool) or not isinstance(raw, (int, float)):
                self.fail(key, raw, "expected a number")
            try:
                number = float(raw)
            except OverflowError:  # an integer beyond the floats
                self.fail(key, raw, "too large a number")
            if math.isnan(number):
                self.fail(key, raw, "expected a number, not NaN")
            return number
        if tp is str:
            if not isinstance(raw, str):
                self.fail(key, raw, "expected a string")
            return raw
        if tp is Path:
            if not isinstance(raw, str) or not raw:
                self.fail(key, raw, "expected a path")
            return Path(raw)
        raise TypeError(f"unsupported field type {tp!r} at {key}")


def _fits(tp, raw) -> bool:
    """Whether a raw YAML value has the shape of type ``tp`` (to pick a union member)."""
    origin = typing.get_origin(tp)
    if isinstance(raw, dict):
        return dataclasses.is_dataclass(tp) or origin is dict or tp is Any
    if isinstance(raw, (list, tuple)):
        return origin is tuple or tp is Any
    if isinstance(raw, bool):
        return tp is bool
    if isinstance(raw, (int, float)):
        return tp in (int, float)
    if isinstance(raw, str):
        return tp in (str, Path) or (isinstance(tp, type) and issubclass(tp, Enum)) or tp is float
    return True


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name
