"""The exception tree, in one place.

Every error a user can cause or meet (bad input, an unknown name, a hand that does not answer)
is a ``HarnessError``; the CLI turns it into one line on stderr and a non-zero exit. Anything
else is a bug and keeps its traceback.

    HarnessError
    +-- ConfigError          a bad flag, config file or spec value
    +-- ObjectError          a contour, mesh or CSV that cannot make an object
    +-- ModelNotFound        an object or model name that is not known
    +-- BackendError         a backend that is unknown or cannot be loaded
    +-- DatabaseError        a database that cannot be opened, migrated or written
    +-- TrialNotFound        a trial id that is not stored
    +-- HandError            anything the hand (real or simulated) reports
        +-- HandLimitError   a command outside joint, velocity or current limits (never sent)
        +-- HandTimeoutError no reply in time
        +-- ProtocolError    a reply that does not parse
        +-- ControllerError  the controller answered with an error code (E<n>)
        +-- GraspError       the grasp did not reach the desired force
"""

from __future__ import annotations


class HarnessError(Exception):
    """Base of every error meant for the user rather than the developer."""


class ConfigError(HarnessError):
    """A refused setting. ``key`` is the dotted setting (``manipulation.cycles``) when the error
    is about one, and ``reason`` the message without it, so a command can name the flag the
    user typed instead."""

    def __init__(self, message: str, key: str | None = None, reason: str | None = None):
        super().__init__(message)
        self.key = key
        self.reason = reason if reason is not None else message

    @classmethod
    def about(cls, key: str, reason: str) -> "ConfigError":
        """``ConfigError.about("manipulation.cycles", "must be positive")``."""
        return cls(f"{key} {reason}", key, reason)


class ObjectError(HarnessError):
    pass


class ModelNotFound(HarnessError):
    pass


class BackendError(HarnessError):
    pass


class DatabaseError(HarnessError):
    pass


class TrialNotFound(HarnessError):
    pass


class HandError(HarnessError):
    pass


class HandLimitError(HandError):
    pass


class HandTimeoutError(HandError):
    pass


class ProtocolError(HandError):
    pass


class ControllerError(HandError):
    def __init__(self, code: int, command: str = ""):
        self.code = code
        self.command = command
        where = f" to {command!r}" if command else ""
        super().__init__(f"SDH controller replied E{code}{where}")


class GraspError(HandError):
    pass
