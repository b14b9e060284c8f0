"""The one abstract ``Hand``: what the trial controller may ask of any SDH2, simulated or real.

Like python-can's ``BusABC``, the public methods hold the policy (limit checks, bookkeeping,
the grasp loop) and backends implement a few private primitives. Nothing reaches a backend's
``_move`` that has not passed ``HandLimits.check_targets``; the real backend relies on this.

Use a hand as a context manager: leaving the block by an exception powers the controllers off
before the error travels on, which is the safety rule for the real hand.
"""

from __future__ import annotations

import logging
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, replace

import numpy as np

from harness import kinematics, sdh2
from harness.dead_cells import DeadCells
from harness.errors import GraspError, HandLimitError
from harness.motion import move_time_s
from harness.spec import GraspSpec, SensorSpec
from harness.tactile import PadReading, TactileFrame, live_values, summarise

log = logging.getLogger(__name__)

#: The axes Algorithm 1 moves: proximal and distal of fingers 0 and 2.
GRASP_AXES = (1, 2, 5, 6)
#: Axis 0 at 90 deg turns fingers 0 and 2 to face each other; the thumb folds away.
TWO_FINGER_KNUCKLE_DEG = 90.0
THUMB_PARKED_DEG = (-90.0, 0.0)


@dataclass(frozen=True)
class HandLimits:
    """Joint (deg), velocity (deg/s) and current (A) limits, per SDH axis."""

    min_deg: tuple[float, ...] = tuple(sdh2.MIN_DEG)
    max_deg: tuple[float, ...] = tuple(sdh2.MAX_DEG)
    vlim_deg_s: tuple[float, ...] = tuple(sdh2.VLIM_DEG_S)
    max_current_a: float = sdh2.MAX_CURRENT_A

    def check_targets(self, targets_deg: np.ndarray) -> np.ndarray:
        targets = np.asarray(targets_deg, dtype=float)
        if targets.shape != (sdh2.N_AXES,) or not np.all(np.isfinite(targets)):
            raise HandLimitError(f"a target needs {sdh2.N_AXES} finite angles, got {targets_deg!r}")
        lo, hi = np.asarray(self.min_deg), np.asarray(self.max_deg)
        bad = np.flatnonzero((targets < lo - 1e-9) | (targets > hi + 1e-9))
        if bad.size:
            i = int(bad[0])
            raise HandLimitError(f"axis {i} target {targets[i]:.3f} deg is outside {lo[i]:g}..{hi[i]:g} deg")
        return targets

    def check_velocities(self, velocities: np.ndarray) -> np.ndarray:
        v = np.broadcast_to(np.asarray(velocities, dtype=float), (sdh2.N_AXES,)).copy()
        if not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise HandLimitError(f"velocities must be positive and finite, got {velocities!r}")
        bad = np.flatnonzero(v > np.asarray(self.vlim_deg_s) + 1e-9)
        if bad.size:
            i = int(bad[0])
            raise HandLimitError(f"axis {i} velocity {v[i]:g} deg/s exceeds its limit {self.vlim_deg_s[i]:g} deg/s")
        return v

    def check_currents(self, currents: np.ndarray) -> np.ndarray:
        c = np.broadcast_to(np.asarray(currents, dtype=float), (sdh2.N_AXES,)).copy()
        if not np.all(np.isfinite(c)) or np.any(c < 0) or np.any(c > self.max_current_a + 1e-12):
            raise HandLimitError(f"motor currents must be within 0..{self.max_current_a:g} A, got {currents!r}")
        return c


@dataclass(frozen=True)
class Contact:
    """A contact on one of the two facing fingers, in the grasp plane (finger 0's base frame).

    ``point`` is the undeformed pad surface at the tactile centroid; ``surface`` is the object
    surface, found by moving ``indentation`` along the inward normal.
    """

    pad: PadReading
    point: np.ndarray  # (2,) x, z
    normal: np.ndarray  # (2,) outward pad normal
    force_n: float
    tangent: np.ndarray  # (2,) the pad surface's direction of growing u

    @property
    def surface(self) -> np.ndarray:
        return self.point - self.pad.indentation_m * self.normal

    @property
    def u(self) -> float:
        """Arc coordinate of the contact on its pad (m)."""
        return float(self.pad.centroid_uv[0])


