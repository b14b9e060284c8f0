"""The SDH2 joint controller's side of the ASCII protocol, played by a ``SimHand``.

``handle`` takes one command line and returns the reply line, transport-free; the emulator's
CAN and TCP servers carry the bytes. ``m`` answers ``M=<seconds>`` at once and the simulated
hand performs the move in a motion thread (``SimHand.move``), so ``state`` reports the axes
positioning until the simulation has settled, as on the real hand; the duration is the
trapezoidal profile's at the set velocities and accelerations. Everything touching the
simulation holds the emulator's lock, so PyBullet is only ever used by one thread at a time.

The emulated firmware checks its limits too and refuses a value outside them with an error
code (a real controller may clamp instead); each refusal is recorded in ``violations``, so a
test can show that the client never tried. Error codes other than 13 (unknown command, from
the facts sheet) are the emulator's choice.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from typing import Callable

import numpy as np

from harness import sdh2
from harness.errors import HarnessError, ProtocolError
from harness.motion import move_time_s
from harness.real.ascii import format_values, parse_command, parse_number
from harness.real.faults import Fault, FaultPlan

log = logging.getLogger(__name__)

N = sdh2.N_AXES
FIRMWARE = "0.0.3.3"
E_UNKNOWN_COMMAND = 13  # facts sheet
E_BAD_ARGUMENT = 14  # emulator's choice
E_OUT_OF_RANGE = 24  # emulator's choice
E_AXIS_DISABLED = 28  # emulator's choice
TEMPERATURES = (38.0, 38.5, 39.0, 38.2, 38.8, 38.1, 38.6, 44.0, 41.0)
DEFAULT_CURRENTS = {"ilim": 0.5, "igrip": 0.5, "ihold": 0.1}


@dataclass(frozen=True)
class EmulatedLimits:
    """What the emulated controller reports for ``p_min``, ``p_max``, ``vlim``, ``alim``."""

    p_min: tuple[float, ...] = tuple(sdh2.MIN_DEG.tolist())
    p_max: tuple[float, ...] = tuple(sdh2.MAX_DEG.tolist())
    vlim: tuple[float, ...] = tuple(sdh2.VLIM_DEG_S.tolist())
    alim: tuple[float, ...] = tuple(sdh2.ALIM_DEG_S2.tolist())
    max_current_a: float = sdh2.MAX_CURRENT_A


def move_duration(start, target, velocity, acceleration) -> float:
    """Seconds for the slowest axis on the controller's profile (``harness.motion``); an axis
    asked to move at no velocity or acceleration never arrives."""
    d = np.abs(np.asarray(target, float) - np.asarray(start, float))
    v, a = np.asarray(velocity, float), np.asarray(acceleration, float)
    if np.any((d > 0) & ((v <= 0) | (a <= 0))):
        return float("inf")
    return move_time_s(start, target, np.where(v > 0, v, 1.0), np.where(a > 0, a, 1.0))


class _Refused(Exception):
    def __init__(self, code: int):
        self.code = code


class SdhEmulation:
    """One emulated joint controller; ``handle(line) -> (reply or None, fault or None)``."""

    def __init__(self, hand, lock: threading.RLock, faults: FaultPlan | None = None,
                 limits: EmulatedLimits | None = None, on_move_done: Callable[[], None] | None = None):
        self.hand = hand
        self.lock = lock
        self.faults = faults or FaultPlan()
        self.limits = limits or EmulatedLimits()
        self.on_move_done = on_move_done
        with lock:
            self.targets = np.array(hand.joint_angles(), dtype=float)
            hand._power(False)  # the controllers come up unpowered
        self.velocities = np.full(N, sdh2.DEFAULT_VELOCITY_DEG_S)
        self.accelerations = np.array(self.limits.alim, dtype=float)
        self.currents = {k: np.full(N, v) for k, v in DEFAULT_CURRENTS.items()}
        self.power = np.zeros(N, dtype=int)
        self.settings = {"con": 0, "vp": 0}
        self.moving = False
        self.motion_error: str | None = None
        self.received: list[str] = []
        self.violations: list[str] = []
        self._motion: threading.Thread | None = None

    @property
    def powered(self) -> bool:
        return bool(np.any(self.power))

    # -- the protocol -------------------------------------------------------------------------
    def handle(self, line: str) -> tuple[str | None, Fault | None]:
        text = line.strip()
        if not text:
            return None, None  # the lone space line that flushes the controller
        self.received.append(text)
        try:
            name, axis, arg = parse_command(text)
        except ProtocolError:
            return f"E{E_UNKNOWN_COMMAND}", None
        fault = self.faults.on_command(name)
        if fault is not None and fault.kind == "error":
            return f"E{fault.code}", fault
        try:
            return self._execute(name, axis, arg), fault
        except _Refused as refused:
            return f"E{refused.code}", fault

    def _execute(self, name: str, axis: int | None, arg: str | None) -> str:
        if axis is not None and not 0 <= axis < N:
            raise _Refused(E_OUT_OF_RANGE)
        if name in _SCALARS:
            if axis is not None:
                raise _Refused(E_BAD_ARGUMENT)
            return _SCALARS[name](self, arg)
        if name not in self._readers():
            raise _Refused(E_UNKNOWN_COMMAND)
        if arg is not None:
            self._write(name, axis, arg)
        values = self._readers()[name]()
        head = name.upper() if axis is None else f"{name.upper()}({axis})"
        shown = values if axis is None else values[axis:axis + 1]
        decimals = 0 if name in ("state", "power") else 1 if name == "temp" else 3
        return f"{head}={format_values(shown, decimals)}"

    def _readers(self) -> dict[str, Callable[[], np.ndarray]]:
        lim = self.limits
        return {
            "pos": self._angles, "p": lambda: self.targets, "v": lambda: self.velocities,
            "a": lambda: self.accelerations, "vel": lambda: self.velocities * self.moving,
            "vlim": lambda: np.array(lim.vlim), "alim": lambda: np.array(lim.alim),
            "p_min": lambda: np.array(lim.p_min), "p_max": lambda: np.array(lim.p_max),
            "state": self._states, "power": lambda: self.power.astype(float),
            "temp": lambda: np.array(TEMPERATURES),
            **{k: (lambda k=k: self.currents[k]) for k in self.currents},
        }

    def _angles(self) -> np.ndarray:
        with self.lock:
            return np.array(self.hand.joint_angles(), dtype=float)

    def _states(self) -> np.ndarray:
        states = np.where(self.power == 1, 1 if self.moving else 0, 6)
        return states.astype(float)

    def _write(self, name: str, axis: int | None, arg: str) -> None:
        writable = {"p": self.targets, "v": self.velocities, "a": self.accelerations, "power": None, **self.currents}
        if name not in writable:
            raise _Refused(E_BAD_ARGUMENT)
        try:
            values = np.array([parse_number(v) for v in arg.split(",")])
        except ProtocolError:
            raise _Refused(E_BAD_ARGUMENT) from None
        if values.shape != ((N,) if axis is None else (1,)):
            raise _Refused(E_BAD_ARGUMENT)
        new = (self.power.astype(float) if name == "power" else writable[name]).copy()
        new[slice(None) if axis is None else slice(axis, axis + 1)] = values
        self._check(name, new)
        if name == "power":
            self._set_power(new.astype(int))
        else:
            writable[name][:] = new

    def _check(self, name: str, values: np.ndarray) -> None:
        lim = self.limits
        bounds = {"p": (np.array(lim.p_min), np.array(lim.p_max)), "v": (1e-9, np.array(lim.vlim)),
                  "a": (1e-9, np.array(lim.alim)), "power": (0.0, 1.0)}
        lo, hi = bounds.get(name, (0.0, lim.max_current_a))
        if np.any(values < np.asarray(lo) - 1e-9) or np.any(values > np.asarray(hi) + 1e-9):
            self.violations.append(f"{name}={values.tolist()}")
            log.warning("emulated SDH refuses %s=%s (outside its limits)", name, values.tolist())
            raise _Refused(E_OUT_OF_RANGE)
        if name == "power" and np.any(values != np.round(values)):
            raise _Refused(E_BAD_ARGUMENT)

    def _set_power(self, power: np.ndarray) -> None:
        self.wait_idle()
        with self.lock:
            self.power = power
            on = bool(np.all(power == 1))
            self.hand._power(on)
            if on:
                self.hand.world.command(self.targets)  # the servos hold the current targets

    # -- moving -------------------------------------------------------------------------------
    def duration(self) -> float:
        return move_duration(self._angles(), self.targets, self.velocities, self.accelerations)

    def start_move(self) -> float:
        if not np.all(self.power == 1):
            raise _Refused(E_AXIS_DISABLED)
        self.wait_idle()
        duration = self.duration()
        self.moving = True
        self.motion_error = None
        self._motion = threading.Thread(target=self._run_move, args=(self.targets.copy(), self.velocities.copy()),
                                        name="emulated-sdh-motion", daemon=True)
        self._motion.start()
        return duration

    def _run_move(self, targets: np.ndarray, velocities: np.ndarray) -> None:
        try:
            with self.lock:
                self.hand.move(targets, velocities)
            if self.on_move_done is not None:
                self.on_move_done()
        except HarnessError as exc:
            self.motion_error = str(exc)
            log.warning("emulated move failed: %s", exc)
        finally:
            self.moving = False

    def wait_idle(self) -> None:
        motion = self._motion
        if motion is not None and motion is not threading.current_thread():
            motion.join()

    def stop(self) -> None:
        self.wait_idle()
        self.targets = self._angles()


def _scalar(reply: Callable[["SdhEmulation"], str]):
    def run(emu: SdhEmulation, arg: str | None) -> str:
        if arg is not None:
            raise _Refused(E_BAD_ARGUMENT)
        return reply(emu)
    return run


def _setting(name: str):
    def run(emu: SdhEmulation, arg: str | None) -> str:
        if arg is not None:
            if arg.strip() not in ("0", "1", "2") or (name == "vp" and arg.strip() == "2"):
                raise _Refused(E_BAD_ARGUMENT)
            emu.settings[name] = int(arg)
        return f"{name.upper()}={emu.settings[name]}"
    return run


def _stop(emu: SdhEmulation) -> str:
    emu.stop()
    return "STOP"


_SCALARS: dict[str, Callable[[SdhEmulation, str | None], str]] = {
    "ver": _scalar(lambda e: f"VER={FIRMWARE}"),
    "ver_date": _scalar(lambda e: "VER_DATE=emulated"),
    "id": _scalar(lambda e: "ID=0"),
    "sn": _scalar(lambda e: "SN=0"),
    "numaxis": _scalar(lambda e: f"NUMAXIS={N}"),
    "m": _scalar(lambda e: f"M={e.start_move():.3f}"),
    "get_duration": _scalar(lambda e: f"GET_DURATION={e.duration():.3f}"),
    "stop": _scalar(_stop),
    "con": _setting("con"),
    "vp": _setting("vp"),
}
