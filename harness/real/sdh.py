"""Client of the SDH2 joint controller (ASCII protocol) on any ``Link``.

Every exchange is one command line and one reply line, with an explicit timeout. A reply that
does not come, or comes garbled, is retried after a resync (a lone space line, then the input
is discarded), because every command we send is an absolute set or a read and can safely be
repeated. An ``E<n>`` reply is the controller refusing the command and is never retried. A
well-formed reply that echoes another command is a late answer to an earlier try and skipped.

Writes always carry all seven axes (a subset zeroes the others in binary mode, and the hand
must never be told a target we did not mean). The client also checks targets, velocities and
currents against its ``limits`` before sending: ``Hand`` does that first, and this second guard
makes "nothing outside the limits reaches the bus" true of the client on its own.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace
from typing import Callable, TypeVar

import numpy as np

from harness import sdh2
from harness.errors import HandError, HandTimeoutError, ProtocolError
from harness.hand import HandLimits
from harness.real.ascii import LineAssembler, Reply, command_name, encode_line, format_command, parse_reply
from harness.real.links import Link
from harness.real.timing import SdhTiming

log = logging.getLogger(__name__)
T = TypeVar("T")

N = sdh2.N_AXES
STATES = {0: "idle", 1: "positioning", 2: "in speed mode", 3: "not initialised", 4: "blocked (cw)",
          5: "blocked (ccw)", 6: "disabled", 7: "at its limits"}
MOVING_STATES = frozenset({1, 2})
#: States in which an axis cannot finish a move: waiting for it would only run into the timeout.
DEAD_STATES = frozenset({3, 6})
CURRENT_COMMANDS = ("ilim", "igrip", "ihold")
#: Echoed values may be rounded by the firmware; a larger difference is a corrupted reply.
ECHO_TOLERANCE = 0.02


def tightened(limits: HandLimits, p_min, p_max, vlim) -> HandLimits:
    """``limits`` narrowed by what the controller reports; never widened. Nonsense is refused."""
    p_min, p_max, vlim = (np.asarray(v, dtype=float) for v in (p_min, p_max, vlim))
    if not (np.all(np.isfinite(p_min)) and np.all(np.isfinite(p_max)) and np.all(np.isfinite(vlim))):
        raise ProtocolError("the hand reported non-finite limits")
    if np.any(p_min >= p_max) or np.any(vlim <= 0):
        raise ProtocolError(f"the hand reported impossible limits: p_min {p_min}, p_max {p_max}, vlim {vlim}")
    return replace(
        limits,
        min_deg=tuple(np.maximum(limits.min_deg, p_min).tolist()),
        max_deg=tuple(np.minimum(limits.max_deg, p_max).tolist()),
        vlim_deg_s=tuple(np.minimum(limits.vlim_deg_s, vlim).tolist()),
    )


def intersect(a: HandLimits, b: HandLimits) -> HandLimits:
    """The tighter of two sets of limits, axis by axis."""
    return replace(
        a,
        min_deg=tuple(np.maximum(a.min_deg, b.min_deg).tolist()),
        max_deg=tuple(np.minimum(a.max_deg, b.max_deg).tolist()),
        vlim_deg_s=tuple(np.minimum(a.vlim_deg_s, b.vlim_deg_s).tolist()),
        max_current_a=min(a.max_current_a, b.max_current_a),
    )


class SDHClient:
    """The joint controller: connect, read and write the seven axes, move, power, stop."""

    def __init__(self, link: Link, timing: SdhTiming | None = None, limits: HandLimits | None = None):
        self.link = link
        self.timing = timing or SdhTiming()
        self.limits = limits or HandLimits()
        self.firmware: str | None = None
        self.acceleration_limits: np.ndarray | None = None
        self._lines = LineAssembler()

    # -- one exchange -------------------------------------------------------------------------
    def command(self, line: str, parse: Callable[[Reply], T] | None = None, *, retries: int | None = None,
                timeout_s: float | None = None) -> T | Reply:
        """Send one command line and return its reply, or ``parse(reply)``.

        Timeouts and protocol errors (in the line or in ``parse``, e.g. seven values expected and
        five arrived after a lost CAN frame) are retried; a controller error is not.
        """
        expect = command_name(line)
        timeout_s = self.timing.reply_timeout_s if timeout_s is None else timeout_s
        tries = 1 + (self.timing.retries if retries is None else retries)
        last: HandError | None = None
        for attempt in range(tries):
            if attempt:
                log.info("retrying %r after: %s", line, last)  # the final error says it once
                self.resync()
            self._discard()
            self.link.send(encode_line(line))
            try:
                reply = self._await(expect, line, time.monotonic() + timeout_s)
                return reply if parse is None else parse(reply)
            except (ProtocolError, HandTimeoutError) as exc:
                last = exc
        if isinstance(last, HandTimeoutError):
            raise HandTimeoutError(f"no reply to {line!r} from the SDH joint controller on {self.link.description} "
                                   f"({tries} tries of {timeout_s:g} s)")
        raise ProtocolError(f"no valid reply to {line!r} after {tries} tries: {last}")

    def _await(self, expect: str, line: str, deadline: float) -> Reply:
        while True:
            text = self._lines.next_line()
            if text is None:
                remaining = deadline - time.monotonic()
                data = self.link.recv(remaining) if remaining > 0 else b""
                if not data and time.monotonic() >= deadline:
                    raise HandTimeoutError(f"no reply to {line!r}")
                self._lines.feed(data)
                continue
            reply = parse_reply(text, line)
            if reply.name == expect:
                return reply
            log.debug("skipping a stale reply %r while waiting for %s", text, expect)

    def _discard(self) -> None:
        self.link.discard_input()
        self._lines.clear()

    def resync(self) -> None:
        """Flush the controller's line buffer with a lone space line and drop what comes back."""
        self.link.send(encode_line(" "))
        deadline = time.monotonic() + self.timing.flush_s
        while time.monotonic() < deadline:
            self.link.recv(deadline - time.monotonic())
        self._discard()

    # -- axis values ----------------------------------------------------------------------------
    def read_axes(self, name: str, **kw) -> np.ndarray:
        return self.command(name, lambda r: r.floats(N), **kw)

    def write_axes(self, name: str, values, decimals: int = 3, **kw) -> np.ndarray:
        """``name=v0,...,v6`` for all seven axes; the echo must repeat the values."""
        values = np.asarray(values, dtype=float)
        if values.shape != (N,):
            raise HandError(f"{name}= needs {N} values, got {values.shape}")
        sent = np.round(values, decimals)

        def echoed(reply: Reply) -> np.ndarray:
            echo = reply.floats(N)
            if np.any(np.abs(echo - sent) > ECHO_TOLERANCE):
                raise ProtocolError(f"the hand echoed {name}={echo.tolist()} for {sent.tolist()}")
            return echo

        return self.command(format_command(name, values, decimals=decimals), echoed, **kw)

    # -- connect ------------------------------------------------------------------------------
    def connect(self) -> HandLimits:
        """Flush, read the firmware version and the limits, and tighten ``limits`` by them."""
        self.resync()
        self.firmware = self.command("ver", lambda r: (r.text or "").strip())
        count = self.command("numaxis", Reply.number)
        if count != N:
            raise HandError(f"the controller reports {count:g} axes; an SDH2 has {N}")
        p_min, p_max, vlim = self.read_axes("p_min"), self.read_axes("p_max"), self.read_axes("vlim")
        self.acceleration_limits = self.read_axes("alim")
        self.limits = tightened(self.limits, p_min, p_max, vlim)
        log.info("SDH firmware %s on %s", self.firmware, self.link.description)
        return self.limits

    # -- reads ------------------------------------------------------------------------------
    def positions(self, **kw) -> np.ndarray:
        return self.read_axes("pos", **kw)

    def axis_states(self) -> np.ndarray:
        def states(reply: Reply) -> np.ndarray:
            values = reply.ints(N)
            if np.any((values < 0) | (values > 7)):
                raise ProtocolError(f"unknown axis state in {values.tolist()}")
            return values

        return self.command("state", states)

    def temperatures(self) -> np.ndarray:
        return self.command("temp", lambda r: r.floats(9))

    def get_duration(self) -> float:
        """Seconds the move to the current targets will take at the current velocities."""
        return self.command("get_duration", Reply.number)

    # -- guarded writes -----------------------------------------------------------------------
    def set_targets(self, targets_deg, **kw) -> np.ndarray:
        return self.write_axes("p", self.limits.check_targets(targets_deg), **kw)

    def set_velocities(self, velocities_deg_s) -> np.ndarray:
        return self.write_axes("v", self.limits.check_velocities(velocities_deg_s))

    def set_currents(self, kind: str, currents_a) -> np.ndarray:
        if kind not in CURRENT_COMMANDS:
            raise HandError(f"unknown current setting {kind!r}; known: {', '.join(CURRENT_COMMANDS)}")
        return self.write_axes(kind, self.limits.check_currents(currents_a))

    def power(self, on: bool, **kw) -> None:
        self.write_axes("power", np.full(N, 1.0 if on else 0.0), decimals=0, **kw)

    # -- moving -------------------------------------------------------------------------------
    def start_move(self) -> float:
        """``m``: start moving to the targets; returns the duration the controller expects (s)."""
        def duration(reply: Reply) -> float:
            seconds = reply.number()
            if seconds < 0:
                raise ProtocolError(f"the hand reported a move duration of {seconds} s")
            return seconds

        return self.command("m", duration)

    def wait_until_still(self, duration_s: float) -> np.ndarray:
        """Poll ``state`` until no axis is moving; returns the final states."""
        start = time.monotonic()
        deadline = start + 1.5 * duration_s + self.timing.move_margin_s
        while True:
            states = self.axis_states()
            dead = [i for i, s in enumerate(states) if s in DEAD_STATES]
            if dead:
                raise HandError(f"axis {dead[0]} is {STATES[int(states[dead[0]])]}; the move cannot finish")
            waited = time.monotonic() - start
            if not any(s in MOVING_STATES for s in states) and (
                    not self.timing.wait_full_duration or waited >= duration_s):
                return states
            if time.monotonic() > deadline:
                raise HandTimeoutError(f"the move did not finish within {deadline - start:.1f} s "
                                       f"(states {states.tolist()})")
            time.sleep(self.timing.poll_s)

    def stop(self) -> None:
        """``stop``: interrupt a move started by ``m`` (it does not power anything off)."""
        self.command("stop")

    def emergency_stop(self) -> tuple[bool, np.ndarray | None, list[str]]:
        """Power off, then read the angles and make them the targets, so that powering on again
        does not jump back to an old target. Best effort on a broken link: each step is tried
        once more after a failure, errors are collected, nothing is raised.

        Returns (powered off confirmed, angles or None, error messages).
        """
        quick = {"retries": 1, "timeout_s": self.timing.estop_timeout_s}
        errors: list[str] = []
        off = False
        try:
            self.power(False, **quick)
            off = True
        except (HandError, OSError) as exc:
            errors.append(f"power=0: {exc}")
        angles = None
        try:
            angles = self.positions(**quick)
            hold = np.clip(angles, self.limits.min_deg, self.limits.max_deg)
            self.set_targets(hold, **quick)
        except (HandError, OSError) as exc:
            errors.append(f"holding the angles: {exc}")
        return off, angles, errors

    def __repr__(self) -> str:
        return f"SDHClient({self.link.description}, firmware={self.firmware!r})"

