"""Bring-up commands for the real SDH2 (``harness hand ...``) and ``harness emulate``.

Each command opens the hand with the same connection flags as ``harness trial --backend real``
(``connection_options``), calls one library function and prints the result: a table on a
terminal, one JSON object with ``--json``. Only click and the standard library are imported at
module level; python-can, pyserial and PyBullet load when a command runs, so listing the CLI's
commands stays cheap.
"""

from __future__ import annotations

import functools
import json
import re
import time

import click

from harness.cli_util import emit, json_option, table
from harness.errors import HandError
from harness.text import plural

#: A TCP port number (0: let the system pick a free one).
PORT = click.IntRange(0, 65535)

#: Flag name -> ``RealHand.open`` option, in the order ``--help`` lists them.
CONNECTION_FLAGS = ("hand_config", "can_interface", "can_channel", "can_bitrate", "sdh_port", "tactile_port",
                    "emulate")


def connection_options(f):
    """Add the real hand's connection flags to a click command.

    The command receives them as one argument, ``connection``: a dict of the flags that were
    given (empty when none were), ready to pass on as ``open_hand(backend, spec, seed, **connection)``.
    """
    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        given = {name: kwargs.pop(name) for name in CONNECTION_FLAGS}
        kwargs["connection"] = {k: v for k, v in given.items() if v not in (None, False)}
        return f(*args, **kwargs)

    options = [
        click.option("--hand-config", type=click.Path(dir_okay=False), default=None, metavar="FILE",
                     help="TOML or INI file of connection settings (a [hand] section), like python-can's config."),
        click.option("--can-interface", default=None, metavar="NAME",
                     help="python-can interface of the joint controller: socketcan, pcan, kvaser, virtual, ..."),
        click.option("--can-channel", default=None, metavar="CHANNEL", help="CAN channel, e.g. can0 or PCAN_USBBUS1."),
        click.option("--can-bitrate", type=int, default=None, metavar="BPS", help="CAN bitrate [default: 1000000]."),
        click.option("--sdh-port", default=None, metavar="URL",
                     help="Joint controller over RS232 or TCP instead of CAN: /dev/ttyUSB0 or socket://HOST:23."),
        click.option("--tactile-port", default=None, metavar="URL",
                     help="DSACON32m tactile controller: /dev/ttyUSB1 or socket://HOST:13000."),
        click.option("--emulate", is_flag=True, default=False,
                     help="Run an emulated SDH2 (the simulator behind both protocols) in this process."),
    ]
    for option in reversed(options):
        wrapper = option(wrapper)
    return wrapper


def fault_option(f):
    """``--fault``, repeatable: what the emulated hand should get wrong (``harness.real.faults``)."""
    return click.option("--fault", "faults", multiple=True, metavar="FAULT",
                        help="Inject a fault into the emulated hand, e.g. no-reply:m@3, error:p@2=17, "
                             "drop-frame@2 (repeatable).")(f)


def _open(connection: dict, seed: int = 1):
    from harness.real.backend import RealHand
    from harness.spec import TrialSpec

    return RealHand.open(TrialSpec(), seed, **connection)


def _print(data, as_json: bool, rows) -> None:
    emit(data, as_json, lambda d: table(None, rows(d)))


def _floats(values, digits: int = 2) -> str:
    return ", ".join(f"{v:.{digits}f}" for v in values)


@click.group()
def hand() -> None:
    """Bring-up of the real SDH2: talk to its joint and tactile controllers directly.

    \b
    Example:
        harness hand info --can-interface socketcan --can-channel can0 --tactile-port /dev/ttyUSB0
        harness hand read --emulate --json
    """


