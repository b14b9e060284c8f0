"""The ``sim`` backend: the SDH2 in PyBullet, with ray-cast tactile pads.

Randomness is passed in: one ``SeedSequence`` from the trial's seed is split into independent
streams for the sensor (noise, dead cells) and the placement (orientation, height), so the same
seed gives the same trial bit for bit on one machine, and changing the sensor noise does not
move the object.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from harness import sdh2
from harness.errors import HandError
from harness.hand import Hand
from harness.motion import MoveProfile
from harness.recognition.models import ObjectModel
from harness.sim.objects import PlanarPose, SimObject, prism_geometry
from harness.sim.placement import Placement, plan_presented
from harness.sim.tactile_rays import RayTactile
from harness.sim.world import World
from harness.spec import TrialSpec

#: Angles (deg) at start-up: axis 0 at 0, fingers straight, as the real hand powers up.
HOME_DEG = np.zeros(sdh2.N_AXES)
#: After a move's profile has ended, the joints still close their last servo error: the hand
#: reports the move done once every axis turns slower than this (deg/s), within MAX_SETTLE_S.
STILL_DEG_S = 1.0
MAX_SETTLE_S = 1.0
#: How far below its placement the object may be (m): lower than LOWERED_M and touching no
#: finger, or lower than FELL_M at all, it has left the hand (``SimHand.object_dropped``).
LOWERED_M = 0.03
FELL_M = 0.10


class SimHand(Hand):
    backend = "sim"

    def __init__(self, spec: TrialSpec | None = None, seed: int = 0, gui: bool = False, stay_open: bool = False):
        spec = (spec or TrialSpec()).validate()
        super().__init__(spec.sensor)
        self.spec = spec
        self.seed = int(seed)
        sensor_seq, placement_seq = np.random.SeedSequence(self.seed).spawn(2)
        self.placement_rng = np.random.default_rng(placement_seq)
        self.world = World(spec.sim, spec.sensor, gui)
        self.stay_open = bool(gui and stay_open)
        self.tactile = RayTactile(self.world, spec.sensor, np.random.default_rng(sensor_seq))
        self.object: SimObject | None = None
        self.placement: Placement | None = None
        self._hold: int | None = None
        self.substeps = 0
        self.world.reset_joints(HOME_DEG)
        self._speed = self.world.fastest_joint_deg_s()  # the fastest axis after the last substep
        self._max_speed = self._speed
        self._setpoint = HOME_DEG.copy()

    @classmethod
    def open(cls, spec: TrialSpec | None = None, seed: int = 0, gui: bool = False, stay_open: bool = False,
             **options) -> "SimHand":
        if options:
            raise HandError(f"the sim backend takes no option {sorted(options)[0]!r}")
        return cls(spec, seed, gui, stay_open)

    # -- the experimenter's part ----------------------------------------------------------------
    def present_object(self, model: ObjectModel) -> Placement:
        """Hold the object between fingers 0 and 2 (gravity off) where closing from the current
        preshape will cradle it (``harness.sim.placement``), turning it a little when it does not
        fit as first presented."""
        if self.object is not None:
            self.object.remove()
            self.object = self._hold = None
        p = self.spec.placement
        theta = np.radians(p.orientation_deg + self.placement_rng.uniform(-1, 1) * p.orientation_jitter_deg)
        dz = self.placement_rng.uniform(-1, 1) * p.height_jitter_mm / 1000.0
        placement = plan_presented(model.contour.points / 1000.0, float(theta), self.joint_angles(), p, dz)
        geometry = prism_geometry(model.contour, model.height_mm, self.spec.sim.object_mass_kg,
                                  self.spec.sim.contour_points)
        self.world.set_gravity(True)
        self.object = SimObject(self.world, geometry, placement.pose, self.spec.sim.object_mass_kg,
                                self.spec.sim.friction)
        self._hold = self.object.hold(self.spec.placement.hold_force_n)
        self.placement = placement
        return placement

    def let_go(self) -> None:
        """The experimenter lets go; the grasp alone holds the object, then settles."""
        if self._hold is not None:
            self.object.release(self._hold)
            self._hold = None
        self._step(self._substeps_in(self.spec.placement.settle_s))
        self.clock.add_wait(self.spec.placement.settle_s)

    def object_truth(self) -> PlanarPose | None:
        """True pose of the object (the simulator's privilege; recorded to score estimates)."""
        return None if self.object is None else self.object.pose()

    object_pose = object_truth

    def object_dropped(self) -> bool:
        """The object has really left the hand: it tipped out of the grasp plane, fell far, or
        lies well below where it was placed touching no finger. Below alone is no drop: a long
        box rolled between the fingertips slides along them by centimetres and stays held."""
        if self.object is None or self.placement is None:
            return False
        pose = self.object.pose()
        if pose.tilt > np.radians(45) or pose.z < self.placement.pose.z - FELL_M:
            return True
        return pose.z < self.placement.pose.z - LOWERED_M and not self._touches_hand()

    def _touches_hand(self) -> bool:
        return bool(pb.getContactPoints(self.world.hand, self.object.body, physicsClientId=self.world.client))

    @property
    def sim_time_s(self) -> float:
        return self.substeps * self.spec.sim.timestep_s

    # -- Hand primitives ------------------------------------------------------------------------
    def _read_angles(self) -> np.ndarray:
        return self.world.joint_angles()

    def _move(self, targets_deg: np.ndarray, velocity_deg_s: np.ndarray) -> None:
        """Follow the controller's profile (``harness.motion``) substep by substep, so no joint
        turns faster or accelerates harder than the SDH2's would, then wait until the hand would
        report the move done (every axis nearly still)."""
        if not self.world.powered:
            raise HandError("the simulated hand is powered off")
        profile = MoveProfile.plan(self._setpoint, targets_deg, velocity_deg_s)
        dt = self.spec.sim.timestep_s
        moving = np.flatnonzero(profile.axis_s > 0)
        n = math.ceil(profile.duration_s / dt - 1e-9)
        positions, velocities = profile.sampled(dt * np.arange(1, n + 1))
        self.world.follow(positions, velocities, moving, self._substep, velocity_deg_s[moving])
        self.world.command(targets_deg)
        self._setpoint = np.array(targets_deg, dtype=float)
        self._step(self.spec.sim.settle_substeps)
        extra, cap = 0, self._substeps_in(MAX_SETTLE_S)
        while extra < cap and self._speed > STILL_DEG_S:
            self._step(1)
            extra += 1

    @property
    def max_joint_speed_deg_s(self) -> float:
        """The fastest any axis turned in any substep so far (deg/s), measured in the physics."""
        return self._max_speed

    def _read_tactile_values(self) -> tuple[list[np.ndarray], float]:
        """The next frame the DSACON32m would send: the world runs on for one frame period (the
        hand holding still), then the pads are read as they are at that instant."""
        self._step(max(1, self._substeps_in(1.0 / self.sensor.frame_rate_hz)))
        return self.tactile.read(self.object), self.sim_time_s

    def _substeps_in(self, seconds: float) -> int:
        return round(seconds / self.spec.sim.timestep_s)

    def _clock_s(self) -> float:
        return self.sim_time_s

    def _power(self, on: bool) -> None:
        self.world.power(on)
        if on:  # powered on again, the controller starts from where the joints are
            self._setpoint = self.world.joint_angles()
            self.world.command(self._setpoint)

    def _close(self) -> None:
        if self.stay_open:  # --gui --stay-open: the last pose stays on screen until the window closes
            from harness.sim.camera import keep_open

            keep_open(self.world.client)
        self.world.close()

    def _step(self, n: int) -> None:
        for _ in range(n):
            self._substep()

    def _substep(self) -> None:
        """One physics substep, the pads' stiffness shared among the contact's points, and the
        joints' speed measured."""
        world = self.world
        world.step(1)
        if self.object is not None:
            world.balance_contacts(self.object.body)
        self._speed = world.fastest_joint_deg_s()
        if self._speed > self._max_speed:
            self._max_speed = self._speed
        self.substeps += 1
