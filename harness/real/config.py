"""How to reach a real SDH2: the connection options, from defaults, a file and flags.

Like python-can's configuration, the options can live in a file (``--hand-config FILE``): TOML
(top-level keys, or a ``[hand]`` table) or INI (a ``[hand]`` section). Explicit options override
the file; unknown keys and values of the wrong type are a ``ConfigError`` naming the key, so a
typo in a config file is never silently a default. The values are a frozen ``Connection``.

Nothing here opens a port: importing this module is cheap (the CLI imports it to list flags).
"""

from __future__ import annotations

import configparser
import dataclasses
import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping

from harness.errors import ConfigError
from harness.real.timing import SdhTiming

TACTILE_MODES = ("single", "stream")
EMULATED_TRANSPORTS = ("can", "tcp")


@dataclass(frozen=True)
class Connection:
    """Where the two controllers are and how patiently to talk to them."""

    #: python-can interface of the joint controller (socketcan, pcan, kvaser, virtual, ...).
    can_interface: str | None = None
    can_channel: str | None = None
    can_bitrate: int = 1_000_000
    #: The joint controller over RS232 (``/dev/ttyUSB0``) or TCP (``socket://host:23``) instead of CAN.
    sdh_port: str | None = None
    sdh_baudrate: int = 115200
    #: The DSACON32m: ``/dev/ttyUSB1`` or ``socket://host:13000``; without it there are no tactile frames.
    tactile_port: str | None = None
    tactile_baudrate: int = 115200
    #: Run an emulated hand in this process and connect to it (virtual CAN, TCP tactile).
    emulate: bool = False
    emulate_transport: str = "can"
    #: Fault injections for the emulator, e.g. ``["no-reply:m@3", "drop-frame@2"]`` (``harness.real.faults``).
    emulate_faults: tuple[str, ...] = ()
    reply_timeout_s: float = SdhTiming.reply_timeout_s
    retries: int = SdhTiming.retries
    move_margin_s: float = SdhTiming.move_margin_s
    poll_s: float = SdhTiming.poll_s
    #: Wait at least the duration the controller reports for a move (off for the emulator, which
    #: finishes faster than the real hand would).
    wait_full_duration: bool = SdhTiming.wait_full_duration
    tactile_timeout_s: float = 1.0
    tactile_mode: str = "single"
    tactile_rle: bool = True

    def validate(self) -> "Connection":
        for name in ("reply_timeout_s", "tactile_timeout_s", "can_bitrate", "sdh_baudrate", "tactile_baudrate"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"hand option {name} must be positive")
        for name in ("retries", "poll_s", "move_margin_s"):
            if getattr(self, name) < 0:
                raise ConfigError(f"hand option {name} must not be negative")
        if self.tactile_mode not in TACTILE_MODES:
            raise ConfigError(f"hand option tactile_mode must be one of {', '.join(TACTILE_MODES)}")
        if self.emulate_transport not in EMULATED_TRANSPORTS:
            raise ConfigError(f"hand option emulate_transport must be one of {', '.join(EMULATED_TRANSPORTS)}")
        if not self.emulate:
            if self.can_interface and self.sdh_port:
                raise ConfigError("give either a CAN interface or --sdh-port for the joint controller, not both")
            if not (self.can_interface or self.sdh_port):
                raise ConfigError("no joint controller given: use --can-interface (and --can-channel), "
                                  "--sdh-port, or --emulate")
        return self

    def replace(self, **changes: Any) -> "Connection":
        return dataclasses.replace(self, **changes)


KNOWN = {f.name: f for f in fields(Connection)}


def load_file(path: str | Path) -> dict[str, Any]:
    """The options in a TOML or INI file (a ``[hand]`` section/table, or top-level TOML keys)."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"hand config file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read the hand config file {path}: {exc}") from None
    if path.suffix.lower() in (".ini", ".cfg", ".conf"):
        return _load_ini(text, path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        if path.suffix.lower() == ".toml":
            raise ConfigError(f"hand config file {path} is not valid TOML: {exc}") from None
        return _load_ini(text, path)
    if "hand" in data and isinstance(data["hand"], dict):
        data = data["hand"]
    return data


def _load_ini(text: str, path: Path) -> dict[str, Any]:
    parser = configparser.ConfigParser()
    try:
        parser.read_string(text, source=str(path))
    except configparser.Error as exc:
        reason = " ".join(str(exc).split())  # configparser's message spans lines (file, line, text)
        raise ConfigError(f"hand config file {path} is not valid INI: {reason}") from None
    if not parser.has_section("hand"):
        raise ConfigError(f"hand config file {path} has no [hand] section")
    return dict(parser["hand"])


def resolve(options: Mapping[str, Any] | None = None, hand_config: str | Path | None = None) -> Connection:
    """Defaults, then the file, then the options that are not ``None``."""
    _refuse_ports_with_emulate(options or {})
    values: dict[str, Any] = {}
    if hand_config is not None:
        values.update(load_file(hand_config))
    values.update({k: v for k, v in (options or {}).items() if v is not None})
    unknown = sorted(set(values) - set(KNOWN))
    if unknown:
        raise ConfigError(f"unknown hand option {unknown[0]!r}; known: {', '.join(KNOWN)}")
    return Connection(**{name: _coerce(name, value) for name, value in values.items()}).validate()


#: Where the controllers are: an emulated hand brings its own, so these are refused beside it.
PORT_OPTIONS = ("can_interface", "can_channel", "sdh_port", "tactile_port")


def _refuse_ports_with_emulate(options: Mapping[str, Any]) -> None:
    """``--emulate`` with a port given as a flag used to ignore the port silently."""
    given = [name for name in PORT_OPTIONS if options.get(name) is not None]
    if options.get("emulate") and given:
        flags = ", ".join("--" + name.replace("_", "-") for name in given)
        raise ConfigError(f"--emulate runs its own emulated controllers and takes no {flags}; drop one or the other "
                          "(or point the flags at `harness emulate` in another terminal)")


def _coerce(name: str, value: Any) -> Any:
    """A file or flag value as the field's type; INI gives strings, so those are converted."""
    default = KNOWN[name].default if KNOWN[name].default is not dataclasses.MISSING else None
    kind = type(default) if default is not None else str
    try:
        if kind is bool:
            if isinstance(value, str) and value.strip().lower() in ("1", "true", "yes", "on", "0", "false", "no", "off"):
                return value.strip().lower() in ("1", "true", "yes", "on")
            if isinstance(value, bool):
                return value
            raise ValueError
        if kind is tuple:
            items = value.split(",") if isinstance(value, str) else value
            if not isinstance(items, (list, tuple)) or not all(isinstance(i, str) for i in items):
                raise ValueError
            return tuple(i.strip() for i in items if i.strip())
        if kind is int:
            if isinstance(value, bool) or isinstance(value, float):
                raise ValueError
            return int(value)
        if kind is float:
            if isinstance(value, bool):
                raise ValueError
            number = float(value)
            if not math.isfinite(number):
                raise ValueError
            return number
        if not isinstance(value, (str, int)) or isinstance(value, bool):
            raise ValueError
        return str(value)
    except (TypeError, ValueError):
        raise ConfigError(f"hand option {name} must be {kind.__name__}, got {value!r}") from None
