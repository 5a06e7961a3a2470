"""A headless Chromium driven through the DevTools protocol over a pipe (standard library only):
load a page, collect its console errors and uncaught exceptions, take a screenshot.

``--remote-debugging-pipe`` makes Chromium read protocol messages from file descriptor 3 and
write to 4, each a JSON text ended by a NUL byte; the page is driven through a flat session
(``Target.attachToTarget`` with ``flatten``).
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import queue
import shutil
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",  # software WebGL (--use-gl=swiftshader in older Chromium)
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-gpu-sandbox",
    "--hide-scrollbars",
    "--mute-audio",
)


def find_chromium() -> str | None:
    """The Chromium (or Chrome) executable on PATH, or ``None``."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass
class PageRun:
    """What loading a page gave: console errors and exceptions (text), warnings, the PNG."""

    errors: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    png: bytes = b""


class Chromium:
    """One headless browser; use as a context manager, then :meth:`load` pages."""

    def __init__(self, executable: str, width: int = 1000, height: int = 700) -> None:
        self.width, self.height = width, height
        self._profile = tempfile.mkdtemp(prefix="ikopt-chromium-")
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()

        def wire() -> None:  # runs in the child before exec
            os.dup2(to_child_r, 3)
            os.dup2(from_child_w, 4)

        self._proc = subprocess.Popen(
            [executable, *FLAGS, "--remote-debugging-pipe", f"--user-data-dir={self._profile}",
             f"--window-size={width},{height}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            preexec_fn=wire, pass_fds=(3, 4),
        )  # fmt: skip
        os.close(to_child_r)
        os.close(from_child_w)
        self._next_id = 0
        self._messages: queue.Queue = queue.Queue()
        self._events: list[dict] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self._session = self._attach()

    # -- protocol --------------------------------------------------------------------------
    def _read(self) -> None:
        buffer = b""
        while True:
            try:
                chunk = os.read(self._from_child, 1 << 16)
            except OSError:
                break
            if not chunk:
                break
            buffer += chunk
            while b"\0" in buffer:
                text, buffer = buffer.split(b"\0", 1)
                self._messages.put(json.loads(text))
        self._messages.put(None)

    def send(self, method: str, params: dict | None = None, session: bool = True,
             timeout: float = 120.0) -> dict:  # fmt: skip
        """Send a command and wait for its answer (events meanwhile are kept)."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session and getattr(self, "_session", None):
            message["sessionId"] = self._session
        os.write(self._to_child, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            item = self._messages.get(timeout=max(0.01, deadline - time.monotonic()))
            if item is None:
                raise RuntimeError("chromium closed the DevTools pipe")
            if item.get("id") == self._next_id:
                if "error" in item:
                    raise RuntimeError(f"{method}: {item['error']}")
                return item.get("result", {})
            if "method" in item:
                self._events.append(item)

    def _pump(self, seconds: float) -> None:
        """Keep the events that arrive within ``seconds`` [s] (a poll's pause, never a wait
        for something to happen)."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            try:
                item = self._messages.get(timeout=left)
            except queue.Empty:
                return
            if item is None:
                raise RuntimeError("chromium closed the DevTools pipe")
            if "method" in item:
                self._events.append(item)

    def _wait_event(self, what: str, match, timeout: float) -> dict:
        """The first kept event for which ``match(event)`` holds, waiting for it up to
        ``timeout`` [s] (a generous deadline: the wait ends as soon as it comes)."""
        deadline = time.monotonic() + timeout
        while True:
            found = next((e for e in self._events if match(e)), None)
            if found is not None:
                return found
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no {what} within {timeout} s")
            self._pump(min(left, 0.1))

    def _attach(self) -> str:
        targets = self.send("Target.getTargets", session=False)["targetInfos"]
        pages = [t for t in targets if t["type"] == "page"]
        target = (
            pages[0]["targetId"]
            if pages
            else self.send("Target.createTarget", {"url": "about:blank"}, session=False)["targetId"]
        )
        info = self.send("Target.attachToTarget", {"targetId": target, "flatten": True},
                         session=False)  # fmt: skip
        return info["sessionId"]

    # -- pages --------------------------------------------------------------------------------
    def _navigate(self, url: str, timeout: float) -> None:
        """Open ``url`` and wait for that document's own load event (its loader's lifecycle
        event, so a late event of the page before cannot be taken for it)."""
        loader = self.send("Page.navigate", {"url": url}, timeout=timeout).get("loaderId")
        self._wait_event(
            f"load event of {url}",
            lambda e: (
                e["method"] == "Page.lifecycleEvent"
                and e["params"].get("name") == "load"
                and e["params"].get("loaderId") == loader
            ),
            timeout,
        )

    def _evaluate(self, expression: str, timeout: float):
        answer = self.send("Runtime.evaluate", {"expression": expression, "awaitPromise": True,
                                                "returnByValue": True}, timeout=timeout)  # fmt: skip
        return answer.get("result", {}).get("value")

    def _wait_ready(self, ready: str, timeout: float) -> None:
        """Wait until the page's ``ready`` expression (JavaScript) is true and two animation
        frames have been drawn after it (the scene its scripts built is on the screen), or
        until the page has thrown (its error is what the caller will see)."""
        deadline = time.monotonic() + timeout
        check = (f"Promise.resolve(Boolean({ready})).then(function (ok) {{ return ok && new "
                 "Promise(function (done) { requestAnimationFrame(function () { "
                 "requestAnimationFrame(function () { done(true); }); }); }); })")  # fmt: skip
        while not self._evaluate(check, max(1.0, deadline - time.monotonic())):
            if any(e["method"] == "Runtime.exceptionThrown" for e in self._events):
                return
            if time.monotonic() > deadline:
                raise TimeoutError(f"the page was not ready ({ready}) within {timeout} s")
            self._pump(0.05)

    def load(self, url: str, ready: str = "document.readyState === 'complete'",
             screenshot: bool = True, timeout: float = 120.0) -> PageRun:  # fmt: skip
        """Open ``url``, wait (up to ``timeout`` [s], a generous deadline) for its load event,
        for the JavaScript condition ``ready`` and for two animation frames drawn after it, and
        return its console errors, warnings and (optionally) a PNG screenshot."""
        for domain in ("Runtime", "Log", "Page"):
            self.send(f"{domain}.enable")
        self.send("Page.setLifecycleEventsEnabled", {"enabled": True})
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": self.width, "height": self.height, "deviceScaleFactor": 1,
                   "mobile": False})  # fmt: skip
        self._navigate("about:blank", timeout)
        self._events.clear()  # what the page before left behind
        self._navigate(url, timeout)
        self._wait_ready(ready, timeout)
        run = PageRun()
        if screenshot:
            shot = self.send("Page.captureScreenshot", {"format": "png"}, timeout=timeout)
            run.png = base64.b64decode(shot["data"])
        self._evaluate("0", timeout)  # the page's events sent before this answer are all kept
        for event in self._events:
            _classify(event, run)
        return run

    def close(self) -> None:
        with contextlib.suppress(RuntimeError, TimeoutError, queue.Empty, OSError):
            self.send("Browser.close", session=False, timeout=5.0)
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        for fd in (self._to_child, self._from_child):
            with contextlib.suppress(OSError):
                os.close(fd)
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> Chromium:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _classify(event: dict, run: PageRun) -> None:
    method, params = event["method"], event.get("params", {})
    if method == "Runtime.consoleAPICalled":
        text = " ".join(str(a.get("value", a.get("description", ""))) for a in params["args"])
        if params["type"] in ("error", "assert"):
            run.errors.append(f"console.{params['type']}: {text}")
        elif params["type"] == "warning":
            run.warnings.append(text)
    elif method == "Runtime.exceptionThrown":
        details = params["exceptionDetails"]
        description = details.get("exception", {}).get("description", details.get("text", ""))
        run.errors.append(f"exception: {description}")
    elif method == "Log.entryAdded":
        entry = params["entry"]
        if entry["level"] == "error":
            run.errors.append(f"{entry.get('source', 'log')}: {entry.get('text', '')}")
        elif entry["level"] == "warning":
            run.warnings.append(entry.get("text", ""))


def file_url(path: Path, fragment: str = "", tag: str = "") -> str:
    """The ``file://`` URL of ``path``; ``tag`` (a query) makes each load a new document."""
    url = Path(path).resolve().as_uri()
    return url + (f"?{tag}" if tag else "") + (f"#{fragment}" if fragment else "")