@hand.command()
@connection_options
@json_option
def info(connection: dict, as_json: bool) -> None:
    """Firmware version, limits and temperatures of the hand (the motors stay unpowered).

    \b
    Example:
        harness hand info --can-interface pcan --can-channel PCAN_USBBUS1 --json
    """
    with _open(connection) as h:
        data = h.describe()

    def rows(d):
        lim = d["limits"]
        yield "firmware", f"{d['firmware']} ({d['firmware_date']}), serial {d['serial_no']}, on {d['link']}"
        yield "min (deg)", _floats(lim["min_deg"], 1)
        yield "max (deg)", _floats(lim["max_deg"], 1)
        yield "vlim (deg/s)", _floats(lim["vlim_deg_s"], 1)
        yield "temperatures (C)", _floats(d["temperatures_c"], 1)
        t = d["tactile"]
        yield "tactile", "not connected" if t is None else (
            f"DSACON32m serial {t['serial_no']}, {t['matrices']} matrices "
            + " ".join(f"{x}x{y}" for x, y in t["cells"]))

    _print(data, as_json, rows)


@hand.command()
@connection_options
@json_option
def read(connection: dict, as_json: bool) -> None:
    """The seven joint angles and a summary of one tactile frame.

    \b
    Example:
        harness hand read --sdh-port socket://192.168.1.42:23 --tactile-port socket://192.168.1.42:13000
    """
    with _open(connection) as h:
        angles = h.joint_angles()
        frame = h.read_tactile() if h.dsa is not None else None
    data = {"angles_deg": [round(float(a), 3) for a in angles], "tactile": None}
    if frame is not None:
        data["tactile"] = {"time_s": frame.time_s, "pads": [
            {"name": p.name, "contact_cells": p.contact_cells, "max_value": int(p.values.max()),
             "force_n": round(p.force_n, 3)} for p in frame.pads]}

    def rows(d):
        yield "angles (deg)", _floats(d["angles_deg"])
        for p in (d["tactile"] or {}).get("pads", []):
            yield p["name"], f"{plural(p['contact_cells'], 'cell')}, max {p['max_value']}, {p['force_n']:.2f} N"

    _print(data, as_json, rows)


def parse_assignments(assignments: tuple[str, ...]) -> dict[int, float]:
    """``("1=10", "finger2_distal=-5")`` -> ``{1: 10.0, 6: -5.0}``; axes by number or name."""
    from harness import sdh2

    targets: dict[int, float] = {}
    for text in assignments:
        match = re.match(r"^\s*([A-Za-z0-9_]+)\s*=\s*(-?[0-9.]+)\s*$", text)
        if not match:
            raise click.UsageError(f"write AXIS=DEG, e.g. 1=10 or finger0_proximal=10 (got {text!r})")
        axis, value = match.groups()
        if axis.isdigit():
            index = int(axis)
        elif axis in sdh2.AXIS_NAMES:
            index = sdh2.AXIS_NAMES.index(axis)
        else:
            raise click.UsageError(f"unknown axis {axis!r}; use 0-6 or one of {', '.join(sdh2.AXIS_NAMES)}")
        if not 0 <= index < sdh2.N_AXES:
            raise click.UsageError(f"axis {index} does not exist; the SDH2 has axes 0-6")
        try:
            targets[index] = float(value)
        except ValueError:
            raise click.UsageError(f"{value!r} is not an angle in degrees") from None
    if not targets:
        raise click.UsageError("give at least one AXIS=DEG")
    return targets


@hand.command()
@click.argument("assignments", nargs=-1, metavar="AXIS=DEG...")
@click.option("--velocity", type=click.FloatRange(min=0.1), default=None, metavar="DEG/S",
              help="Velocity of every axis, 0.1 deg/s up to the axis' limit [default: 40].")
@connection_options
@json_option
def move(assignments: tuple[str, ...], velocity: float | None, connection: dict, as_json: bool) -> None:
    """Move some axes to angles (deg), checked against the limits; the others keep theirs.

    Axes are numbered 0-6 in SDH order or named (knuckle, finger0_proximal, ...). The hand is
    powered off again when the command ends.

    \b
    Example:
        harness hand move 1=10 2=-5 --velocity 20 --can-interface socketcan --can-channel can0
    """
    targets = parse_assignments(assignments)
    with _open(connection) as h:
        goal = h.joint_angles()
        for axis, angle in targets.items():
            goal[axis] = angle
        reached = h.move(goal, velocity)
    data = {"target_deg": [round(float(a), 3) for a in goal], "reached_deg": [round(float(a), 3) for a in reached]}
    _print(data, as_json, lambda d: [("target (deg)", _floats(d["target_deg"])),
                                     ("reached (deg)", _floats(d["reached_deg"]))])


