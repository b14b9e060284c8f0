"""Byte links to the hand's controllers: CAN through python-can, RS232/TCP through pyserial.

Both protocols above this module think in bytes: the SDH's ASCII lines and the DSACON32m's
packets. A ``Link`` therefore only moves bytes, so the same client code runs on any transport.

CAN (joint controller only): the PC sends on id 42 and listens on 43, standard 11-bit ids. A
command line is cut into frames of up to 8 bytes with no header, and a reply is the stream of
frame payloads. Any other frame (another id, an extended id, a remote or error frame) means the
bus is not what we think it is, so it is a ``ProtocolError`` rather than something to filter.

python-can and pyserial are imported inside the ``open_*`` functions, so importing this module
(and the CLI that lists the bring-up commands) loads neither.
"""

from __future__ import annotations

import logging
import threading
from abc import ABC, abstractmethod

from harness.errors import HandError, ProtocolError

log = logging.getLogger(__name__)

SDH_TX_ID = 42  # PC -> hand
SDH_RX_ID = 43  # hand -> PC
CAN_BITRATE = 1_000_000
BAUDRATE = 115200
#: Frames or reads discarded by one ``discard_input``, at most (a guard against a babbling bus).
MAX_DISCARD = 100_000


class Link(ABC):
    """A bidirectional byte pipe; ``recv`` returns ``b""`` when nothing came within the timeout."""

    description = "link"

    @abstractmethod
    def send(self, data: bytes) -> None: ...

    @abstractmethod
    def recv(self, timeout_s: float) -> bytes: ...

    @abstractmethod
    def discard_input(self) -> None:
        """Drop whatever has arrived and not been read (stale replies, streamed frames)."""

    @abstractmethod
    def close(self) -> None: ...


def can_frames(data: bytes, size: int = 8) -> list[bytes]:
    """A byte string cut into frame payloads of ``size`` bytes (the last one shorter)."""
    return [data[i:i + size] for i in range(0, len(data), size)]


class CanLink(Link):
    """The SDH's ASCII stream over a python-can bus."""

    def __init__(self, bus, tx_id: int = SDH_TX_ID, rx_id: int = SDH_RX_ID, description: str = "CAN"):
        self.bus = bus
        self.tx_id = tx_id
        self.rx_id = rx_id
        self.description = description

    def send(self, data: bytes) -> None:
        import can

        try:
            for chunk in can_frames(data):
                self.bus.send(can.Message(arbitration_id=self.tx_id, data=chunk, is_extended_id=False), timeout=1.0)
        except can.CanError as exc:
            raise HandError(f"cannot send on {self.description}: {exc}") from None

    def recv(self, timeout_s: float) -> bytes:
        import can

        try:
            msg = self.bus.recv(timeout=max(timeout_s, 0.0))
        except can.CanError as exc:
            raise HandError(f"cannot receive on {self.description}: {exc}") from None
        if msg is None:
            return b""
        check_frame(msg, self.rx_id)
        return bytes(msg.data)

    def discard_input(self) -> None:
        for _ in range(MAX_DISCARD):
            if self.bus.recv(timeout=0.0) is None:
                return

    def close(self) -> None:
        try:
            self.bus.shutdown()
        except Exception as exc:  # a bus that is already gone
            log.debug("closing %s: %s", self.description, exc)


def check_frame(msg, rx_id: int) -> None:
    """Refuse any frame but a standard data frame on ``rx_id``."""
    if msg.is_error_frame:
        raise ProtocolError("CAN error frame on the SDH bus")
    if msg.is_remote_frame or msg.is_extended_id or msg.arbitration_id != rx_id:
        kind = "remote" if msg.is_remote_frame else "extended" if msg.is_extended_id else "data"
        raise ProtocolError(f"unexpected CAN {kind} frame with id 0x{msg.arbitration_id:X} on the SDH bus "
                            f"(the hand answers on 0x{rx_id:X})")


class SerialLink(Link):
    """A pyserial port: a serial device, or ``socket://host:port`` for TCP."""

    def __init__(self, port, description: str):
        self.port = port
        self.description = description

    def send(self, data: bytes) -> None:
        import serial

        try:
            self.port.write(data)
        except serial.SerialException as exc:
            raise HandError(f"cannot write to {self.description}: {exc}") from None

    def recv(self, timeout_s: float) -> bytes:
        import serial

        try:
            self.port.timeout = max(timeout_s, 0.0)
            first = self.port.read(1)
            if not first:
                return b""
            self.port.timeout = 0
            return first + self.port.read(4096)
        except serial.SerialException as exc:
            raise HandError(f"lost {self.description}: {exc}") from None

    def discard_input(self) -> None:
        import serial

        try:
            self.port.reset_input_buffer()
        except serial.SerialException as exc:
            raise HandError(f"lost {self.description}: {exc}") from None

    def close(self) -> None:
        # pyserial's socket:// close shuts the socket, then sleeps 0.3 s "for quick reconnects";
        # the socket is closed either way, so that courtesy pause runs off the caller's thread.
        if type(self.port).__module__.endswith("protocol_socket"):
            threading.Thread(target=self._close, name="close-socket-port", daemon=True).start()
        else:
            self._close()

    def _close(self) -> None:
        try:
            self.port.close()
        except Exception as exc:
            log.debug("closing %s: %s", self.description, exc)


def open_can(interface: str, channel: str | None, bitrate: int = CAN_BITRATE) -> CanLink:
    """A ``CanLink`` on any python-can interface (socketcan, pcan, kvaser, virtual, ...)."""
    try:
        import can
    except ImportError as exc:  # pragma: no cover - python-can is a dependency
        raise HandError(f"python-can is not installed: {exc}") from None
    kwargs = {"interface": interface, "bitrate": bitrate}
    if channel is not None:
        kwargs["channel"] = channel
    try:
        bus = can.Bus(**kwargs)
    except (can.CanError, ImportError, OSError, ValueError, TypeError) as exc:
        raise HandError(f"cannot open CAN interface {interface!r} channel {channel!r}: {exc}") from None
    return CanLink(bus, description=f"CAN {interface}:{channel}")


def open_serial(url: str, baudrate: int = BAUDRATE, what: str = "port") -> SerialLink:
    """A ``SerialLink`` on a device (``/dev/ttyUSB0``, ``COM3``) or URL (``socket://host:port``)."""
    try:
        import serial
    except ImportError as exc:  # pragma: no cover - pyserial is a dependency
        raise HandError(f"pyserial is not installed: {exc}") from None
    try:
        port = serial.serial_for_url(url, baudrate=baudrate, timeout=0.1)
    except (serial.SerialException, ValueError, OSError) as exc:
        raise HandError(f"cannot open the {what} {url!r}: {exc}") from None
    return SerialLink(port, f"the {what} {url}")
