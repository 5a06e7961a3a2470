"""MkDocs hook: ``<!-- cli-reference -->`` in a page becomes the reference of every ``ikopt``
command, rendered from the command line's own argparse parser (so it cannot go stale)."""

from __future__ import annotations

import argparse

PLACEHOLDER = "<!-- cli-reference -->"


def _parser() -> argparse.ArgumentParser:
    from ikopt import cli

    return cli._parser()


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    """``(name, help, parser)`` of every subcommand, in the order the parser adds them."""
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            out += [(name, helps.get(name, ""), sub) for name, sub in action.choices.items()]
    return out


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _argument_row(action: argparse.Action) -> str | None:
    if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
        return None
    if action.option_strings:
        name = ", ".join(f"`{o}`" for o in action.option_strings)
        if action.nargs != 0:
            name += f" `{action.metavar or action.dest.upper()}`"
    else:
        name = f"`{action.metavar or action.dest.upper()}`"
    kind = "flag" if action.nargs == 0 else getattr(action.type, "__name__", "str")
    if action.choices and not isinstance(action.choices, dict):
        kind = " \\| ".join(f"`{c}`" for c in action.choices)
    if action.required or not action.option_strings:
        default = "required"
    elif action.nargs == 0 or action.default is None:
        default = ""
    else:
        default = f"`{action.default}`"
    return f"| {name} | {kind} | {default} | {_cell(action.help or '')} |"


def _arguments_table(parser: argparse.ArgumentParser) -> list[str]:
    rows = [r for r in map(_argument_row, parser._actions) if r]
    if not rows:
        return []
    return ["| argument | type | default | what |", "| --- | --- | --- | --- |", *rows, ""]


def render() -> str:
    """The Markdown reference of the ``ikopt`` command and each of its subcommands."""
    from ikopt import cli

    parser = _parser()
    lines = [
        " ".join(cli.__doc__.split("\n\n", 1)[1].split()),
        "",
        "```text",
        parser.format_usage().strip(),
        "```",
        "",
        *_arguments_table(parser),
    ]
    for name, help_, sub in _subcommands(parser):
        lines += [
            f"## `ikopt {name}`",
            "",
            _cell(help_[:1].upper() + help_[1:]) + ".",
            "",
            "```text",
            sub.format_usage().strip(),
            "```",
            "",
            *_arguments_table(sub),
        ]
    return "\n".join(lines)


def on_page_markdown(markdown: str, page, config, files) -> str:
    if PLACEHOLDER not in markdown:
        return markdown
    return markdown.replace(PLACEHOLDER, render())