@dataclass(frozen=True)
class ContactPair:
    """P1 on finger 0 (the paper's f1) and P2 on finger 2 (f2); either may be missing."""

    p1: Contact | None
    p2: Contact | None

    @property
    def complete(self) -> bool:
        return self.p1 is not None and self.p2 is not None

    @property
    def force_n(self) -> float:
        """F_i = (F1 + F2) / 2, eq. (6)."""
        return 0.5 * (finger_force(self.p1) + finger_force(self.p2))


def finger_force(contact: Contact | None) -> float:
    return 0.0 if contact is None else contact.force_n


@dataclass(frozen=True)
class GraspResult:
    steps: int
    angles_deg: np.ndarray
    frame: TactileFrame
    contacts: ContactPair


@dataclass
class HandClock:
    """The time model of the real hand: what its controller's profiles (``harness.motion``) and
    the sensor's frame rate make of what was asked of it. Not a measurement: the backend's own
    clock (``Hand.time_s``) is that. On ``sim`` the two should agree, which checks the simulated
    joints (a test and ``trial --json``'s ``hand_model_s`` beside ``hand_s``)."""

    hand_s: float = 0.0
    moves: int = 0
    frames: int = 0

    def add_move(self, start: np.ndarray, target: np.ndarray, velocity: np.ndarray) -> None:
        self.hand_s += move_time_s(start, target, velocity)
        self.moves += 1

    def add_wait(self, seconds: float) -> None:
        """The hand holds still on purpose (the grasp settling after the experimenter lets go)."""
        self.hand_s += seconds

    def add_frame(self, frame_rate_hz: float) -> None:
        self.hand_s += 1.0 / frame_rate_hz
        self.frames += 1


