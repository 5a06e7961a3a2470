"""MkDocs hook: the examples gallery, made by running every ``examples/*.py`` at build time.

Each example runs in its own process (``run_example.py`` beside this file, two at a time); its
page shows the docstring, the figures drawn from what it returned, what it printed, its run time
and its source. The pages and figures are generated files of the build (nothing is written into
docs/). ``IKOPT_DOCS_GALLERY=0`` skips running the examples (the pages then say so): for a quick
local preview only, never in CI.
"""

from __future__ import annotations

import ast
import json
import os
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
RUNNER = Path(__file__).with_name("run_example.py")
NAV_TITLE = "Examples"
INDEX = "gallery/index.md"
WORKERS = 2

_runs: dict[str, dict] = {}


def _examples() -> list[Path]:
    return sorted(EXAMPLES.glob("*.py"))


def _docstring(path: Path) -> str:
    return ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or path.stem


def _title(path: Path) -> str:
    """The docstring's first sentence (up to its first colon, full stop or blank line)."""
    first = " ".join(_docstring(path).split("\n\n")[0].split())
    return re.split(r"(?<=[A-Za-z0-9)])[.:] ", first + " ", maxsplit=1)[0].strip().rstrip(".:")


def _run(path: Path, out_dir: Path) -> dict:
    """Run one example in a fresh process; its figures, output and run time [s]."""
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, str(RUNNER), str(path), str(out_dir)],
        cwd=ROOT, env=env, capture_output=True, text=True,
    )  # fmt: skip
    if proc.returncode != 0:
        raise RuntimeError(f"examples/{path.name} failed in the gallery:\n{proc.stderr[-4000:]}")
    meta = json.loads((out_dir / "meta.json").read_text(encoding="utf-8"))
    meta["output"] = (out_dir / "output.txt").read_text(encoding="utf-8")
    meta["dir"] = out_dir
    return meta


def on_config(config):
    """List every example's page under the gallery's index in the nav."""
    pages = [INDEX, *({p.stem: f"gallery/{p.stem}.md"} for p in _examples())]
    for k, item in enumerate(config.nav or []):
        if isinstance(item, dict) and item.get(NAV_TITLE) == INDEX:
            config.nav[k] = {NAV_TITLE: pages}
    return config


def on_pre_build(config):
    _runs.clear()
    if os.environ.get("IKOPT_DOCS_GALLERY", "1") == "0":
        return
    work = Path(tempfile.mkdtemp(prefix="ikopt-gallery-"))
    paths = _examples()
    with ThreadPoolExecutor(WORKERS) as pool:
        metas = list(pool.map(lambda p: _run(p, work / p.stem), paths))
    _runs.update({p.stem: m for p, m in zip(paths, metas)})


def _page(path: Path) -> str:
    doc = _docstring(path)
    run = _runs.get(path.stem)
    lines = [f"# {_title(path)}", "", doc, ""]
    if run is None:
        lines += ["!!! note", "    Not run in this build (`IKOPT_DOCS_GALLERY=0`).", ""]
    else:
        if run["figures"]:
            lines += ["## Figures", ""]
        for fig in run["figures"]:
            lines += [f"![{fig['caption']}]({path.stem}/{fig['file']})", ""]
            if fig["caption"]:
                lines += [f"*{fig['caption']}*", ""]
        lines += [
            "## Output",
            "",
            f"What `python examples/{path.name}` printed when this page was built "
            f"({run['seconds']:.1f} s):",
            "",
            "```text",
            run["output"].rstrip() or "(nothing)",
            "```",
            "",
        ]
    lines += ["## Source", "", f"```python title=\"examples/{path.name}\"",
              path.read_text(encoding="utf-8").rstrip(), "```", ""]  # fmt: skip
    return "\n".join(lines)


def _index() -> str:
    lines = [
        "# Examples",
        "",
        "Every script in `examples/` is a short, complete use of the Python API; each is run by "
        "the test suite (`tests/test_examples.py`) and again when this site is built, and the "
        "figures on its page are drawn from that run.",
        "",
        "| example | what it shows |",
        "| --- | --- |",
    ]
    for path in _examples():
        lines.append(f"| [{path.stem}]({path.stem}.md) | {_title(path)} |")
    return "\n".join([*lines, ""])


def on_files(files, config):
    files.append(File.generated(config, INDEX, content=_index()))
    for path in _examples():
        files.append(File.generated(config, f"gallery/{path.stem}.md", content=_page(path)))
        run = _runs.get(path.stem)
        for fig in run["figures"] if run else []:
            content = (run["dir"] / fig["file"]).read_bytes()
            files.append(File.generated(config, f"gallery/{path.stem}/{fig['file']}",
                                        content=content))  # fmt: skip
    return files
