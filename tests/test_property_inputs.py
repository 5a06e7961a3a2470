"""Generated bad input (Hypothesis): the YAML loaders and ``ikopt validate`` take mutated
configs (a value replaced by another type, NaN, inf, a huge number, a deep or empty structure;
a key dropped or added), text with duplicate keys or deep nesting, and random bytes. Whatever
they get: no traceback, no hang, exit status 0 or 2, and on 2 exactly one line on stderr
(``ikopt: error: FILE: KEY = VALUE: reason``); in Python a loaded object or an ``IkoptError``.

The default profile runs a few examples per test (the suite stays quick); the ``fuzz`` profile
(tests/conftest.py) runs 2,000 in all::

    python -m pytest tests/test_property_inputs.py --hypothesis-profile=fuzz -p no:cacheprovider
"""

from __future__ import annotations

import contextlib
import copy
import io
import logging
import signal
import tempfile
from pathlib import Path

import yaml
from hypothesis import given
from hypothesis import strategies as st

from ikopt.cli import main
from ikopt.config.loader import load_any
from ikopt.errors import IkoptError

ROOT = Path(__file__).resolve().parents[1]
#: Configs every example starts from (problem paths made absolute: the copies sit elsewhere).
BASES = {
    "problem": ROOT / "problems" / "validation_line.yaml",
    "chain": ROOT / "problems" / "custom_chain_line.yaml",
    "ibgkp": ROOT / "configs" / "validation_ibgkp.yaml",
    "local": ROOT / "configs" / "local_lsv.yaml",
    "pareto": ROOT / "configs" / "pareto_ke_torque.yaml",
}
#: A hang guard per example [s]: far above any example's time; SIGALRM ends one that hangs.
HANG_S = 60


def _base(name: str) -> dict:
    path = BASES[name]
    data = yaml.safe_load(path.read_text())
    if "problem" in data:
        data["problem"] = str((path.parent / data["problem"]).resolve())
    return data


DOCS = {name: _base(name) for name in BASES}
FOLDER = Path(tempfile.mkdtemp(prefix="ikopt-property-"))

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**6), max_value=10**6),
    st.integers(min_value=10**300, max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e308, -1e-300, 1e-12, "inf", ".nan", "robot", "planar3r", "line",
                     "kinetic_energy", "", "  ", "~", "2.0", "yes", "../", "/dev/null"]),
    st.text(max_size=12),
)  # fmt: skip


def _containers(inner):
    return st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)


values = st.recursive(scalars, _containers, max_leaves=10)


def _paths(data, prefix=()) -> list[tuple]:
    """Every key path of a nested mapping/list (the places a mutation may hit)."""
    out = [prefix]
    if isinstance(data, dict):
        for key, value in data.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            out += _paths(value, (*prefix, i))
    return out


#: Numbers at the edges: where overflow, underflow and rounding live.
EXTREMES = st.sampled_from([1e308, -1e308, float("inf"), float("-inf"), float("nan"), 0.0, -0.0,
                            5e-324, 1e-300, 10**400, 2**63, -(2**63), 1e6, 1e-6])  # fmt: skip


def _mutate(doc: dict, draw) -> dict:
    """One to three mutations: replace a value (by any value, or a number by an extreme one),
    drop a key, add an unknown key."""
    doc = copy.deepcopy(doc)
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = doc
        for part in path[:-1]:
            parent = parent[part]
        numeric = isinstance(parent[path[-1]], (int, float))
        op = draw(st.sampled_from(["replace", "replace", "drop", "add"]
                                  + ["extreme"] * 3 * numeric))  # fmt: skip
        if op == "extreme":
            parent[path[-1]] = draw(EXTREMES)
        elif op == "replace":
            parent[path[-1]] = draw(values)
        elif op == "drop":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(values)
        else:
            parent.append(draw(values))
    return doc


class Hang(Exception):
    pass


@contextlib.contextmanager
def _hang_guard():
    def fire(signum, frame):
        raise Hang(f"an example ran over {HANG_S} s")

    old = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, HANG_S)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


class _Records(logging.Handler):
    """The warnings logged while a command runs (each must be one line)."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def _validate(path: Path) -> None:
    """``ikopt validate PATH`` in this process: 0 with one line on stdout, or 2 with one line
    ``ikopt: error: ...`` on stderr; every warning one line."""
    out, err, records = io.StringIO(), io.StringIO(), _Records()
    logging.getLogger().addHandler(records)
    try:
        with _hang_guard(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = main(["validate", str(path)])
    finally:
        logging.getLogger().removeHandler(records)
    errors = err.getvalue()
    assert "Traceback" not in errors, errors
    assert status in (0, 2), errors
    lines = [line for line in errors.splitlines() if line.strip()]
    if status == 2:
        assert len(lines) == 1 and lines[0].startswith("ikopt: error: "), errors
    else:
        assert len(out.getvalue().strip().splitlines()) == 1, out.getvalue()
    assert all("\n" not in m for m in records.messages), records.messages


def _load(path: Path) -> None:
    """The Python loader: a config object or an IkoptError, nothing else."""
    with _hang_guard(), contextlib.suppress(IkoptError):
        load_any(path)


def _write(name: str, payload: bytes) -> Path:
    path = FOLDER / f"{name}.yaml"
    path.write_bytes(payload)
    return path


@given(data=st.data(), base=st.sampled_from(sorted(DOCS)), cli=st.booleans())
def test_mutated_configs_get_one_line_or_load(data, base, cli):
    doc = _mutate(DOCS[base], data.draw)
    path = _write("mutated", yaml.safe_dump(doc, allow_unicode=True).encode("utf-8"))
    (_validate if cli else _load)(path)


@given(payload=st.binary(max_size=200))
def test_random_bytes_get_one_line(payload):
    _validate(_write("bytes", payload))


@given(
    base=st.sampled_from(sorted(DOCS)),
    line=st.integers(min_value=0, max_value=40),
    depth=st.integers(min_value=1, max_value=200),
    kind=st.sampled_from(["duplicate", "flow", "block", "alias"]),
)
def test_duplicate_keys_and_deep_nesting_get_one_line(base, line, depth, kind):
    text = yaml.safe_dump(DOCS[base])
    lines = text.splitlines()
    if kind == "duplicate":  # a line given twice: a duplicate key, or a list item twice
        k = line % len(lines)
        lines.insert(k, lines[k])
    elif kind == "flow":
        lines.append("description: " + "[" * depth + "]" * depth)
    elif kind == "block":
        lines.append("extra:")
        lines += [" " * (i + 1) + f"k{i}:" for i in range(depth)] + [" " * (depth + 1) + "x"]
    else:  # aliases multiplying: depth levels of 10 references each
        lines.append("a0: &a0 [x, x, x, x, x, x, x, x, x, x]")
        lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, depth % 9 + 1)]
    _validate(_write("text", ("\n".join(lines) + "\n").encode("utf-8")))
