"""An emulated SDH2: both wire protocols, with a ``SimHand`` playing the hand behind them.

The joint controller answers ASCII on a python-can bus (the ``virtual`` interface, in this
process, by default) or on a TCP port on 127.0.0.1; the DSACON32m serves frames from the
simulated pads on another TCP port on 127.0.0.1. The real client code (``RealHand``) then runs
end to end against it, faults included (``harness.real.faults``).

The experimenter who holds the object is part of the emulated world: ``Emulator.experimenter``
places the object and lets it go in the simulation, and ``RealHand`` calls it where a person
would act. For an emulator in another process (``harness emulate --object NAME``) the
experimenter behaves like a person: presents the object on their own once the hand has turned
into the two-finger pose, holds it while the fingers close, and lets go once the grip holds (the
pads of both fingers at F^d, the grasp's own criterion).

Deterministic for a seed: the simulation only advances on moves, tactile requests and the
experimenter's actions, each counted, never on the clock (see ``emu_dsa`` for streaming).
"""

from __future__ import annotations

import itertools
import logging
import os
import threading
from typing import Any, Iterable

from harness.errors import HandError, ProtocolError
from harness.hand import TWO_FINGER_KNUCKLE_DEG
from harness.real import dsa_packets as pk
from harness.real.emu_dsa import GREETING, DsaEmulation
from harness.real.emu_net import CanResponder, LineSplitter, TcpServer, recv_some, reply_chunks
from harness.real.emu_sdh import EmulatedLimits, SdhEmulation
from harness.real.faults import Fault, FaultPlan
from harness.spec import TrialSpec

log = logging.getLogger(__name__)

_CHANNELS = itertools.count(1)


class Experimenter:
    """The person holding the object, inside the emulated world."""

    def __init__(self, emulator: "Emulator", auto_model=None):
        self.emulator = emulator
        self.auto_model = auto_model
        self.presented = None
        self.released = False

    def present(self, model) -> None:
        emu = self.emulator
        emu.sdh.wait_idle()
        with emu.lock:
            emu.hand.present_object(model)
        self.presented = model
        emu.dsa.world_changed()

    def let_go(self) -> None:
        emu = self.emulator
        emu.sdh.wait_idle()
        with emu.lock:
            emu.hand.let_go()
        emu.dsa.world_changed()

    def object_truth(self):
        """The object's true pose in the emulated world (what only a simulation can know)."""
        with self.emulator.lock:
            return self.emulator.hand.object_truth()

    def object_dropped(self) -> bool:
        with self.emulator.lock:
            return self.emulator.hand.object_dropped()

    def after_move(self) -> None:
        """With ``auto_model``, as a person would: present it once the fingers face each other
        (knuckle at 90 deg), then let go once both fingers grip it with F^d."""
        if self.auto_model is None or self.released:
            return
        hand = self.emulator.hand
        with self.emulator.lock:
            if self.presented is None:
                if abs(float(hand.joint_angles()[0]) - TWO_FINGER_KNUCKLE_DEG) < 1.0:
                    hand.present_object(self.auto_model)
                    self.presented = self.auto_model
                    log.info("emulated experimenter holds the %s between fingers 0 and 2", self.auto_model.name)
                return
            if not grip_holds(hand, self.emulator.spec.grasp.force_desired_n):
                return
            hand.let_go()
            self.released = True
        log.info("emulated experimenter lets go of the %s: the grip holds", self.auto_model.name)


#: The fraction of F^d at which the emulated experimenter feels the grip hold. The hand judges
#: F^d from its pads' counts (thresholded, noisy), the experimenter from the solver's forces: the
#: two differ by a few per cent, and letting go one closing step late leaves the hand rolling
#: an object that is still held.
GRIP_FELT = 0.9


def grip_holds(hand, force_n: float) -> bool:
    """Both fingers (0 and 2) press the object with about ``force_n`` (``GRIP_FELT``), by the
    simulator's contact forces (no sensor noise drawn: the emulated world's random streams are
    untouched)."""
    from harness.pads import PADS

    _, _, rotations, origins = hand.tactile.ray_segments()
    forces = hand.tactile.pad_forces(hand.object, rotations, origins)
    per_finger = {finger: sum(f for f, pad in zip(forces, PADS) if pad.finger == finger) for finger in (0, 2)}
    log.debug("emulated experimenter feels %.2f N and %.2f N", per_finger[0], per_finger[2])
    return all(f >= GRIP_FELT * force_n for f in per_finger.values())


