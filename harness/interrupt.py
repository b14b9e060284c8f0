"""Ctrl-C, wherever it lands: a SIGINT handler installed before anything else is imported.

Python leaves SIGINT ignored when it started ignored (a job started with ``&`` by a
non-interactive shell), and a library's bare ``except:`` can swallow the ``KeyboardInterrupt``
raised while it imports. Either way a trial used to run to the end and exit 0. The handler here
raises ``KeyboardInterrupt`` *and* remembers the press, so a command can ``check()`` again at the
points where it must stop (before a trial, at every step) and exit 130.

What comes before ``install()`` is the interpreter's own start-up (site packages, importing the
entry module: 0.03-0.1 s on a busy machine); a press there is Python's to handle.

A press can also land in code that cannot raise, such as a weakref callback of the import
system, and Python prints the ``KeyboardInterrupt`` there as "Exception ignored" with its
traceback. The press is remembered, so the next ``check()`` stops the command anyway; such a
report is left out (``_unraisable``), while any other exception's goes to Python's hook as
before.
"""

from __future__ import annotations

import signal
import sys

_pressed = False


def install() -> None:
    """Take SIGINT for this process (only the main thread can)."""
    signal.signal(signal.SIGINT, _handler)
    sys.unraisablehook = _unraisable


def _unraisable(report) -> None:
    """Drop the report of a Ctrl-C that landed where it could not be raised (it is remembered)."""
    if isinstance(report.exc_value, KeyboardInterrupt) and _pressed:
        return
    sys.__unraisablehook__(report)


def _handler(signum, frame) -> None:
    global _pressed
    _pressed = True
    raise KeyboardInterrupt


def pressed() -> bool:
    return _pressed


def check() -> None:
    """Raise ``KeyboardInterrupt`` if Ctrl-C was pressed, even if it was swallowed since."""
    if _pressed:
        raise KeyboardInterrupt
