"""The ``ikopt`` console script: SIGINT, SIGTERM and SIGHUP handled from its first line, then
:func:`ikopt.cli.main`.

Importing the command (numpy, CasADi, Pinocchio) takes a second or more; a signal in that time
(or while the arguments are read) used to end the process silently with 143, or with a
``KeyboardInterrupt`` traceback for Ctrl-C. Here it ends it with one line and the documented
status, 128 + the signal; nothing has been written yet. While a command runs, its own handlers
(:func:`ikopt.cli.main`) take over.
"""

from __future__ import annotations

import signal
import sys

#: The signals handled from the start; the exit status is 128 + the signal's number.
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _interrupted(signum: int, frame) -> None:
    print(f"ikopt: interrupted ({signal.Signals(signum).name})", file=sys.stderr)
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    """Install the handlers (but for a signal the caller ignores), then run the command."""
    for s in SIGNALS:
        if signal.getsignal(s) not in (signal.SIG_IGN, None):
            signal.signal(s, _interrupted)
    from ikopt.cli import main as command

    return command(argv)