class Emulator:
    """Start with ``start()`` (or ``with Emulator(...) as emu``); connect with ``emu.connection``."""

    def __init__(self, spec: TrialSpec | None = None, seed: int = 0, *, transport: str = "can",
                 can_interface: str = "virtual", can_channel: str | None = None, sdh_tcp_port: int = 0,
                 tactile_tcp_port: int = 0, faults: Iterable[Fault | str] = (), limits: EmulatedLimits | None = None,
                 greet: bool = True, streaming_at_start: bool = False, auto_object=None):
        from harness.sim.hand import SimHand

        if transport not in ("can", "tcp"):
            raise ValueError(f"transport must be 'can' or 'tcp', not {transport!r}")
        self.spec = (spec or TrialSpec()).validate()
        self.seed = seed
        self.transport = transport
        self.can_interface = can_interface
        self.can_channel = can_channel or f"harness-emulator-{os.getpid()}-{next(_CHANNELS)}"
        self.lock = threading.RLock()
        self.faults = FaultPlan(faults)
        self.hand = SimHand(self.spec, seed)
        self.experimenter = Experimenter(self, auto_object)
        self.sdh = SdhEmulation(self.hand, self.lock, self.faults, limits, on_move_done=self._move_done)
        self.dsa = DsaEmulation(self.hand, self.lock, self.faults, greet, streaming_at_start)
        self._ports = (sdh_tcp_port, tactile_tcp_port)
        self._servers: list[Any] = []
        self.started = False

    # -- life cycle ---------------------------------------------------------------------------
    def start(self) -> "Emulator":
        import can

        sdh_port, tactile_port = self._ports
        try:
            if self.transport == "can":
                try:
                    bus = can.Bus(interface=self.can_interface, channel=self.can_channel, bitrate=1_000_000)
                except (can.CanError, ImportError, OSError, ValueError, TypeError) as exc:
                    raise HandError(f"cannot serve on CAN interface {self.can_interface!r} channel "
                                    f"{self.can_channel!r}: {exc}") from None
                self.sdh_server = CanResponder(bus, self.sdh.handle).start()
            else:
                self.sdh_server = TcpServer(self._serve_sdh, sdh_port, name="sdh").start()
            self._servers.append(self.sdh_server)
            self.tactile_server = TcpServer(self._serve_dsa, tactile_port, name="dsacon").start()
            self._servers.append(self.tactile_server)
        except OSError as exc:  # a port in use, or not ours to bind
            self.stop()
            raise HandError(f"the emulator cannot open its ports: {exc.strerror or exc}") from None
        except Exception:
            self.stop()
            raise
        self.started = True
        return self

    def stop(self) -> None:
        for server in reversed(self._servers):
            server.stop()
        self._servers.clear()
        self.sdh.wait_idle()
        with self.lock:
            self.hand.close()
        self.started = False

    def __enter__(self) -> "Emulator":
        return self if self.started else self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- what a client needs --------------------------------------------------------------------
    @property
    def connection(self) -> dict[str, Any]:
        """``RealHand.open`` options that reach this emulator."""
        options: dict[str, Any] = {"tactile_port": self.tactile_server.url, "poll_s": 0.001,
                                   "wait_full_duration": False}
        if self.transport == "can":
            options.update(can_interface=self.can_interface, can_channel=self.can_channel)
        else:
            options["sdh_port"] = self.sdh_server.url
        return options

    @property
    def powered(self) -> bool:
        """True while any joint controller axis is powered."""
        return self.sdh.powered

    def describe(self) -> dict[str, str]:
        where = {"tactile_port": self.tactile_server.url}
        if self.transport == "can":
            where.update(can_interface=self.can_interface, can_channel=self.can_channel)
        else:
            where["sdh_port"] = self.sdh_server.url
        return where

    def _move_done(self) -> None:
        self.experimenter.after_move()
        self.dsa.world_changed()

    # -- connections --------------------------------------------------------------------------
    def _serve_sdh(self, conn, stopping: threading.Event) -> None:
        lines = LineSplitter()
        while not stopping.is_set():
            data = recv_some(conn)
            if data is None:
                return
            for line in lines.feed(data):
                out = b"".join(reply_chunks(*self.sdh.handle(line)))
                if out:
                    conn.sendall(out)

    def _serve_dsa(self, conn, stopping: threading.Event) -> None:
        send_lock = threading.Lock()
        closed = threading.Event()

        def send(data: bytes) -> None:
            with send_lock:
                conn.sendall(data)

        def stream() -> None:
            while not (stopping.is_set() or closed.is_set()):
                rate = self.dsa.rate_hz
                packet = self.dsa.stream_tick() if rate else None
                if packet:
                    try:
                        send(packet)
                    except OSError:
                        return
                stopping.wait(1.0 / rate if rate else 0.01)

        streamer = threading.Thread(target=stream, name="emulator-dsacon-stream", daemon=True)
        streamer.start()
        reader = pk.PacketReader()
        greeted = not self.dsa.greet
        try:
            while not stopping.is_set():
                data = recv_some(conn)
                if data is None:
                    return
                reader.feed(data)
                while True:
                    try:
                        packet = reader.next()
                    except ProtocolError as exc:  # a corrupt request: the controller ignores it
                        log.debug("emulated DSACON32m ignores a bad request: %s", exc)
                        continue
                    if packet is None:
                        break
                    if not greeted:  # the power-up greeting arrives late, among the first replies
                        send(GREETING)
                        greeted = True
                    for reply in self.dsa.handle(packet):
                        send(reply)
        finally:
            closed.set()
            streamer.join(timeout=1.0)