@hand.command()
@connection_options
@json_option
def off(connection: dict, as_json: bool) -> None:
    """Emergency stop: power the joint controllers off and hold the angles reached as targets.

    \b
    Example:
        harness hand off --can-interface socketcan --can-channel can0
    """
    with _open(connection) as h:
        stop = h.emergency_stop()
    if not stop.powered_off:
        raise HandError("the controllers did not confirm power off: " + "; ".join(stop.errors))
    angles = None if stop.angles_deg is None else [round(float(a), 3) for a in stop.angles_deg]
    _print({"powered_off": True, "angles_deg": angles}, as_json,
           lambda d: [("powered off", "yes"), ("angles (deg)", "unknown" if angles is None else _floats(angles))])


@click.command()
@click.option("--transport", type=click.Choice(["tcp", "can"]), default="tcp", show_default=True,
              help="How the joint controller is served: a TCP port, or a python-can bus (e.g. socketcan "
                   "vcan0; python-can's virtual interface only reaches clients in this process).")
@click.option("--sdh-tcp-port", type=PORT, default=0, show_default=True,
              help="TCP port of the joint controller (0: any free one).")
@click.option("--tactile-tcp-port", type=PORT, default=0, show_default=True,
              help="TCP port of the DSACON32m (0: any free one).")
@click.option("--can-interface", default="virtual", show_default=True, help="python-can interface with --transport can.")
@click.option("--can-channel", default=None, help="CAN channel with --transport can (e.g. vcan0).")
@click.option("--seed", type=click.IntRange(0, 2**63 - 1), default=1, show_default=True,
              help="Seed of the simulated hand's random streams.")
@click.option("--object", "object_name", default=None, metavar="NAME",
              help="The emulated experimenter holds this object once the fingers face each other, and lets "
                   "go once both fingers grip it with F^d.")
@fault_option
@click.option("--serve-seconds", type=click.FloatRange(min=0.0, max=1e9), default=None,
              help="Stop after this long [default: until Ctrl-C].")
@json_option
def emulate(transport, sdh_tcp_port, tactile_tcp_port, can_interface, can_channel, seed, object_name, faults,
            serve_seconds, as_json) -> None:
    """Run an emulated SDH2 in the foreground: the simulator behind both wire protocols.

    Prints the connection flags that reach it; point `harness hand ...` or
    `harness trial --backend real` at them from another terminal.

    \b
    Example:
        harness emulate --object cylinder
        harness hand read --sdh-port socket://127.0.0.1:PORT --tactile-port socket://127.0.0.1:PORT2
    """
    from harness.real.emulator import Emulator
    from harness.real.faults import FaultPlan
    from harness.recognition.models import find_builtin

    FaultPlan(faults)  # refuse a malformed fault before starting anything
    model = find_builtin(object_name) if object_name else None
    emulator = Emulator(None, seed, transport=transport, can_interface=can_interface, can_channel=can_channel,
                        sdh_tcp_port=sdh_tcp_port, tactile_tcp_port=tactile_tcp_port, faults=faults,
                        auto_object=model)
    with emulator:
        where = emulator.describe()
        if as_json:
            click.echo(json.dumps(where))
        else:
            click.echo(" ".join(f"--{k.replace('_', '-')} {v}" for k, v in where.items()))
        click.echo("emulated SDH2 running; Ctrl-C to stop", err=True)
        try:
            deadline = None if serve_seconds is None else time.monotonic() + serve_seconds
            while deadline is None or time.monotonic() < deadline:
                time.sleep(0.1 if deadline is None else max(0.0, min(0.1, deadline - time.monotonic())))
        except KeyboardInterrupt:
            click.echo("stopping the emulator", err=True)
