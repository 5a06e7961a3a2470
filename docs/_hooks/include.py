"""MkDocs hook: a page holding ``<!-- include: FILE.md -->`` shows the repository's root file
FILE.md (REPRODUCTION.md, BENCHMARKS.md, ERRATA.md) in its place, so the site never holds a copy.

The root files are written for GitHub, relative to the repository root; their links are
rewritten for the page: ``docs/X`` becomes ``X`` relative to the page, a root Markdown file that
is a site page (``ERRATA.md``, ...) becomes that page, and a plain mention of ``ERRATA.md``
becomes a link to the errata page.
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
INCLUDE = re.compile(r"^<!-- include: (?P<name>[A-Za-z0-9_.-]+\.md) -->$", re.MULTILINE)
# root Markdown file -> the site page that shows it
PAGES = {
    "README.md": "index.md",
    "REPRODUCTION.md": "reproduction.md",
    "BENCHMARKS.md": "benchmarks.md",
    "ERRATA.md": "errata.md",
}
LINK = re.compile(r"\]\((?P<target>[^)\s]+)\)")
ERRATA_MENTION = re.compile(r"(?<![\[/\w])ERRATA\.md(?![\]\w])")


def _relative(target: str, page: str) -> str:
    """``target`` (a path inside docs/) as a link from ``page`` (also inside docs/)."""
    return posixpath.relpath(target, posixpath.dirname(page) or ".")


def rewrite_links(text: str, page: str) -> str:
    """The root file's links and ERRATA.md mentions, as links from the site page ``page``."""

    def link(match: re.Match) -> str:
        target = match.group("target")
        path, _, anchor = target.partition("#")
        if path.startswith("docs/"):
            path = _relative(path[len("docs/") :], page)
        elif path in PAGES:
            path = _relative(PAGES[path], page)
        else:
            return match.group(0)
        return f"]({path}{'#' + anchor if anchor else ''})"

    text = LINK.sub(link, text)
    if page != PAGES["ERRATA.md"]:
        errata = _relative(PAGES["ERRATA.md"], page)
        text = ERRATA_MENTION.sub(f"[ERRATA.md]({errata})", text)
    return text


def _outside_code(text: str, change) -> str:
    """``change`` applied to the parts of ``text`` outside fenced code blocks and inline code."""
    parts = re.split(r"(```.*?```|`[^`\n]*`)", text, flags=re.DOTALL)
    return "".join(p if i % 2 else change(p) for i, p in enumerate(parts))


def on_page_markdown(markdown: str, page, config, files) -> str:
    def include(match: re.Match) -> str:
        name = match.group("name")
        text = (ROOT / name).read_text(encoding="utf-8")
        return _outside_code(text, lambda part: rewrite_links(part, page.file.src_uri))

    return INCLUDE.sub(include, markdown)
