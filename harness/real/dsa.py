"""Client of the DSACON32m tactile controller on a pyserial ``Link`` (serial or ``socket://``).

Start-up (``connect``): the controller may still be greeting with ``ESC [5n`` and may have been
left streaming by an earlier program, so we stop streaming (retried until acknowledged), drop
everything buffered, then read controller, sensor and matrix info and check that the matrices
are the SDH2's six pads.

Two ways to get a frame. *Single* (the default): configure acquisition with framerate 0, wait
for the acknowledgement, then for the one frame that follows; a frame that never comes is
requested again. *Streaming*: the controller sends frames continuously and they pile up in the
input buffer, so ``latest_frame`` drains the buffer, keeps the newest timestamp and, by default,
waits for one more frame so the result was taken after the call began (after the last move).
While waiting for any other reply, frame packets are skipped, as the protocol says.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from harness.errors import ControllerError, HandError, HandTimeoutError, ProtocolError
from harness.pads import PADS
from harness.real import dsa_packets as pk
from harness.real import dsa_payloads as pl
from harness.real.links import Link
from harness.real.pad_order import from_wire

log = logging.getLogger(__name__)


class DSAClient:
    """The tactile controller: info, single frames, streaming; frames as six pad matrices."""

    def __init__(self, link: Link, timeout_s: float = 1.0, retries: int = 2, rle: bool = True):
        self.link = link
        self.timeout_s = timeout_s
        self.retries = retries
        self.rle = rle
        self.reader = pk.PacketReader()
        self.controller: pl.ControllerInfo | None = None
        self.sensor: pl.SensorInfo | None = None
        self.matrices: list[pl.MatrixInfo] = []
        self.texels = sum(p.rows * p.cols for p in PADS)
        self.streaming_hz = 0
        self.bad_packets = 0
        self.last_error: ProtocolError | None = None

    # -- packets --------------------------------------------------------------------------------
    def _next_packet(self, deadline: float) -> pk.Packet | None:
        """The next good packet before ``deadline`` (corrupt ones are counted and skipped)."""
        while True:
            try:
                packet = self.reader.next()
            except ProtocolError as exc:
                self.bad_packets += 1
                self.last_error = exc
                log.warning("DSACON32m: %s", exc)
                continue
            if packet is not None:
                return packet
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            self.reader.feed(self.link.recv(remaining))

    def request(self, cmd: int, payload: bytes = b"", *, retries: int | None = None) -> bytes:
        """Send one request and return its reply's payload; frame packets on the way are skipped."""
        tries = 1 + (self.retries if retries is None else retries)
        self.last_error = None
        for attempt in range(tries):
            if attempt:
                log.info("DSACON32m: no %s reply, asking again", pk.command_name(cmd))
            self.link.send(pk.encode_packet(cmd, payload))
            deadline = time.monotonic() + self.timeout_s
            while (packet := self._next_packet(deadline)) is not None:
                if packet.cmd == cmd:
                    return packet.payload
                if packet.cmd != pk.FRAME:
                    log.debug("DSACON32m: skipping an unexpected %s reply", packet.name)
        why = f" (last error: {self.last_error})" if self.last_error else ""
        raise HandTimeoutError(f"no {pk.command_name(cmd)} reply from the DSACON32m on {self.link.description} "
                               f"after {tries} tries of {self.timeout_s:g} s{why}")

    def _checked(self, code: int, what: str) -> None:
        if code != 0:
            raise ControllerError(code, f"DSACON32m {what}")

    # -- start-up and info ----------------------------------------------------------------------
    def connect(self, stop_retries: int = 3) -> None:
        self.stop_streaming(retries=stop_retries)
        self.flush()
        self.controller = self.controller_info()
        self.sensor = self.sensor_info()
        if self.sensor.nb_matrices != len(PADS):
            raise HandError(f"the DSACON32m reports {self.sensor.nb_matrices} tactile matrices; an SDH2 has {len(PADS)}")
        self.matrices = [self.matrix_info(i) for i in range(len(PADS))]
        for i, (info, pad) in enumerate(zip(self.matrices, PADS)):
            if (info.cells_x, info.cells_y) != (pad.cols, pad.rows):
                raise HandError(f"tactile matrix {i} is {info.cells_x} x {info.cells_y} cells; "
                                f"{pad.name} should be {pad.cols} x {pad.rows}")
        if self.reader.greetings:
            log.info("DSACON32m: passed over %d start-up greetings", self.reader.greetings)

    def flush(self) -> None:
        self.link.discard_input()
        self.reader.clear()

    def controller_info(self) -> pl.ControllerInfo:
        info = pl.parse_controller_info(self.request(pk.CONTROLLER_INFO))
        self._checked(info.error_code, "controller info")
        return info

    def sensor_info(self) -> pl.SensorInfo:
        info = pl.parse_sensor_info(self.request(pk.SENSOR_INFO))
        self._checked(info.error_code, "sensor info")
        return info

    def matrix_info(self, index: int) -> pl.MatrixInfo:
        info = pl.parse_matrix_info(self.request(pk.MATRIX_INFO, bytes([index])))
        self._checked(info.error_code, f"matrix info {index}")
        return info

    # -- acquisition ----------------------------------------------------------------------------
    def configure(self, acquire: bool, framerate: int = 0, *, retries: int | None = None) -> None:
        payload = pl.encode_configure(acquire, framerate, self.rle)
        code = pl.parse_error_code(self.request(pk.CONFIGURE, payload, retries=retries), "configure acquisition")
        self._checked(code, "configure acquisition")
        self.streaming_hz = framerate if acquire else 0

    def stop_streaming(self, retries: int | None = None) -> None:
        self.configure(False, 0, retries=retries)

    def start_streaming(self, framerate: int) -> None:
        if not framerate > 0:
            raise HandError("a streaming frame rate must be positive")
        self.configure(True, int(framerate))

    def _frame(self, packet: pk.Packet) -> pl.Frame | None:
        try:
            return pl.decode_frame(packet.payload, self.texels)
        except ProtocolError as exc:
            self.bad_packets += 1
            self.last_error = exc
            log.warning("DSACON32m: dropping a bad frame: %s", exc)
            return None

    def _wait_frame(self, deadline: float) -> pl.Frame | None:
        while (packet := self._next_packet(deadline)) is not None:
            if packet.cmd == pk.FRAME and (frame := self._frame(packet)) is not None:
                return frame
        return None

    def read_frame(self) -> pl.Frame:
        """One frame on demand (acquisition on, framerate 0), asked for again if it does not come."""
        if self.streaming_hz:
            return self.latest_frame()
        self.last_error = None
        for attempt in range(1 + self.retries):
            if attempt:
                log.info("DSACON32m: the frame did not come, asking again")
            self.flush()  # a late frame from an earlier request must not pass for this one
            self.configure(True, 0)
            frame = self._wait_frame(time.monotonic() + self.timeout_s)
            if frame is not None:
                return frame
        why = f" (last error: {self.last_error})" if self.last_error else ""
        raise HandTimeoutError(f"no tactile frame from the DSACON32m after {1 + self.retries} requests{why}")

    def drain(self) -> pl.Frame | None:
        """Read everything buffered and return the frame with the newest timestamp (or None)."""
        newest = None
        while True:
            self.reader.feed(self.link.recv(0.0))
            packet = self._next_packet(time.monotonic())
            if packet is None:
                return newest
            if packet.cmd == pk.FRAME and (frame := self._frame(packet)) is not None:
                if newest is None or frame.timestamp_ms >= newest.timestamp_ms:
                    newest = frame

    def latest_frame(self, fresh: bool = True) -> pl.Frame:
        """While streaming: the newest frame; with ``fresh`` one that arrives after this call."""
        newest = self.drain()
        if newest is not None and not fresh:
            return newest
        for attempt in range(1 + self.retries):
            if attempt:
                log.warning("DSACON32m: the stream went quiet, restarting acquisition")
                self.configure(True, self.streaming_hz or 1)
            frame = self._wait_frame(time.monotonic() + self.timeout_s)
            if frame is not None:
                return frame
        raise HandTimeoutError(f"the DSACON32m stopped streaming tactile frames ({1 + self.retries} waits "
                               f"of {self.timeout_s:g} s)")

    def pads(self, frame: pl.Frame) -> list[np.ndarray]:
        """The frame as six (rows, cols) uint16 matrices in matrix order, non-live cells zero."""
        return from_wire(frame.values)

    def close(self) -> None:
        try:
            if self.streaming_hz:
                self.stop_streaming(retries=0)
        except HandError as exc:
            log.debug("DSACON32m: could not stop streaming on close: %s", exc)
        finally:
            self.link.close()
