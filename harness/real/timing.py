"""Timeouts and retries of the joint-controller client, in a module of their own so that the
connection options (``harness.real.config``, imported to list CLI flags) can take their
defaults from here without loading the client."""

from __future__ import annotations

from dataclasses import dataclass

#: The ``SdhTiming`` fields a ``Connection`` (a config file, the flags) can set.
CONNECTION_FIELDS = ("reply_timeout_s", "retries", "poll_s", "move_margin_s", "wait_full_duration")


@dataclass(frozen=True)
class SdhTiming:
    """Timeouts and retries of the joint-controller client (seconds)."""

    reply_timeout_s: float = 1.0
    retries: int = 2
    flush_s: float = 0.05
    poll_s: float = 0.01
    #: Allowed beyond the move duration the controller reports, before giving up on a move.
    move_margin_s: float = 10.0
    #: Wait at least the reported duration before believing an "idle" state (real hardware may
    #: report idle before the motion starts); the emulator finishes first, so it can skip this.
    wait_full_duration: bool = True
    estop_timeout_s: float = 0.5