class Hand(ABC):
    """An SDH2. Angles in degrees, SDH axis order (see ``harness.sdh2``)."""

    #: Registry name of the backend (``sim``, ``real``).
    backend: str = "abstract"

    def __init__(self, sensor: SensorSpec | None = None, limits: HandLimits | None = None):
        self.sensor = sensor or SensorSpec()
        self.limits = limits or HandLimits()
        self.clock = HandClock()
        self.dead_cells = DeadCells(self.sensor.threshold_counts)
        self.velocity_deg_s = np.full(sdh2.N_AXES, sdh2.DEFAULT_VELOCITY_DEG_S)
        #: The fastest velocity any move has commanded (deg/s), beside what the backend measured.
        self.max_commanded_deg_s = 0.0
        self._last_target: np.ndarray | None = None

    # -- public API ---------------------------------------------------------------------------
    def joint_angles(self) -> np.ndarray:
        """Measured angles of the seven axes (deg)."""
        return np.asarray(self._read_angles(), dtype=float)

    def move(self, targets_deg: np.ndarray, velocity_deg_s: np.ndarray | float | None = None) -> np.ndarray:
        """Move all seven axes to ``targets_deg`` and wait; returns the angles reached.

        Targets and velocities are checked against the limits first; nothing is sent otherwise.
        """
        targets = self.limits.check_targets(targets_deg)
        velocity = self.limits.check_velocities(self.velocity_deg_s if velocity_deg_s is None else velocity_deg_s)
        start = self._last_target if self._last_target is not None else self.joint_angles()
        self._move(targets, velocity)
        self._last_target = targets
        self.clock.add_move(start, targets, velocity)
        moving = np.abs(targets - start) > 0
        if moving.any():
            self.max_commanded_deg_s = max(self.max_commanded_deg_s, float(velocity[moving].max()))
        return self.joint_angles()

    def time_s(self) -> float:
        """The backend's own clock (s): simulated time on ``sim``, the wall clock on ``real``."""
        return self._clock_s()

    @property
    def max_joint_speed_deg_s(self) -> float | None:
        """The fastest any axis has turned (deg/s), where the backend measures it (the sim)."""
        return None

    def set_velocity(self, velocity_deg_s: np.ndarray | float) -> None:
        self.velocity_deg_s = self.limits.check_velocities(velocity_deg_s)

    def set_current_limits(self, currents_a: np.ndarray | float) -> None:
        self._set_currents(self.limits.check_currents(currents_a))

    def read_tactile(self) -> TactileFrame:
        """One tactile frame of all six pads, with hand-frame centroids at the current angles."""
        values, time_s = self._read_tactile_values()
        poses = kinematics.pad_link_poses(self.joint_angles())
        self.clock.add_frame(self.sensor.frame_rate_hz)
        repaired = self.dead_cells.repair(values)
        frame = summarise(repaired, self.sensor, poses, time_s)
        if repaired is values:
            return frame
        # the summary is of the filled cells; the frame keeps what the pads sent
        return TactileFrame(tuple(replace(r, values=live_values(r.layout, v)) for r, v in zip(frame.pads, values)),
                            frame.time_s)

    def contact_points(self, frame: TactileFrame | None = None) -> ContactPair:
        """P1 (finger 0) and P2 (finger 2) in finger 0's base frame, from a tactile frame."""
        frame = frame or self.read_tactile()
        return ContactPair(_finger_contact(frame, 0), _finger_contact(frame, 2))

    @classmethod
    def open(cls, spec, seed: int = 0, **options) -> "Hand":
        """Make a hand of this backend for a trial spec; ``options`` are backend-specific."""
        raise NotImplementedError(f"backend {cls.backend} cannot be opened")

    def present_object(self, model) -> None:
        """The experimenter holds ``model`` between fingers 0 and 2 (Algorithm 1 starts here).

        On the real hand a person does this, so the default does nothing; the simulator places
        the object and preshapes the fingers around it.
        """

    def let_go(self) -> None:
        """The experimenter lets go once the grasp holds the object (default: nothing to do)."""

    def object_truth(self):
        """The object's true planar pose where the backend knows it (the simulator); else None."""
        return None

    def object_dropped(self) -> bool:
        """True when the backend knows the object has fallen (the simulator); else False."""
        return False

    @property
    def last_target(self) -> np.ndarray | None:
        """The last target that was sent (deg), or None before the first move."""
        return None if self._last_target is None else self._last_target.copy()

    def prepare_two_finger_grasp(self, grasp: GraspSpec) -> np.ndarray:
        """Turn axis 0 so fingers 0 and 2 face each other, open them as wide as the hand goes
        (``GraspSpec.open_deg``) and fold the thumb out of the way. The preshape does not depend
        on the object: the hand does not know it, so it opens for the largest it can hold."""
        proximal, distal = grasp.preshape_deg()
        q = np.array([TWO_FINGER_KNUCKLE_DEG, proximal, distal, *THUMB_PARKED_DEG, proximal, distal])
        return self.move(q)

    def close_until(self, grasp: GraspSpec) -> GraspResult:
        """Algorithm 1, lines 1-5: close fingers 0 and 2 until F_i >= F^d.

        A person closes fast until the fingers touch, then carefully: a finger whose pad reads
        nothing closes by ``fast_delta_theta_deg`` a step (the hand opened as wide as it can, so
        the way to the object is long), one that touches by the paper's delta-theta. Each step
        adds the step to a finger's proximal joint and ``distal_ratio`` times it to its distal
        joint. Our reading of line 3: a finger whose own pad force has reached F^d stops closing
        while the other catches up, so the finger that touches first does not press the object
        into the experimenter's hand; the grasp is done when F_i = (F1 + F2)/2 >= F^d.
        Raises ``GraspError`` when ``max_close_steps`` pass without it, or at a joint limit.
        """
        target = self._last_target if self._last_target is not None else self.joint_angles()
        contacts = ContactPair(None, None)
        for i in range(1, grasp.max_close_steps + 1):
            target, angles, frame, contacts = self._close_step(target, contacts, grasp, (sdh2.FINGER0, sdh2.FINGER2))
            if contacts.force_n >= grasp.force_desired_n:
                log.info("grasp reached %.2f N after %d steps", contacts.force_n, i)
                return GraspResult(i, angles, frame, contacts)
        raise GraspError(f"no grasp: F_i stayed below {grasp.force_desired_n:g} N for {grasp.max_close_steps} steps")

    def reestablish(self, finger: sdh2.Finger, grasp: GraspSpec, max_steps: int) -> GraspResult | None:
        """Close one finger (as ``close_until`` does: fast while its pad reads nothing, then by
        delta-theta) until its own force reaches F^d, while the other finger holds still and
        holds the object. None when ``max_steps`` pass without it or at a joint limit."""
        target = self.last_target if self.last_target is not None else self.joint_angles()
        contacts = self.contact_points()
        for i in range(1, max_steps + 1):
            try:
                target, angles, frame, contacts = self._close_step(target, contacts, grasp, (finger,))
            except GraspError:
                return None
            if finger_force(contacts.p1 if finger is sdh2.FINGER0 else contacts.p2) >= grasp.force_desired_n:
                return GraspResult(i, angles, frame, contacts)
        return None

    def _close_step(self, target: np.ndarray, contacts: ContactPair, grasp: GraspSpec, fingers):
        """One closing step of the given fingers whose force is below F^d; then a frame."""
        for finger, contact in ((sdh2.FINGER0, contacts.p1), (sdh2.FINGER2, contacts.p2)):
            if finger in fingers and finger_force(contact) < grasp.force_desired_n:
                size = grasp.delta_theta_deg if contact is not None else grasp.fast_delta_theta_deg
                target = target + closing_step(finger, size, grasp.distal_ratio)
        if np.any(target > np.asarray(self.limits.max_deg)) or np.any(target < np.asarray(self.limits.min_deg)):
            raise GraspError("the fingers closed to their joint limits without reaching the grasp force")
        angles = self.move(target)
        frame = self.read_tactile()
        return target, angles, frame, self.contact_points(frame)

    def power_off(self) -> None:
        """Power the joint controllers off; safe to call at any time, more than once."""
        self._power(False)

    def close(self) -> None:
        """Release the backend's resources (the real hand is powered off first)."""
        self._close()

    def __enter__(self) -> "Hand":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is not None:
                log.info("powering the hand off after %s", exc_type.__name__)
                self.power_off()
        finally:
            self.close()

    # -- what a backend implements ------------------------------------------------------------
    @abstractmethod
    def _read_angles(self) -> np.ndarray: ...

    @abstractmethod
    def _move(self, targets_deg: np.ndarray, velocity_deg_s: np.ndarray) -> None: ...

    @abstractmethod
    def _read_tactile_values(self) -> tuple[list[np.ndarray], float]: ...

    @abstractmethod
    def _power(self, on: bool) -> None: ...

    def _clock_s(self) -> float:
        """Backends whose time is the world's (the real hand) use the monotonic wall clock."""
        return time.monotonic()

    def _set_currents(self, currents_a: np.ndarray) -> None:
        """Backends without current control (the simulator) accept and ignore the limits."""

    def _close(self) -> None:
        pass


