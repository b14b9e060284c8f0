"""DSACON32m packet framing: ``AA AA AA | cmd | len u16 LE | payload | CRC16 LE``.

The CRC (no CRC when ``len`` is 0) covers cmd, the two length bytes and the payload. It is the
facts sheet's odd mix: the CCITT polynomial's MSB-first table driven by a reflected
(``crc >> 8``) update from 0xFFFF; the test vectors pin it down.

``PacketReader`` takes the byte stream as it comes (serial reads split packets anywhere) and
resynchronises on its own: bytes before a preamble are skipped (that is how the controller's
``ESC [5n`` start-up greeting is passed over), and a packet whose CRC fails, or whose length no
DSACON32m reply can have, is reported as a ``ProtocolError`` after dropping one byte, so the
next call finds whatever real packet follows.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from harness.errors import ProtocolError

PREAMBLE = b"\xaa\xaa\xaa"
HEADER = len(PREAMBLE) + 3
#: ``ESC [5n``: the controller sends it three times while it starts up (about 8 s after power-up).
STARTUP_GREETING = b"\x1b[5n"
#: Longest payload we accept: a full frame without RLE is 5 + 2 * 486 = 977 bytes.
MAX_PAYLOAD = 1024

FRAME = 0x00
CONTROLLER_INFO = 0x01
SENSOR_INFO = 0x02
CONFIGURE = 0x03
MATRIX_INFO = 0x0B
SET_SENSITIVITY = 0x0F
GET_SENSITIVITY = 0x12
SET_THRESHOLD = 0x13
GET_THRESHOLD = 0x14
COMMAND_NAMES = {FRAME: "full frame", CONTROLLER_INFO: "controller info", SENSOR_INFO: "sensor info",
                 CONFIGURE: "configure acquisition", MATRIX_INFO: "matrix info",
                 SET_SENSITIVITY: "set sensitivity", GET_SENSITIVITY: "get sensitivity",
                 SET_THRESHOLD: "set threshold", GET_THRESHOLD: "get threshold"}


def _table() -> tuple[int, ...]:
    table = []
    for i in range(256):
        c = i << 8
        for _ in range(8):
            c = ((c << 1) ^ 0x1021) if c & 0x8000 else c << 1
        table.append(c & 0xFFFF)
    return tuple(table)


_TABLE = _table()


def crc16(data: bytes, crc: int = 0xFFFF) -> int:
    for byte in data:
        crc = (crc >> 8) ^ _TABLE[(crc ^ byte) & 0xFF]
    return crc


@dataclass(frozen=True)
class Packet:
    cmd: int
    payload: bytes

    @property
    def name(self) -> str:
        return command_name(self.cmd)


def command_name(cmd: int) -> str:
    return COMMAND_NAMES.get(cmd, f"command 0x{cmd:02X}")


def encode_packet(cmd: int, payload: bytes = b"") -> bytes:
    if not 0 <= cmd <= 0xFF or len(payload) > 0xFFFF:
        raise ValueError("command or payload out of range")
    body = struct.pack("<BH", cmd, len(payload)) + payload
    crc = struct.pack("<H", crc16(body)) if payload else b""
    return PREAMBLE + body + crc


def decode_packet(data: bytes) -> Packet:
    """Exactly one packet, nothing before or after it."""
    reader = PacketReader()
    reader.feed(data)
    packet = reader.next()
    if packet is None or reader.buffered or reader.skipped:
        raise ProtocolError(f"not exactly one DSACON32m packet: {bytes(data[:24]).hex(' ')}")
    return packet


class PacketReader:
    """Packets out of a byte stream; see the module docstring for how it resynchronises."""

    def __init__(self, max_payload: int = MAX_PAYLOAD):
        self.max_payload = max_payload
        self._buffer = bytearray()
        self.skipped = 0  # bytes passed over outside packets
        self.greetings = 0  # ESC [5n seen among them
        self._tail = b""  # the last skipped bytes, so a greeting split across reads is counted

    def feed(self, data: bytes) -> None:
        self._buffer += data

    def clear(self) -> None:
        self._buffer.clear()
        self._tail = b""

    @property
    def buffered(self) -> int:
        return len(self._buffer)

    def next(self) -> Packet | None:
        """The next complete packet, ``None`` until one is complete; ``ProtocolError`` for a bad one."""
        start = self._buffer.find(PREAMBLE)
        if start < 0:
            keep = 2 if self._buffer.endswith(b"\xaa\xaa") else 1 if self._buffer.endswith(b"\xaa") else 0
            self._skip(len(self._buffer) - keep)
            return None
        self._skip(start)
        if len(self._buffer) < HEADER:
            return None
        cmd, length = struct.unpack_from("<BH", self._buffer, len(PREAMBLE))
        if length > self.max_payload:
            self._skip(1)
            raise ProtocolError(f"DSACON32m packet header claims {length} payload bytes (at most {self.max_payload})")
        total = HEADER + length + (2 if length else 0)
        if len(self._buffer) < total:
            return None
        payload = bytes(self._buffer[HEADER:HEADER + length])
        if length:
            (sent,) = struct.unpack_from("<H", self._buffer, HEADER + length)
            expected = crc16(bytes(self._buffer[len(PREAMBLE):HEADER + length]))
            if sent != expected:
                self._skip(1)
                raise ProtocolError(f"CRC mismatch in a DSACON32m {command_name(cmd)} packet "
                                    f"(got 0x{sent:04X}, computed 0x{expected:04X})")
        del self._buffer[:total]
        self._tail = b""
        return Packet(cmd, payload)

    def _skip(self, n: int) -> None:
        if n <= 0:
            return
        window = self._tail + bytes(self._buffer[:n])
        self.greetings += window.count(STARTUP_GREETING)
        self._tail = window[-(len(STARTUP_GREETING) - 1):]
        self.skipped += n
        del self._buffer[:n]
