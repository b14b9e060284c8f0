"""A scripted controller's side of a ``Link``: what the test's controller replied waits here
until the client reads it."""

import time

from harness.real.links import Link


class ReplyLink(Link):
    """Subclasses parse what the client sends and ``reply`` with bytes; ``recv`` hands them out."""

    def __init__(self, waiting=b""):
        self._out = bytearray(waiting)

    def reply(self, data) -> None:
        self._out += data or b""

    def recv(self, timeout_s):
        if self._out:
            data, self._out = bytes(self._out), bytearray()
            return data
        time.sleep(min(timeout_s, 0.002))
        return b""

    def discard_input(self):
        self._out.clear()

    def close(self):
        pass
