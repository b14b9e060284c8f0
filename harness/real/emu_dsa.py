"""The DSACON32m's side of the tactile protocol, serving a ``SimHand``'s ray-cast pads.

``handle`` answers one request packet with the reply packets to send; the TCP server in
``harness.real.emulator`` carries the bytes and, while acquisition streams, calls
``stream_tick`` at the frame rate. The values are the simulator's raw pad values
(``SimHand._read_tactile_values``), laid out in wire order by ``harness.real.pad_order``.

Determinism: a frame on demand is computed when it is asked for, so a given sequence of
requests consumes the sensor noise stream identically on every run. Streamed frames are paced
by the wall clock, so they are computed once per change of the simulated world (after each
move, or when the experimenter acts) and repeated between changes: how many frames the client
happens to receive then changes nothing in the simulation.
"""

from __future__ import annotations

import logging
import threading

import numpy as np

from harness.errors import ProtocolError
from harness.pads import PADS
from harness.real import dsa_packets as pk
from harness.real import dsa_payloads as pl
from harness.real.faults import FaultPlan
from harness.real.pad_order import to_wire

log = logging.getLogger(__name__)

MAX_RATE_HZ = 30
E_BAD_REQUEST = 6  # the emulator's choice of error code
GREETING = pk.STARTUP_GREETING * 3
CONTROLLER = pl.ControllerInfo(0, 10_001, 1, 0x0203, 0, 0, 1, 0, 1_000_000, 0x20)
SENSOR = pl.SensorInfo(0, len(PADS), 0, 1, 20_001, 0)


def matrix_info(index: int) -> pl.MatrixInfo:
    pad = PADS[index]
    pitch_mm = pad.pitch * 1000.0
    return pl.MatrixInfo(0, pitch_mm, pitch_mm, pad.cols, pad.rows, bytes([index, 0, 0, 0, 0, 0x5A]), 1,
                         (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 250.0, 0)


class DsaEmulation:
    """One emulated DSACON32m."""

    def __init__(self, hand, lock: threading.RLock, faults: FaultPlan | None = None, greet: bool = True,
                 streaming_at_start: bool = False):
        self.hand = hand
        self.lock = lock
        self.faults = faults or FaultPlan()
        self.greet = greet
        self.rle = True
        self.rate_hz = MAX_RATE_HZ if streaming_at_start else 0
        self.frames_sent = 0
        self.streamed = 0
        self.requests: list[int] = []
        self._stream_ms = 0.0
        self._cache: np.ndarray | None = None
        self._stopped_once = False
        self._dead = False
        if self.rate_hz:
            self._refresh_cache()

    @property
    def streaming(self) -> bool:
        return self.rate_hz > 0 and not self._dead

    # -- requests -----------------------------------------------------------------------------
    def handle(self, packet: pk.Packet) -> list[bytes]:
        self.requests.append(packet.cmd)
        if packet.cmd == pk.CONTROLLER_INFO:
            return [pk.encode_packet(packet.cmd, pl.encode_controller_info(CONTROLLER, 18))]
        if packet.cmd == pk.SENSOR_INFO:
            return [pk.encode_packet(packet.cmd, pl.encode_sensor_info(SENSOR))]
        if packet.cmd == pk.MATRIX_INFO:
            if len(packet.payload) != 1 or packet.payload[0] >= len(PADS):
                bad = pl.MatrixInfo(E_BAD_REQUEST, 0.0, 0.0, 0, 0, bytes(6), 0, (0.0,) * 3, (0.0,) * 3, 0.0, 0)
                return [pk.encode_packet(packet.cmd, pl.encode_matrix_info(bad))]
            return [pk.encode_packet(packet.cmd, pl.encode_matrix_info(matrix_info(packet.payload[0])))]
        if packet.cmd == pk.CONFIGURE:
            return self._configure(packet.payload)
        return [pk.encode_packet(packet.cmd, pl.encode_error_code(E_BAD_REQUEST))]

    def _configure(self, payload: bytes) -> list[bytes]:
        try:
            acquire, rate, rle = pl.parse_configure(payload)
        except ProtocolError:
            return [pk.encode_packet(pk.CONFIGURE, pl.encode_error_code(E_BAD_REQUEST))]
        self.rle = rle
        ack = pk.encode_packet(pk.CONFIGURE, pl.encode_error_code(0))
        if not acquire:
            self.rate_hz = 0
            return [ack]
        if rate == 0:
            self.rate_hz = 0
            frame = self._packet(*self._single_values())
            return [ack] + ([frame] if frame else [])
        self.rate_hz = min(int(rate), MAX_RATE_HZ)
        with self.lock:
            self._stream_ms = max(self._stream_ms, self.hand.sim_time_s * 1000.0)
        if self._cache is None:
            self._refresh_cache()
        return [ack]

    def _single_values(self) -> tuple[np.ndarray, float]:
        with self.lock:
            values, time_s = self.hand._read_tactile_values()
        return to_wire(values), time_s * 1000.0

    def _packet(self, flat: np.ndarray, timestamp_ms: float) -> bytes | None:
        fault = self.faults.on_frame()
        if fault is not None and fault.kind == "drop-frame":
            return None
        data = pk.encode_packet(pk.FRAME, pl.encode_frame(int(timestamp_ms), flat, self.rle))
        self.frames_sent += 1
        if fault is not None and fault.kind == "corrupt-frame":
            data = data[:-1] + bytes([data[-1] ^ 0xFF])
        return data

    # -- streaming ----------------------------------------------------------------------------
    def world_changed(self) -> None:
        """The simulated world moved on: recompute the streamed frame (once per change)."""
        if self.streaming:
            self._refresh_cache()

    def _refresh_cache(self) -> None:
        self._cache = self._single_values()[0]

    def stream_tick(self) -> bytes | None:
        """The next streamed frame packet, or None when not streaming (or a fault stopped it)."""
        if not self.streaming:
            return None
        fault = self.faults.stream_stop()
        if fault is not None and not self._stopped_once and self.streamed >= fault.at:
            self._stopped_once = True
            self._dead = fault.onwards
            self.rate_hz = 0
            self.faults.note(f"{fault} (after {self.streamed} frames)")
            return None
        if self._cache is None:
            self._refresh_cache()
        self._stream_ms += 1000.0 / self.rate_hz
        self.streamed += 1
        return self._packet(self._cache, self._stream_ms)
