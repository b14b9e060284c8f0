"""The ``real`` backend: ``Hand`` on the SDH2's joint controller and its DSACON32m.

Safety, in the order it acts:

* ``Hand`` checks every target, velocity and current against ``limits`` before a primitive
  runs; ``limits`` here can only be as tight as, or tighter than, what the controller reported
  on connect (which is itself never looser than the facts sheet), and the SDH client checks
  again before a byte is sent.
* ``_power(False)`` is the emergency stop: ``power=0`` on all axes, then ``pos`` and ``p=`` with
  those angles so that powering on does not jump to an old target. It never raises: on a broken
  link it tries what it can and logs the rest. ``Hand.__exit__`` calls it on any exception
  (a timeout, a protocol error, Ctrl-C), and ``close`` calls it before letting the links go.
* After an emergency stop the hand refuses to move until ``power_on()`` is called.

The controllers are powered on lazily by the first move, so ``harness hand info`` and ``read``
never energise the motors.
"""

from __future__ import annotations

import logging
import sys
from dataclasses import dataclass, field

import numpy as np

from harness.errors import HandError
from harness.hand import Hand, HandLimits
from harness.real.config import Connection, resolve
from harness.real.sdh import SDHClient, intersect
from harness.real.timing import CONNECTION_FIELDS, SdhTiming
from harness.spec import TrialSpec

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class EStop:
    """What an emergency stop achieved."""

    powered_off: bool
    angles_deg: np.ndarray | None
    errors: tuple[str, ...] = field(default_factory=tuple)


