"""The SDH2 joint controller's ASCII protocol: command lines out, reply lines in.

Only text and bytes here, no I/O, so the client, the emulator and the property tests share one
parser. A command is ``name``, ``name=v0,...,v6``, ``name(i)`` or ``name(i)=v``; the controller
echoes the name upper-case (``p=...`` -> ``P=...``), answers ``E<n>`` for an error, and may
interleave debug lines starting with ``@``. Replies travel as a byte stream (over CAN rebuilt
from frame payloads), so ``LineAssembler`` cuts them into lines and refuses anything that is not
printable ASCII: a corrupted frame shows up as a ``ProtocolError``, never as a wrong number.
Numbers are parsed strictly (no ``nan``, ``inf`` or ``1_0``, which Python's ``float`` accepts).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from harness.errors import ControllerError, ProtocolError

EOL = b"\r\n"
#: The largest magnitude a whole-number reply may have (states, powers, counts: all small);
#: beyond, casting to int would wrap.
INT_RANGE = 2**31 - 1
#: Longest reply line accepted; a stream without a newline for longer than this is garbled.
MAX_LINE = 512
#: Decimals written for angles, velocities and currents (0.001 deg is below the hand's 0.1 deg).
DECIMALS = 3

_REPLY = re.compile(r"^([A-Z][A-Z0-9_]*)(?:\((\d)\))?(?:=(.*))?$")
_COMMAND = re.compile(r"^([a-z][a-z0-9_]*)(?:\((\d)\))?(?:=(.*))?$")
_ERROR = re.compile(r"^E(\d{1,6})$")
_NUMBER = re.compile(r"^[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d{1,3})?$")
_PRINTABLE = frozenset(range(0x20, 0x7F)) | {0x09}


def command_name(command: str) -> str:
    """The reply name a command is echoed with: ``"p=1,2"`` -> ``"P"``, ``"get_duration"`` -> ``"GET_DURATION"``."""
    return re.split(r"[=(]", command.strip(), maxsplit=1)[0].upper()


def format_command(name: str, values=None, axis: int | None = None, decimals: int = DECIMALS) -> str:
    """``name``, ``name=v0,...`` or ``name(axis)=v`` with fixed decimals (no exponent on the wire)."""
    head = name if axis is None else f"{name}({int(axis)})"
    if values is None:
        return head
    return f"{head}={format_values(values, decimals)}"


def format_values(values, decimals: int = DECIMALS) -> str:
    array = np.atleast_1d(np.asarray(values, dtype=float))
    if not np.all(np.isfinite(array)):
        raise ValueError(f"cannot send non-finite values {values!r}")
    text = [f"{v:.{decimals}f}" for v in array]
    return ",".join("0" + t[2:] if t.startswith("-0") and float(t) == 0 else t for t in text)


def encode_line(command: str) -> bytes:
    return command.encode("ascii") + EOL


def parse_number(text: str, what: str = "value") -> float:
    text = text.strip()
    if not _NUMBER.match(text):
        raise ProtocolError(f"{what} {text!r} is not a number")
    value = float(text)
    if not math.isfinite(value):  # 1e999 matches the syntax and overflows to inf
        raise ProtocolError(f"{what} {text!r} is out of range")
    return value


@dataclass(frozen=True)
class Reply:
    """One parsed reply line: ``NAME``, ``NAME=text`` or ``NAME(axis)=text``."""

    name: str
    axis: int | None
    text: str | None
    line: str

    def floats(self, n: int | None = None) -> np.ndarray:
        """The comma-separated numbers after ``=``; exactly ``n`` of them when ``n`` is given."""
        if self.text is None or self.text.strip() == "":
            raise ProtocolError(f"reply {self.line!r} carries no values")
        parts = self.text.split(",")
        if n is not None and len(parts) != n:
            raise ProtocolError(f"reply {self.line!r} has {len(parts)} values, expected {n}")
        return np.array([parse_number(p, f"value in {self.line!r}") for p in parts])

    def ints(self, n: int | None = None) -> np.ndarray:
        values = self.floats(n)
        if not np.all(values == np.round(values)):
            raise ProtocolError(f"reply {self.line!r} should hold whole numbers")
        if np.any(np.abs(values) > INT_RANGE):
            raise ProtocolError(f"reply {self.line!r} holds a whole number out of range")
        return values.astype(int)

    def number(self) -> float:
        return float(self.floats(1)[0])


def parse_reply(line: str, command: str = "") -> Reply:
    """Parse one reply line; ``E<n>`` raises ``ControllerError(n, command)``."""
    line = line.strip()
    error = _ERROR.match(line)
    if error:
        raise ControllerError(int(error.group(1)), command)
    match = _REPLY.match(line)
    if not match:
        raise ProtocolError(f"garbled reply {line[:60]!r}" + (f" to {command!r}" if command else ""))
    name, axis, text = match.groups()
    return Reply(name, None if axis is None else int(axis), text, line)


def parse_command(line: str) -> tuple[str, int | None, str | None]:
    """(name, axis, text) of a command line, for the emulator; ``ProtocolError`` if malformed."""
    match = _COMMAND.match(line.strip())
    if not match:
        raise ProtocolError(f"malformed command {line[:60]!r}")
    name, axis, text = match.groups()
    return name, None if axis is None else int(axis), text


class LineAssembler:
    """Rebuilds lines from a byte stream (frame payloads, serial reads), skipping ``@`` lines.

    ``next_line`` returns the next complete line without its ``\\r\\n`` (``None`` until one is
    complete). A line with bytes outside printable ASCII, or a stream that runs on for more than
    ``max_line`` bytes without a newline, is dropped and reported as a ``ProtocolError``; the
    assembler carries on with the bytes after it.
    """

    def __init__(self, max_line: int = MAX_LINE):
        self.max_line = max_line
        self._buffer = bytearray()

    def feed(self, data: bytes) -> None:
        self._buffer += data

    def clear(self) -> None:
        self._buffer.clear()

    @property
    def pending(self) -> bytes:
        return bytes(self._buffer)

    def next_line(self) -> str | None:
        while True:
            end = self._buffer.find(b"\n")
            if end < 0:
                if len(self._buffer) > self.max_line:
                    size = len(self._buffer)
                    self._buffer.clear()
                    raise ProtocolError(f"{size} bytes from the controller without a line end")
                return None
            raw = bytes(self._buffer[:end])
            del self._buffer[: end + 1]
            raw = raw.rstrip(b"\r")
            if len(raw) > self.max_line:
                raise ProtocolError(f"a {len(raw)}-byte reply line is longer than any the controller sends")
            if any(b not in _PRINTABLE for b in raw):
                raise ProtocolError(f"garbled bytes in a reply line: {raw[:40]!r}")
            line = raw.decode("ascii").strip()
            if not line or line.startswith("@"):
                continue
            return line
