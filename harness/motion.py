"""How an SDH2 axis moves from one angle to another: the position controller's velocity profile.

The SDH2's controller (``con=0``, pose mode, ramp profile) accelerates each axis at its limit
(``alim``) up to the commanded velocity, cruises, and brakes at the same rate: a trapezoid, or a
triangle when the move is too short to reach the velocity. Each axis runs its own profile; the
move lasts as long as its slowest axis, which is what ``M=<seconds>`` reports.

One module holds this so the simulator's joints (``harness.sim.hand``), the time model of the
real hand (``harness.hand.HandClock``) and the emulator all agree on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness import sdh2


@dataclass(frozen=True)
class MoveProfile:
    """Per-axis trapezoidal profiles from ``start`` to ``target`` (deg, deg/s, deg/s^2)."""

    start: np.ndarray
    target: np.ndarray
    velocity: np.ndarray  # the cruise speed each axis reaches (<= the commanded one)
    acceleration: np.ndarray
    ramp_s: np.ndarray  # time to accelerate to ``velocity`` (and to brake from it)
    axis_s: np.ndarray  # each axis' move time

    @staticmethod
    def plan(start: np.ndarray, target: np.ndarray, velocity: np.ndarray,
             acceleration: np.ndarray = sdh2.ALIM_DEG_S2) -> "MoveProfile":
        start = np.asarray(start, dtype=float)
        target = np.asarray(target, dtype=float)
        v = np.broadcast_to(np.asarray(velocity, dtype=float), start.shape)
        a = np.broadcast_to(np.asarray(acceleration, dtype=float), start.shape)
        distance = np.abs(target - start)
        cruise = distance >= v * v / a
        peak = np.where(cruise, v, np.sqrt(distance * a))
        ramp = peak / a
        axis_s = np.where(cruise, distance / np.where(v > 0, v, 1.0) + v / a, 2.0 * ramp)
        return MoveProfile(start, target, peak, a, ramp, axis_s)

    @property
    def duration_s(self) -> float:
        return float(self.axis_s.max()) if self.axis_s.size else 0.0

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Setpoint angles and velocities (deg, deg/s) at time ``t`` after the move's start."""
        position, velocity = self.sampled(np.array([float(t)]))
        return position[0], velocity[0]

    def sampled(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Setpoints at many times at once, (n, axes) each: the simulator's substeps of a move."""
        sign = np.sign(self.target - self.start)
        t = np.minimum(np.maximum(np.asarray(times, dtype=float)[:, None], 0.0), self.axis_s)
        v, a, ramp, total = self.velocity, self.acceleration, self.ramp_s, self.axis_s
        braking = np.maximum(t - (total - ramp), 0.0)
        accelerating = np.minimum(t, ramp)
        cruising = np.maximum(np.minimum(t, total - ramp) - ramp, 0.0)
        travelled = 0.5 * a * accelerating ** 2 + v * cruising + (v * braking - 0.5 * a * braking ** 2)
        speed = np.where(t < ramp, a * t, np.where(t > total - ramp, np.maximum(a * (total - t), 0.0), v))
        done = t >= total
        position = np.where(done, self.target, self.start + sign * travelled)
        return position, np.where(done, 0.0, sign * speed)


def move_time_s(start: np.ndarray, target: np.ndarray, velocity: np.ndarray,
                acceleration: np.ndarray = sdh2.ALIM_DEG_S2) -> float:
    """Time of a move on the SDH2 (the slowest axis' trapezoid or triangle)."""
    return MoveProfile.plan(start, target, velocity, acceleration).duration_s