class RealHand(Hand):
    backend = "real"

    def __init__(self, sdh: SDHClient, dsa, spec: TrialSpec, connection: Connection,
                 experimenter=None, emulator=None, owns_emulator: bool = False):
        self._sdh = sdh
        self._reported = sdh.limits
        super().__init__(spec.sensor, sdh.limits)
        self.spec = spec
        self.dsa = dsa
        self.connection = connection
        self.experimenter = experimenter
        self.emulator = emulator
        self._owns_emulator = owns_emulator
        self._powered = False
        self._estopped = False
        self._sent_velocity: np.ndarray | None = None
        self._closed = False
        self.last_estop: EStop | None = None

    # -- limits: never looser than the controller's -------------------------------------------
    @property
    def limits(self) -> HandLimits:
        return self._sdh.limits

    @limits.setter
    def limits(self, value: HandLimits) -> None:
        self._sdh.limits = intersect(value, self._reported)

    @property
    def sdh(self) -> SDHClient:
        return self._sdh

    # -- opening ------------------------------------------------------------------------------
    @classmethod
    def open(cls, spec: TrialSpec | None = None, seed: int = 0, gui: bool = False, **options) -> "RealHand":
        """Connect to both controllers. ``options`` are ``harness.real.config.Connection`` fields,
        plus ``hand_config`` (a file of them), ``emulate`` (True, or a started ``Emulator``) and
        ``experimenter`` (who presents the object; the emulator's by default when emulating)."""
        if gui:
            raise HandError("--gui opens the simulator's window; the real backend has none")
        spec = (spec or TrialSpec()).validate()
        emulator = options.pop("emulate", None)
        experimenter = options.pop("experimenter", None)
        hand_config = options.pop("hand_config", None)
        if isinstance(emulator, bool) or emulator is None:
            options["emulate"] = emulator
            emulator = None
        else:  # a started Emulator to connect to
            options["emulate"] = True
        connection = resolve(options, hand_config)
        owns = False
        if connection.emulate and emulator is None:
            from harness.real.emulator import Emulator

            emulator = Emulator(spec, seed, transport=connection.emulate_transport,
                                faults=connection.emulate_faults).start()
            owns = True
        if emulator is not None:
            changes = {"can_interface": None, "can_channel": None, "sdh_port": None, "emulate": True}
            connection = connection.replace(**{**changes, **emulator.connection})
            experimenter = experimenter or emulator.experimenter
        try:
            return cls._connect(spec, connection, experimenter, emulator, owns)
        except BaseException:
            if owns:
                emulator.stop()
            raise

    @classmethod
    def _connect(cls, spec, connection: Connection, experimenter, emulator, owns) -> "RealHand":
        from harness.real.dsa import DSAClient
        from harness.real.links import open_can, open_serial

        timing = SdhTiming(**{name: getattr(connection, name) for name in CONNECTION_FIELDS},
                           estop_timeout_s=min(SdhTiming.estop_timeout_s, connection.reply_timeout_s))
        if connection.sdh_port:
            link = open_serial(connection.sdh_port, connection.sdh_baudrate, "SDH joint controller port")
        else:
            link = open_can(connection.can_interface, connection.can_channel, connection.can_bitrate)
        dsa = None
        try:
            sdh = SDHClient(link, timing)
            sdh.connect()
            if connection.tactile_port:
                tactile = open_serial(connection.tactile_port, connection.tactile_baudrate, "DSACON32m tactile port")
                dsa = DSAClient(tactile, connection.tactile_timeout_s, connection.retries, connection.tactile_rle)
                dsa.connect()
                if connection.tactile_mode == "stream":
                    dsa.start_streaming(int(round(spec.sensor.frame_rate_hz)))
        except BaseException:
            if dsa is not None:
                dsa.link.close()
            link.close()
            raise
        return cls(sdh, dsa, spec, connection, experimenter, emulator, owns)

    # -- the experimenter -----------------------------------------------------------------------
    def present_object(self, model) -> None:
        """A person places the object (asked on a terminal); when emulating, the emulated one."""
        if self.experimenter is not None:
            self.experimenter.present(model)
        else:
            _ask(f"Hold the {model.name} between fingers 0 and 2 and press Enter to close the fingers: ")

    def let_go(self) -> None:
        if self.experimenter is not None:
            self.experimenter.let_go()
        else:
            _ask("The grasp holds: let go of the object and press Enter: ")

    def object_truth(self):
        """Known only when emulating (the emulated world's pose); on the real hand None."""
        truth = getattr(self.experimenter, "object_truth", None)
        return truth() if truth is not None else None

    def object_dropped(self) -> bool:
        dropped = getattr(self.experimenter, "object_dropped", None)
        return bool(dropped()) if dropped is not None else False

    # -- primitives ---------------------------------------------------------------------------
    def _read_angles(self) -> np.ndarray:
        return self._sdh.positions()

    def _move(self, targets_deg: np.ndarray, velocity_deg_s: np.ndarray) -> None:
        if self._estopped:
            raise HandError("the hand was emergency-stopped; call power_on() (or open it again) to move")
        if not self._powered:
            self._sdh.power(True)
            self._powered = True
        if self._sent_velocity is None or not np.array_equal(velocity_deg_s, self._sent_velocity):
            self._sdh.set_velocities(velocity_deg_s)
            self._sent_velocity = np.array(velocity_deg_s, dtype=float)
        self._sdh.set_targets(targets_deg)
        self._sdh.wait_until_still(self._sdh.start_move())

    def _read_tactile_values(self) -> tuple[list[np.ndarray], float]:
        if self.dsa is None:
            raise HandError("no tactile controller connected: give --tactile-port (a serial device or "
                            "socket://host:13000)")
        frame = self.dsa.latest_frame() if self.dsa.streaming_hz else self.dsa.read_frame()
        return self.dsa.pads(frame), frame.timestamp_ms / 1000.0

    def _power(self, on: bool) -> None:
        if on:
            self.power_on()
        else:
            self.emergency_stop()

    def _set_currents(self, currents_a: np.ndarray) -> None:
        self._sdh.set_currents("ilim", currents_a)

    def _close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            if not self._estopped:
                self.emergency_stop()
        finally:
            try:
                if self.dsa is not None:
                    self.dsa.close()
                self._sdh.link.close()
            finally:
                if self._owns_emulator:
                    self.emulator.stop()

    # -- backend-specific API -------------------------------------------------------------------
    def power_on(self) -> None:
        """Power the seven axes (clears an emergency stop)."""
        self._sdh.power(True)
        self._powered = True
        self._estopped = False

    def emergency_stop(self) -> EStop:
        """Power off, then hold the angles reached as targets. Never raises; see ``last_estop``."""
        self._estopped = True
        self._powered = False
        try:
            off, angles, errors = self._sdh.emergency_stop()
        except BaseException as exc:  # Ctrl-C again, or a bug: the stop must not mask the first error
            off, angles, errors = False, None, [f"{type(exc).__name__}: {exc}"]
        for error in errors:
            log.error("emergency stop: %s", error)
        self.last_estop = EStop(off, angles, tuple(errors))
        if off:
            log.info("emergency stop: controllers powered off")
        return self.last_estop

    def describe(self) -> dict:
        """Firmware, limits and temperatures of the joint controller, and the tactile controller's info."""
        sdh = self._sdh
        lim = self.limits
        info = {
            "firmware": sdh.firmware,
            "firmware_date": sdh.command("ver_date").text,
            "id": sdh.command("id").text,
            "serial_no": sdh.command("sn").text,
            "link": sdh.link.description,
            "limits": {"min_deg": list(lim.min_deg), "max_deg": list(lim.max_deg),
                       "vlim_deg_s": list(lim.vlim_deg_s), "max_current_a": lim.max_current_a,
                       "alim_deg_s2": None if sdh.acceleration_limits is None else sdh.acceleration_limits.tolist()},
            "temperatures_c": sdh.temperatures().tolist(),
            "tactile": None,
        }
        if self.dsa is not None:
            c, s = self.dsa.controller, self.dsa.sensor
            info["tactile"] = {
                "link": self.dsa.link.description, "serial_no": c.serial_no, "hw_version": c.hw_version,
                "sw_version": c.sw_version, "matrices": s.nb_matrices, "sensor_serial_no": s.serial_no,
                "cells": [[m.cells_x, m.cells_y] for m in self.dsa.matrices],
                "texel_mm": [[round(m.texel_width, 3), round(m.texel_height, 3)] for m in self.dsa.matrices],
            }
        return info


def _ask(prompt: str) -> None:
    """Wait for Enter on a terminal; without one (a script, a test) carry straight on."""
    stdin = sys.stdin
    try:
        interactive = stdin is not None and stdin.isatty()
    except (AttributeError, ValueError, OSError):
        interactive = False
    if interactive:
        sys.stderr.write(prompt)
        sys.stderr.flush()
        stdin.readline()
    else:
        log.warning("not waiting for the experimenter (stdin is not a terminal): %s", prompt.strip())
