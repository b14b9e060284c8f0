"""The emulator's transports: a TCP server on 127.0.0.1, and the CAN responder on a python-can bus.

Both carry the ASCII emulation's replies through ``reply_chunks``, which is where reply faults
happen: a garbled byte, a lost 8-byte frame, a reply that never leaves. Each server runs in
daemon threads and stops within a fraction of a second of ``stop()``; the hand's side of a
connection never blocks the test process.
"""

from __future__ import annotations

import logging
import socket
import threading
from typing import Callable

from harness.real.ascii import EOL
from harness.real.faults import Fault
from harness.real.links import SDH_RX_ID, SDH_TX_ID, can_frames

log = logging.getLogger(__name__)

POLL_S = 0.05


def reply_chunks(reply: str | None, fault: Fault | None) -> list[bytes]:
    """The reply line as 8-byte pieces, with the fault (if any) applied."""
    if reply is None or (fault is not None and fault.kind == "no-reply"):
        return []
    data = bytearray(reply.encode("ascii") + EOL)
    if fault is not None and fault.kind == "garble":
        data[len(data) // 2] ^= 0x80
    chunks = can_frames(bytes(data))
    if fault is not None and fault.kind == "drop-can-frame":
        del chunks[1 if len(chunks) > 1 else 0]
    return chunks


class LineSplitter:
    """Command lines out of a byte stream (the emulator is lenient: bad bytes become '?')."""

    def __init__(self) -> None:
        self._buffer = bytearray()

    def feed(self, data: bytes) -> list[str]:
        self._buffer += data
        lines = []
        while (end := self._buffer.find(b"\n")) >= 0:
            raw = bytes(self._buffer[:end]).rstrip(b"\r")
            del self._buffer[: end + 1]
            lines.append(raw.decode("ascii", errors="replace"))
        if len(self._buffer) > 4096:
            self._buffer.clear()
        return lines


class TcpServer:
    """Accepts connections on 127.0.0.1 and runs ``serve(conn, stopping)`` for each in a thread."""

    def __init__(self, serve: Callable[[socket.socket, threading.Event], None], port: int = 0,
                 host: str = "127.0.0.1", name: str = "tcp"):
        self.serve = serve
        self.name = name
        self.stopping = threading.Event()
        self.sock = socket.create_server((host, port))
        self.sock.settimeout(POLL_S)
        self.host, self.port = self.sock.getsockname()[:2]
        self._threads: list[threading.Thread] = []
        self._conns: list[socket.socket] = []

    @property
    def url(self) -> str:
        return f"socket://{self.host}:{self.port}"

    def start(self) -> "TcpServer":
        thread = threading.Thread(target=self._accept, name=f"emulator-{self.name}-accept", daemon=True)
        thread.start()
        self._threads.append(thread)
        return self

    def _accept(self) -> None:
        while not self.stopping.is_set():
            try:
                conn, _ = self.sock.accept()
            except (socket.timeout, TimeoutError):
                continue
            except OSError:
                return
            conn.settimeout(POLL_S)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._conns.append(conn)
            thread = threading.Thread(target=self._run, args=(conn,), name=f"emulator-{self.name}", daemon=True)
            thread.start()
            self._threads.append(thread)

    def _run(self, conn: socket.socket) -> None:
        try:
            self.serve(conn, self.stopping)
        except OSError as exc:
            log.debug("%s connection ended: %s", self.name, exc)
        finally:
            conn.close()

    def stop(self) -> None:
        self.stopping.set()
        self.sock.close()
        for conn in self._conns:
            try:
                conn.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        for thread in self._threads:
            thread.join(timeout=2.0)


def recv_some(conn: socket.socket) -> bytes | None:
    """Bytes from the connection, ``b""`` if none yet, ``None`` once the peer has closed it."""
    try:
        data = conn.recv(4096)
    except (socket.timeout, TimeoutError):
        return b""
    return data or None


class CanResponder:
    """Answers the ASCII lines that arrive on id 42 of a python-can bus, replying on id 43."""

    def __init__(self, bus, handle: Callable[[str], tuple[str | None, Fault | None]]):
        self.bus = bus
        self.handle = handle
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._run, name="emulator-can", daemon=True)

    def start(self) -> "CanResponder":
        self.thread.start()
        return self

    def _run(self) -> None:
        import can

        lines = LineSplitter()
        while not self.stopping.is_set():
            msg = self.bus.recv(timeout=POLL_S)
            if msg is None or msg.arbitration_id != SDH_TX_ID or msg.is_extended_id or msg.is_error_frame:
                continue
            for line in lines.feed(bytes(msg.data)):
                for chunk in reply_chunks(*self.handle(line)):
                    self.bus.send(can.Message(arbitration_id=SDH_RX_ID, data=chunk, is_extended_id=False))

    def stop(self) -> None:
        self.stopping.set()
        self.thread.join(timeout=2.0)
        self.bus.shutdown()