def closing_step(finger, size_deg: float, distal_ratio: float) -> np.ndarray:
    """The seven-axis change that closes one finger by ``size_deg`` (its distal joint by
    ``distal_ratio`` times as much, so the fingertip translates towards the object)."""
    step = np.zeros(sdh2.N_AXES)
    step[finger.proximal_axis] = size_deg
    step[finger.distal_axis] = size_deg * distal_ratio
    return step


def _finger_contact(frame: TactileFrame, finger: int) -> Contact | None:
    """The finger's contact: its distal pad if touched, else its proximal pad; force of both."""
    distal, proximal = frame.distal(finger), frame.proximal(finger)
    pad = distal if distal.in_contact else proximal if proximal.in_contact else None
    if pad is None:
        return None
    point = kinematics.grasp_plane(pad.centroid_hand)
    normal = _plane_direction(pad.normal_hand)
    tangent = _plane_direction(pad.tangent_hand)
    return Contact(pad, point, normal, distal.force_n + proximal.force_n, tangent)


def _plane_direction(vector_palm: np.ndarray) -> np.ndarray:
    """A palm-frame direction as a unit vector in the grasp plane."""
    v = (vector_palm @ sdh2.GRASP_AXES)[[0, 2]]
    return v / np.linalg.norm(v)


def with_limits(hand: Hand, **changes) -> HandLimits:
    """A copy of the hand's limits with some fields changed (e.g. from the controller's vlim)."""
    return replace(hand.limits, **changes)
