"""Faults the emulator injects, each aimed at exactly one countable event.

A fault hits the n-th occurrence of something that does not depend on the clock: the n-th
command of a given name sent to the joint controller, or the n-th tactile frame. (Counting all
replies would not do: how many ``state`` polls a move takes depends on timing.) So a fault
plan and a seed give the same run every time; the one exception is a fault on ``state`` past
its first occurrence, for the same reason.

Written ``KIND[:COMMAND]@N[+][=CODE]``; ``+`` means "and every later one too":

=========================  ================================================================
``no-reply:m@3``           the 3rd ``m`` is carried out but its reply never comes
``no-reply:pos@2+``        no reply to any ``pos`` from the 2nd on (a dead return path)
``garble:pos@1``           the reply to the 1st ``pos`` arrives with a corrupted byte
``drop-can-frame:p@2``     one 8-byte frame (or 8 bytes on TCP) of the 2nd ``p=`` reply is lost
``error:p@2=17``           the 2nd ``p=`` is refused with ``E17`` and not carried out
``drop-frame@2``           the 2nd tactile frame is never sent
``corrupt-frame@2``        the 2nd tactile frame arrives with a bad CRC
``stop-streaming@5``       streaming stops after 5 frames; restarting acquisition revives it
``stop-streaming@5+``      ... and nothing revives it
=========================  ================================================================
"""

from __future__ import annotations

import re
import threading
from collections import Counter
from dataclasses import dataclass
from typing import Iterable

from harness.errors import ConfigError

SDH_KINDS = ("no-reply", "garble", "drop-can-frame", "error")
DSA_KINDS = ("drop-frame", "corrupt-frame", "stop-streaming")
#: The joint controller's ASCII commands a fault can aim at (those ``emu_sdh`` answers).
SDH_COMMANDS = ("m", "p", "v", "a", "pos", "vel", "vlim", "alim", "p_min", "p_max", "state", "power", "temp",
                "ilim", "igrip", "ihold", "ver", "ver_date", "id", "sn", "numaxis", "get_duration", "stop", "con", "vp")
#: The largest occurrence a fault may name: a whole trial sends a few thousand commands.
MAX_OCCURRENCE = 1_000_000
_SYNTAX = re.compile(r"^([a-z-]+)(?::([a-z_]+))?@(\d+)(\+?)(?:=(\d+))?$")


@dataclass(frozen=True)
class Fault:
    kind: str
    at: int = 1
    command: str | None = None
    onwards: bool = False
    code: int = 17

    def hits(self, n: int) -> bool:
        return n == self.at or (self.onwards and n >= self.at)

    def __str__(self) -> str:
        target = f":{self.command}" if self.command else ""
        code = f"={self.code}" if self.kind == "error" else ""
        return f"{self.kind}{target}@{self.at}{'+' if self.onwards else ''}{code}"


def parse_fault(text: str) -> Fault:
    match = _SYNTAX.match(text.strip())
    if not match:
        raise ConfigError(f"bad fault {text!r}; write KIND[:COMMAND]@N[+][=CODE], e.g. no-reply:m@3")
    kind, command, at, onwards, code = match.groups()
    if kind not in SDH_KINDS + DSA_KINDS:
        raise ConfigError(f"unknown fault kind {kind!r}; known: {', '.join(SDH_KINDS + DSA_KINDS)}")
    if (kind in SDH_KINDS) != (command is not None):
        need = "needs a command, e.g. no-reply:m@3" if kind in SDH_KINDS else "takes no command"
        raise ConfigError(f"fault {text!r}: {kind} {need}")
    if code is not None and kind != "error":
        raise ConfigError(f"fault {text!r}: only error faults take =CODE")
    if int(at) < 1:
        raise ConfigError(f"fault {text!r}: occurrences count from 1")
    if int(at) > MAX_OCCURRENCE:
        raise ConfigError(f"fault {text!r}: @{at} would never fire (a trial sends fewer than "
                          f"{MAX_OCCURRENCE:,} of anything)")
    if command is not None and command not in SDH_COMMANDS:
        raise ConfigError(f"fault {text!r}: the SDH has no command {command!r}; known: {', '.join(SDH_COMMANDS)}")
    return Fault(kind, int(at), command, bool(onwards), int(code) if code else 17)


class FaultPlan:
    """Counts the events and says which fault, if any, hits this one; records what fired."""

    def __init__(self, faults: Iterable[Fault | str] = ()):
        self.faults = tuple(f if isinstance(f, Fault) else parse_fault(f) for f in faults)
        self.fired: list[str] = []
        self._counts: Counter[str] = Counter()
        self._lock = threading.Lock()

    def _hit(self, key: str, candidates) -> Fault | None:
        with self._lock:
            self._counts[key] += 1
            n = self._counts[key]
            for fault in candidates:
                if fault.hits(n):
                    self.fired.append(f"{fault} (#{n})")
                    return fault
        return None

    def on_command(self, name: str) -> Fault | None:
        """The fault for this command (by name, e.g. ``p`` for ``p=...``), or None."""
        return self._hit("sdh:" + name, [f for f in self.faults if f.kind in SDH_KINDS and f.command == name])

    def on_frame(self) -> Fault | None:
        """The fault for the next tactile frame sent (single or streamed), or None."""
        return self._hit("frame", [f for f in self.faults if f.kind in ("drop-frame", "corrupt-frame")])

    def stream_stop(self) -> Fault | None:
        """The ``stop-streaming`` fault of this plan, if any (the DSACON emulation applies it)."""
        return next((f for f in self.faults if f.kind == "stop-streaming"), None)

    def note(self, text: str) -> None:
        with self._lock:
            self.fired.append(text)

    def __bool__(self) -> bool:
        return bool(self.faults)
