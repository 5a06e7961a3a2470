"""Griffe extension for the API reference: the package's docstrings use Sphinx roles
(``:class:`Problem```, ``:func:`~ikopt.plan```) and double-backquoted literals; shown as
Markdown they become plain code (``Problem``, ``plan``)."""

from __future__ import annotations

import re

import griffe

ROLE = re.compile(r":(?:class|func|meth|mod|attr|data|exc|obj):`~?([^`]+)`")
LITERAL = re.compile(r"``([^`]+)``")


def to_markdown(text: str) -> str:
    """``text`` with Sphinx roles and RST literals as Markdown code spans."""
    text = ROLE.sub(lambda m: f"`{m.group(1)}`", text)
    return LITERAL.sub(lambda m: f"`{m.group(1)}`", text)


class RstRoles(griffe.Extension):
    def on_instance(self, *, node, obj, agent, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = to_markdown(obj.docstring.value)
