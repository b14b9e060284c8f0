"""DSACON32m reply payloads (packed, little-endian) and tactile frames, both ways.

Decoding is strict, because a wrong length means the packet is not what we asked for: every
parser raises ``ProtocolError`` and nothing else on bad bytes. Encoding exists for the emulator
and the tests, so one module owns the layout.

Controller info is 19 bytes by its fields but the controller sends 18 (SCHUNK's library checks
for 18): the last field, ``can_id``, is then incomplete and reported as ``None``.

A frame's payload is ``u32 timestamp (ms) | u8 flags | texels``: without RLE one u16 per
texel; with RLE (flag bit 0) each u16 is a 12-bit value with a repeat count in its high 4 bits,
and the counts must add up to the texel count exactly.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from harness.errors import ProtocolError

FLAG_RLE = 0x01
FLAG_ACQUIRE = 0x80
MAX_VALUE = 4095
MAX_RUN = 15

_CONTROLLER = struct.Struct("<HIBHBBBBI")  # 17 bytes, then can_id (u16) of which 1 byte arrives
_SENSOR = struct.Struct("<HHHBIB")
_MATRIX = struct.Struct("<HffHH6s2sB3f3ffB")
_CONFIGURE = struct.Struct("<BH")
_FRAME_HEAD = struct.Struct("<IB")


@dataclass(frozen=True)
class ControllerInfo:
    error_code: int
    serial_no: int
    hw_version: int
    sw_version: int
    status_flags: int
    feature_flags: int
    senscon_type: int
    active_interface: int
    can_baudrate: int
    can_id: int | None


@dataclass(frozen=True)
class SensorInfo:
    error_code: int
    nb_matrices: int
    generated_by: int
    hw_revision: int
    serial_no: int
    feature_flags: int


@dataclass(frozen=True)
class MatrixInfo:
    error_code: int
    texel_width: float
    texel_height: float
    cells_x: int
    cells_y: int
    uid: bytes
    hw_revision: int
    center: tuple[float, float, float]
    theta: tuple[float, float, float]
    fullscale: float
    feature_flags: int

    @property
    def texels(self) -> int:
        return self.cells_x * self.cells_y


@dataclass(frozen=True)
class Frame:
    """One full frame: all matrices' texels in wire order, and the controller's timestamp."""

    timestamp_ms: int
    flags: int
    values: np.ndarray  # (texels,) uint16


def _need(payload: bytes, sizes: tuple[int, ...], what: str) -> None:
    if len(payload) not in sizes:
        raise ProtocolError(f"{what} reply has {len(payload)} bytes, expected {' or '.join(map(str, sizes))}")


def parse_controller_info(payload: bytes) -> ControllerInfo:
    _need(payload, (18, 19), "controller info")
    fields = _CONTROLLER.unpack_from(payload)
    can_id = struct.unpack_from("<H", payload, _CONTROLLER.size)[0] if len(payload) == 19 else None
    return ControllerInfo(*fields, can_id)


def encode_controller_info(info: ControllerInfo, size: int = 18) -> bytes:
    full = _CONTROLLER.pack(*(getattr(info, f) for f in ControllerInfo.__dataclass_fields__ if f != "can_id"))
    return (full + struct.pack("<H", info.can_id or 0))[:size]


def parse_sensor_info(payload: bytes) -> SensorInfo:
    _need(payload, (_SENSOR.size,), "sensor info")
    return SensorInfo(*_SENSOR.unpack(payload))


def encode_sensor_info(info: SensorInfo) -> bytes:
    return _SENSOR.pack(*(getattr(info, f) for f in SensorInfo.__dataclass_fields__))


def parse_matrix_info(payload: bytes) -> MatrixInfo:
    _need(payload, (_MATRIX.size,), "matrix info")
    (err, tw, th, cx, cy, uid, _reserved, hw, mx, my, mz, tx, ty, tz, full, flags) = _MATRIX.unpack(payload)
    return MatrixInfo(err, tw, th, cx, cy, uid, hw, (mx, my, mz), (tx, ty, tz), full, flags)


def encode_matrix_info(info: MatrixInfo) -> bytes:
    return _MATRIX.pack(info.error_code, info.texel_width, info.texel_height, info.cells_x, info.cells_y,
                        info.uid, b"\0\0", info.hw_revision, *info.center, *info.theta, info.fullscale,
                        info.feature_flags)


def encode_configure(acquire: bool, framerate: int, rle: bool) -> bytes:
    flags = (FLAG_ACQUIRE if acquire else 0) | (FLAG_RLE if rle else 0)
    return _CONFIGURE.pack(flags, framerate)


def parse_configure(payload: bytes) -> tuple[bool, int, bool]:
    """(acquire, framerate, rle) of a configure-acquisition request (the emulator's side)."""
    _need(payload, (_CONFIGURE.size,), "configure acquisition request")
    flags, rate = _CONFIGURE.unpack(payload)
    return bool(flags & FLAG_ACQUIRE), rate, bool(flags & FLAG_RLE)


def parse_error_code(payload: bytes, what: str = "reply") -> int:
    _need(payload, (2,), what)
    return struct.unpack("<H", payload)[0]


def encode_error_code(code: int) -> bytes:
    return struct.pack("<H", code)


# -- frames -------------------------------------------------------------------------------------
def rle_encode(values: np.ndarray) -> bytes:
    values = np.asarray(values, dtype=np.uint16)
    if np.any(values > MAX_VALUE):
        raise ValueError("texel values are 12-bit")
    units = []
    i, n = 0, len(values)
    while i < n:
        j = i + 1
        while j < n and j - i < MAX_RUN and values[j] == values[i]:
            j += 1
        units.append(((j - i) << 12) | int(values[i]))
        i = j
    return np.asarray(units, dtype="<u2").tobytes()


def rle_decode(data: bytes, texels: int) -> np.ndarray:
    if len(data) % 2:
        raise ProtocolError(f"an RLE frame has an odd number ({len(data)}) of texel bytes")
    units = np.frombuffer(data, dtype="<u2")
    counts = (units >> 12).astype(np.int64)
    total = int(counts.sum())
    if total != texels:
        raise ProtocolError(f"an RLE frame decodes to {total} texels, expected {texels}")
    return np.repeat((units & 0x0FFF).astype(np.uint16), counts)


def decode_frame(payload: bytes, texels: int) -> Frame:
    if len(payload) < _FRAME_HEAD.size:
        raise ProtocolError(f"a frame packet of {len(payload)} bytes has no header")
    timestamp, flags = _FRAME_HEAD.unpack_from(payload)
    body = payload[_FRAME_HEAD.size:]
    if flags & FLAG_RLE:
        values = rle_decode(body, texels)
    else:
        if len(body) != 2 * texels:
            raise ProtocolError(f"a frame holds {len(body)} texel bytes, expected {2 * texels} ({texels} texels)")
        values = np.frombuffer(body, dtype="<u2").astype(np.uint16)
        if np.any(values > MAX_VALUE):
            raise ProtocolError(f"a texel value {int(values.max())} exceeds the 12-bit range")
    return Frame(int(timestamp), int(flags), values)


def encode_frame(timestamp_ms: int, values: np.ndarray, rle: bool) -> bytes:
    values = np.asarray(values, dtype=np.uint16)
    body = rle_encode(values) if rle else values.astype("<u2").tobytes()
    return _FRAME_HEAD.pack(int(timestamp_ms) & 0xFFFFFFFF, FLAG_RLE if rle else 0) + body
