"""The problems, configs and examples shipped inside the package (``ikopt/data``), by name.

A built-in name is a shipped file's path under ``configs/`` or ``problems/`` without ``.yaml``:
``quickstart``, ``global/case_1a``, ``validation_line``, ``chapter6/c1_line_pi_010``. Every
loader takes one where it takes a file (:func:`resolve`): an existing file always wins, so a
path works as before; a name that is neither a file nor built in is refused with the closest
names. Examples are Python scripts: :func:`example_names` lists them, :func:`copy_example`
writes one into a folder of the user's without replacing a file there.

A clone's top-level ``problems/``, ``configs/`` and ``examples/`` are links to the same folders,
so there is one copy of every file.
"""

from __future__ import annotations

import difflib
from importlib import resources
from pathlib import Path

from ikopt.errors import ConfigError

#: The kinds of shipped YAML files, in the order :func:`resolve` looks them up.
KINDS = ("configs", "problems")


def data_dir() -> Path:
    """The folder of the shipped files (``ikopt/data`` of the installed package)."""
    return Path(str(resources.files("ikopt") / "data"))


def names(kind: str) -> list[str]:
    """The built-in names of ``kind`` (``configs`` or ``problems``), sorted."""
    root = data_dir() / kind
    return sorted(p.relative_to(root).with_suffix("").as_posix() for p in root.rglob("*.yaml"))


def builtin_path(name: str, kinds: tuple[str, ...] = KINDS) -> Path | None:
    """The shipped file called ``name`` (``.yaml`` optional) in the first of ``kinds`` that has
    one, or None."""
    stem = name[:-5] if name.endswith(".yaml") else name
    if not stem or stem.startswith(("/", ".")) or "\\" in stem or ".." in stem.split("/"):
        return None
    for kind in kinds:
        path = data_dir() / kind / f"{stem}.yaml"
        if path.is_file():
            return path
    return None


def resolve(path: str | Path, kinds: tuple[str, ...] = KINDS) -> Path:
    """``path`` when it is a file (or anything but a bare name: the loader then reports it),
    else the built-in file of that name; refuses a name that is neither, with the closest
    built-in names."""
    path = Path(path)
    if path.exists():
        return path
    found = builtin_path(path.as_posix(), kinds)
    if found is not None:
        return found
    text = path.as_posix()
    if path.suffix.lower() in (".yml", ".yaml") and "/" in text:
        raise ConfigError(text, "<file>", text, "no such file")
    known = [n for kind in kinds for n in names(kind)]
    close = difflib.get_close_matches(text.removesuffix(".yaml"), known, n=3, cutoff=0.5)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    raise ConfigError(text, "<file>", text,
                      f"no such file, nor a built-in name (ikopt configs lists them){hint}")  # fmt: skip


# -- examples ----------------------------------------------------------------------------------
def examples_dir() -> Path:
    return data_dir() / "examples"


def example_names() -> list[str]:
    """The shipped examples' names (their file names without ``.py``), sorted."""
    return sorted(p.stem for p in examples_dir().glob("*.py") if not p.name.startswith("_"))


def example_summary(name: str) -> str:
    """The first sentence of example ``name``'s docstring."""
    text = example_path(name).read_text(encoding="utf-8")
    if not text.startswith('"""'):
        return ""
    return _first_sentence(text.split('"""', 2)[1].split("\n\n")[0])


def _first_sentence(text: str) -> str:
    text = " ".join(text.split())
    end = text.find(". ")
    return text if end < 0 else text[: end + 1]


def example_path(name: str) -> Path:
    """The shipped file of example ``name`` (``.py`` optional); refuses an unknown name."""
    stem = name.removesuffix(".py")
    if stem not in example_names():
        close = difflib.get_close_matches(stem, example_names(), n=3, cutoff=0.5)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise ConfigError("command line", "NAME", name,
                          f"no such example (ikopt examples lists them){hint}")  # fmt: skip
    return examples_dir() / f"{stem}.py"


def copy_example(name: str, folder: str | Path = ".") -> Path:
    """Copy example ``name`` into ``folder`` (made when missing) as ``NAME.py``; refuses when a
    file of that name is there already (nothing replaced: the file is created exclusively, and
    removed again if writing it fails)."""
    source = example_path(name)
    folder = Path(folder)
    target = folder / source.name
    if folder.exists() and not folder.is_dir():
        raise ConfigError("command line", "DIR", str(folder), "exists and is not a folder")
    created = False
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with target.open("xb") as stream:
            created = True
            stream.write(source.read_bytes())
    except FileExistsError:
        raise ConfigError("command line", "DIR", str(target),
                          "exists already: not replaced (remove it or copy into another folder)"
                          ) from None  # fmt: skip
    except OSError as exc:
        if created:
            target.unlink(missing_ok=True)
        raise ConfigError("command line", "DIR", str(folder),
                          f"cannot be written ({exc.strerror})") from None  # fmt: skip
    return target
