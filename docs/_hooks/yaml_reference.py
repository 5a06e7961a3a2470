"""MkDocs hook: ``<!-- yaml-reference -->`` in a page becomes the reference of every YAML file
ikopt reads, rendered from the frozen dataclasses the loader reads them into: each key's type,
default, unit, value check and documentation, as the code declares them (so it cannot go stale).
"""

from __future__ import annotations

import dataclasses
import enum
import inspect
import posixpath
import re
import types
import typing
from pathlib import Path

PLACEHOLDER = "<!-- yaml-reference -->"
#: ``<!-- settings: IbgkpSettings -->`` in any page: that settings class's table alone
SETTINGS = re.compile(r"^<!-- settings: (?P<name>\w+) -->$", re.MULTILINE)
REFERENCE_PAGE = "reference/yaml.md"


def _front_schema():
    from ikopt.config.timing_front import TimingFrontYaml

    return TimingFrontYaml


def _files():
    """``(title, what, dataclass)`` of every top-level YAML file, then the planners' settings."""
    from ikopt.config import schema

    return [
        ("Problem file", "`problems/*.yaml`: `ikopt.load_problem`, the `problem:` of a run config",
         schema.ProblemYaml),
        ("Run config", "`configs/*.yaml`: `ikopt run`, `ikopt.load_run`", schema.RunYaml),
        ("Pareto config", "`ikopt pareto`, `ikopt.load_pareto`", schema.ParetoYaml),
        ("Front config", "`ikopt front`, `ikopt.config.timing_front.load_timing_front`",
         _front_schema()),
        ("Campaign config", "`ikopt campaign`, `ikopt.load_campaign`", schema.CampaignYaml),
        ("Workspace config", "`ikopt workspace`, `ikopt.load_workspace`", schema.WorkspaceYaml),
        ("KI file", "`ki.yaml`, written by `ikopt workspace`, read by PMCI's `ki_file`",
         schema.KiYaml),
    ]  # fmt: skip


def _planners():
    from ikopt.planners import PLANNERS

    return sorted((kind, cls.settings_class) for kind, cls in PLANNERS.items())


def _anchor(cls) -> str:
    return cls.__name__.lower()


def _is_record(tp) -> bool:
    return dataclasses.is_dataclass(tp) and isinstance(tp, type)


def _type_name(tp, nested: list, page: str = "") -> str:
    """``tp`` in words, with links to the nested records (appended to ``nested``)."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a, nested, page) for a in args if a is not type(None))
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"list of {_type_name(args[0], nested, page)}"
        return f"list of {len(args)}: " + ", ".join(_type_name(a, nested, page) for a in args)
    if origin is dict:
        return f"mapping {_type_name(args[0], nested, page)} → {_type_name(args[1], nested, page)}"
    if tp is typing.Any:
        return "any"
    if _is_record(tp):
        if tp not in nested:
            nested.append(tp)
        return f"[{tp.__name__}]({page}#{_anchor(tp)})"
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return " \\| ".join(f"`{e.value}`" for e in tp)
    if tp is Path:
        return "path"
    return getattr(tp, "__name__", str(tp))


def _default(f: dataclasses.Field) -> str:
    if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
        return "required"
    value = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    if _is_record(type(value)):
        return "its defaults"
    if isinstance(value, enum.Enum):
        value = value.value
    if value is None:
        return "none"
    if value == "":
        return '`""`'
    if isinstance(value, tuple):
        value = list(value)
    return f"`{value}`"


def _check(f: dataclasses.Field) -> str:
    check = f.metadata.get("check")
    if check is None:
        return ""
    words = {"positive": "> 0", "non_negative": ">= 0"}.get(getattr(check, "__name__", ""), "")
    reason = f.metadata.get("reason", "")
    return f"{words} ({reason})" if words and reason else words or reason


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _cross_field_checks(cls) -> str:
    """The docstring of ``cls.validate`` when the class declares its own (checks across keys)."""
    validate = cls.__dict__.get("validate")
    doc = validate.__doc__ if validate is not None else None  # its own, not the base's
    return f"Checks across keys: {' '.join(doc.split())}" if doc else ""


def _record(cls, nested: list, page: str = "", heading: bool = True) -> list[str]:
    """The table of ``cls``'s keys; ``page`` is the link to the YAML reference page from the
    page that shows the table (empty on that page)."""
    hints = typing.get_type_hints(cls)
    lines = [f"### {cls.__name__} {{#{_anchor(cls)}}}", ""] if heading else []
    doc = inspect.getdoc(cls) or ""
    if doc and not doc.startswith(f"{cls.__name__}("):  # a dataclass's generated signature
        lines += [" ".join(doc.split()), ""]
    checks = _cross_field_checks(cls)
    if checks:
        lines += [checks, ""]
    lines += [
        "| key | type | default | unit | check | what |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        lines.append(
            f"| `{f.name}` | {_type_name(hints[f.name], nested, page)} | {_cell(_default(f))} "
            f"| {_cell(f.metadata.get('unit', ''))} | {_cell(_check(f))} "
            f"| {_cell(f.metadata.get('doc', ''))} |"
        )
    return [*lines, ""]


def _section(title: str, what: str, cls, done: set) -> list[str]:
    """``cls`` and every record it nests that no earlier section showed."""
    lines = [f"## {title}", "", what, ""]
    queue = [cls]
    while queue:
        record = queue.pop(0)
        if record in done:
            continue
        done.add(record)
        nested: list = []
        lines += _record(record, nested)
        queue += [n for n in nested if n not in done]
    return lines


def render() -> str:
    done: set = set()
    lines: list[str] = []
    for title, what, cls in _files():
        lines += _section(title, what, cls, done)
    lines += [
        "## Planner settings",
        "",
        "A run config's `planner:` mapping holds `kind` and the keys of that planner's "
        "settings; the same classes take the same keys as keyword arguments in Python "
        "(`ikopt.plan(problem, kind, **settings)`).",
        "",
    ]
    for kind, cls in _planners():
        lines += [f"`kind: {kind}`: [{cls.__name__}](#{_anchor(cls)})", ""]
    for _, cls in _planners():
        lines += _section(f"`{cls.__name__}`", "", cls, done)[2:]
    return "\n".join(lines)


def _settings_classes() -> dict:
    from ikopt.config import schema

    classes = {cls.__name__: cls for _, cls in _planners()}
    classes.update({name: obj for name, obj in vars(schema).items() if _is_record(obj)})
    return classes


def render_settings(name: str, page_uri: str) -> str:
    """The key table of the settings class ``name``, its links into the YAML reference page."""
    classes = _settings_classes()
    if name not in classes:
        raise KeyError(f"{page_uri}: no settings class {name!r} (known: {sorted(classes)})")
    link = posixpath.relpath(REFERENCE_PAGE, posixpath.dirname(page_uri) or ".")
    return "\n".join(_record(classes[name], [], page=link, heading=False))


def on_page_markdown(markdown: str, page, config, files) -> str:
    uri = page.file.src_uri
    markdown = SETTINGS.sub(lambda m: render_settings(m.group("name"), uri), markdown)
    if PLACEHOLDER not in markdown:
        return markdown
    return markdown.replace(PLACEHOLDER, render())
