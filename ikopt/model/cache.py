"""A disk cache of the transcription's built per-node derivative functions, and their compiled C
code.

Building the per-node Jacobian and Hessian of a 7-joint arm takes seconds, and compiling them
with the system C compiler longer still; both depend only on the per-node function (robot model,
task, cost, path constraints), not on the grid. Entries are keyed by a SHA-256 of the per-node
function's CasADi serialisation (which changes with any of those), the CasADi version and this
module's format number (compiled files also by the compiler command), so one entry serves every level and every
later process.

* Location: ``$IKOPT_CACHE_DIR``, else ``$XDG_CACHE_HOME/ikopt``, else ``~/.cache/ikopt``;
  ``IKOPT_CACHE_DIR=off`` disables the cache (everything is built in memory, nothing compiled).
* Compiled code: ``$IKOPT_CC`` (default: ``gcc``, else ``cc``, when on the PATH) with
  ``$IKOPT_CFLAGS`` (default ``-O0`` for the NLP's node derivatives: measured in BENCHMARKS.md,
  higher levels compile much longer for a small gain; :data:`EVALUATION_FLAGS` for the small
  evaluation-only batch functions); ``IKOPT_COMPILE=0`` keeps the interpreted functions. The interpreted
  SX functions are the fallback whenever no compiler is found or compiling fails. PMKE's
  prediction solve (:mod:`ikopt.local.prediction_solver`) is compiled through the same cache
  (``IKOPT_COMPILE_PREDICTION=0`` keeps it interpreted).
* Concurrency: every file is written under a temporary name in the cache folder and moved into
  place with ``os.replace``, so readers see a whole file or none; two processes filling one
  entry both write complete files, and the last one wins.
* A file that does not load (truncated, corrupt) logs a warning and is rebuilt.
* A cache folder that cannot be used (not writable, full, read-only, under a file) logs one
  warning naming it, and the process goes on without the cache (built in memory, interpreted);
  a write that fails later (a full disk) logs a warning and the entry is not stored.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shlex
import shutil
import subprocess
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import casadi as ca

from ikopt.files import atomic_write

log = logging.getLogger(__name__)

#: Bump when the cached functions' meaning changes.
FORMAT = 1

#: Flags of the evaluation-only batch functions (:class:`ikopt.model.batch.BatchFunction`: the
#: candidates' rollout terms, projection and scoring, a few hundred to a thousand instructions):
#: measured on the Panda pose line, -O2 evaluates the rollout terms 4.1x, the scoring 3.3x and
#: the projection 3.6x faster than -O0 for 0.1-0.3 s more compile time each, bit for bit the
#: same numbers (no fused multiply-add: ``-ffp-contract=off``); ``$IKOPT_CFLAGS`` overrides.
EVALUATION_FLAGS = "-O2 -ffp-contract=off"

_MEMO: dict[str, tuple[list[ca.Function], list[ca.Function] | None, str]] = {}


def cache_dir() -> Path | None:
    """The cache folder, or None when the cache is off (``IKOPT_CACHE_DIR=off``)."""
    value = os.environ.get("IKOPT_CACHE_DIR", "").strip()
    if value.lower() in ("off", "none", "0"):
        return None
    if value:
        return Path(value).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(xdg) if xdg else Path.home() / ".cache") / "ikopt"


#: The cache folders checked in this process: whether each is usable.
_USABLE: dict[str, bool] = {}


def usable_dir() -> Path | None:
    """:func:`cache_dir` when it can be made and written to; else None, with one warning
    naming the folder and the reason (the run goes on uncached)."""
    folder = cache_dir()
    if folder is None:
        return None
    if _USABLE.get(str(folder)) is False:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)  # again each time: it may have been removed
        if str(folder) not in _USABLE:
            fd, probe = tempfile.mkstemp(prefix=".probe.", dir=folder)
            os.close(fd)
            os.unlink(probe)
        _USABLE[str(folder)] = True
    except OSError as exc:
        _USABLE[str(folder)] = False
        log.warning("the cache folder %s is not usable (%s): running without the cache "
                    "(set IKOPT_CACHE_DIR to a writable folder, or to off)",
                    folder, exc.strerror or exc)  # fmt: skip
        return None
    return folder


def _store(path: Path, data: bytes) -> None:
    """Write a cache file; a failure (a full disk) is a warning: the entry is not stored."""
    try:
        atomic_write(path, data)
    except OSError as exc:
        log.warning("cannot write the cache file %s (%s): not cached", path, exc.strerror or exc)


def switched_off(variable: str) -> bool:
    """Whether the environment variable is set to 0, off, no or false."""
    return os.environ.get(variable, "1").strip().lower() in ("0", "off", "no", "false")


def compiler(default_flags: str = "-O0") -> list[str] | None:
    """The C compiler command with its flags (``$IKOPT_CFLAGS``, else ``default_flags``), or
    None (none found, or ``IKOPT_COMPILE=0``)."""
    if switched_off("IKOPT_COMPILE"):
        return None
    cc = os.environ.get("IKOPT_CC", "").strip()
    cc = cc or shutil.which("gcc") or shutil.which("cc") or ""
    if not cc:
        return None
    flags = shlex.split(os.environ.get("IKOPT_CFLAGS", default_flags))
    return [cc, *flags]


def describe() -> str:
    """One line for ``ikopt info``: where the cache is and whether compiled code is active."""
    folder, cc = cache_dir(), compiler()
    if folder is None:
        return "NLP derivatives: interpreted CasADi SX (cache off: IKOPT_CACHE_DIR=off)"
    why = "IKOPT_COMPILE=0" if switched_off("IKOPT_COMPILE") else "no C compiler"
    how = f"compiled C ({' '.join(cc)})" if cc else f"interpreted CasADi SX ({why})"
    return f"NLP derivatives: {how}, cache {folder}"


def _key(node_fn: ca.Function) -> str:
    h = hashlib.sha256()
    h.update(f"ikopt-node-derivatives {FORMAT} casadi {ca.__version__}\n".encode())
    h.update(node_fn.serialize().encode())
    return h.hexdigest()[:32]


def _compiled_key(key: str, cc: list[str]) -> str:
    return hashlib.sha256(f"{key} {json.dumps(cc)}".encode()).hexdigest()[:32]


def _load_serialized(path: Path, names: Sequence[str]) -> list[ca.Function] | None:
    if not path.exists():
        return None
    try:
        stored = json.loads(path.read_text())
        if stored.get("format") != FORMAT:
            raise ValueError(f"format {stored.get('format')} is not {FORMAT}")
        return [ca.Function.deserialize(stored["functions"][n]) for n in names]
    except Exception as exc:  # any unreadable file is rebuilt
        log.warning("cache file %s does not load (%s); rebuilding it", path, exc)
        return None


def _compile(folder: Path, key: str, functions: Sequence[ca.Function], cc: list[str]) -> Path:
    """Generate one C file of ``functions`` and compile it into ``folder/key.so`` (atomic)."""
    so = folder / f"{key}.so"
    with tempfile.TemporaryDirectory(dir=folder, prefix=f"{key}.build.") as tmp:
        gen = ca.CodeGenerator(f"ikopt_{key}.c", {"with_header": False})
        for f in functions:
            gen.add(f)
        source = gen.generate(tmp + os.sep)
        out = Path(tmp) / f"{key}.so"
        subprocess.run(
            [*cc, "-shared", "-fPIC", source, "-o", str(out)],
            check=True, capture_output=True, text=True,
        )  # fmt: skip
        os.replace(out, so)
    return so


def _load_compiled(
    so: Path, names: Sequence[str], finite_differences: Sequence[str] = ()
) -> list[ca.Function] | None:
    if not so.exists():
        return None
    try:
        return [ca.external(n, str(so), {"enable_fd": n in finite_differences}) for n in names]
    except Exception as exc:
        log.warning("compiled cache file %s does not load (%s); rebuilding it", so, exc)
        return None


def node_functions(
    node_fn: ca.Function,
    names: Sequence[str],
    build: Callable[[], list[ca.Function]],
    compiled: bool | None = None,
    finite_differences: Sequence[str] = (),
) -> tuple[list[ca.Function], list[ca.Function] | None, str]:
    """The functions ``build()`` returns (named ``names``, derived from ``node_fn`` alone), from
    the cache when it holds them, else built and stored; compiled to C when ``compiled`` (None:
    whenever a compiler is available and the cache is on). Returns the interpreted SX functions
    (differentiable), the compiled ones (not differentiable; None when not compiled) and how they
    were obtained: "built", "cache", "memory", plus "+compiled" / "+compiled (cache)". The
    compiled functions named in ``finite_differences`` are loaded with CasADi's finite-difference
    derivatives enabled (for a caller that must declare a derivative it never evaluates)."""
    folder = usable_dir()
    cc = compiler() if compiled is not False and folder is not None else None
    if compiled and cc is None:
        log.info("no C compiler (or the cache is off): the interpreted functions are used")
    key = _key(node_fn)
    memo = key if cc is None else _compiled_key(key, cc) + " fd " + ",".join(finite_differences)
    if memo in _MEMO:
        interpreted, native, how = _MEMO[memo]
        return interpreted, native, "memory" + ("+compiled" if native else "")
    native = None
    if folder is None:
        functions, how = build(), "built"
    else:
        path = folder / f"{key}.casadi.json"
        functions = _load_serialized(path, names)
        how = "cache"
        if functions is None:
            functions, how = build(), "built"
            stored = {"format": FORMAT, "functions": {f.name(): f.serialize() for f in functions}}
            _store(path, json.dumps(stored).encode())
        if cc is not None:
            so_key = _compiled_key(key, cc)
            loaded = _load_compiled(folder / f"{so_key}.so", names, finite_differences)
            tag = "+compiled (cache)"
            if loaded is None:
                tag = "+compiled"
                try:
                    so = _compile(folder, so_key, functions, cc)
                    loaded = _load_compiled(so, names, finite_differences)
                except (OSError, subprocess.CalledProcessError) as exc:
                    log.warning("compiling the node derivatives failed (%s); interpreted", exc)
            if loaded is not None:
                native, how = loaded, how + tag
    _MEMO[memo] = (functions, native, how)
    return functions, native, how


def compiled(fn: ca.Function, default_flags: str = "-O0", batch: int | None = None) -> ca.Function:
    """``fn`` compiled to C through the cache (for evaluation only: the compiled function has
    no derivatives; flags ``$IKOPT_CFLAGS``, else ``default_flags``), or ``fn`` itself when the
    cache is off, no compiler is found or compiling fails. With ``batch``: ``fn`` mapped over
    ``batch`` columns (serial) and that loop compiled, keyed by ``fn``'s serialisation and the
    batch size (a map's own serialisation grows with the batch: 8.6 ms against 0.36 ms for
    IBGKP's 1,521 planar candidates)."""
    target = fn if batch is None else fn.map(batch, "serial")
    folder, cc = usable_dir(), compiler(default_flags)
    if folder is None or cc is None:
        return target
    h = hashlib.sha256(f"ikopt-function {FORMAT} casadi {ca.__version__}\n".encode())
    h.update(fn.serialize().encode())
    if batch is not None:
        h.update(f"\nmap serial {batch}".encode())
    memo = _compiled_key(h.hexdigest()[:32], cc)
    if memo in _MEMO:
        return _MEMO[memo][1][0]
    loaded = _load_compiled(folder / f"{memo}.so", [target.name()])
    if loaded is None:
        try:
            loaded = _load_compiled(_compile(folder, memo, [target], cc), [target.name()])
        except (OSError, subprocess.CalledProcessError) as exc:
            log.warning("compiling %s failed (%s); interpreted", target.name(), exc)
    out = loaded[0] if loaded else target
    _MEMO[memo] = ([target], [out], "compiled")
    return out


def clear_memory() -> None:
    """Forget the functions held in this process (tests: force the disk path)."""
    _MEMO.clear()
