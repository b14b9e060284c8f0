"""A PyBullet world holding the SDH2 (and later an object): client, settings, joint map.

One ``World`` owns one physics client (DIRECT, or GUI where a display exists), so several can
live in one process (the nightly's workers each have their own). The hand is fixed at the
origin, palm up; gravity points along the palm's -z.

A second DIRECT client, the *ray world*, holds only the object's exact mesh, put at the object's
pose before each tactile frame. Rays are cast there: in the physics world PyBullet pays for
every hand collider along a ray even when the filter mask excludes it (9 us a ray against 0.6
us). Self-collision inside the hand is off, as the fingers never reach each other in the
two-finger pose; the hand is collision group 1, the object group 2.

Bullet's soft contact is a spring per manifold point, and a link's manifold holds anywhere from
one to a dozen points against one object (three collision columns, up to four points each, more
while a contact rolls along the flat part of the pad). With one stiffness per point the pad would
be as many times stiffer as it has points. So after every substep ``balance_contacts`` gives each
hand link touching the object the pad's stiffness (and damping) divided by its current number of
penetrating points: the pad is one spring of ``SensorSpec.stiffness_n_per_m`` whatever the
solver keeps (``harness.sim.sensing`` measures it).
"""

from __future__ import annotations

import math
import os
import time

import numpy as np
import pybullet as pb

from harness import sdh2
from harness.errors import BackendError
from harness.sim.camera import frame_gui
from harness.sim.urdf_model import SIM_URDF_PATH
from harness.spec import SensorSpec, SimSpec

HAND_GROUP, OBJECT_GROUP = 1, 2


class World:
    """The physics client and the hand in it."""

    def __init__(self, sim: SimSpec, sensor: SensorSpec, gui: bool = False):
        self.sim = sim
        self.sensor = sensor
        self.client = _connect(gui)
        if gui:
            frame_gui(self.client)  # aim at the grasp, hide the empty panels (harness.sim.camera)
        self.ray_client = pb.connect(pb.DIRECT)
        pb.resetSimulation(physicsClientId=self.client)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=sim.timestep_s, numSolverIterations=sim.solver_iterations,
            deterministicOverlappingPairs=1, contactBreakingThreshold=sim.contact_breaking_threshold,
            physicsClientId=self.client,
        )
        pb.setGravity(0, 0, 0, physicsClientId=self.client)
        flags = pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_IMPLICIT_CYLINDER
        self.hand = pb.loadURDF(str(SIM_URDF_PATH), useFixedBase=True, flags=flags, physicsClientId=self.client)
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {}
        for j in range(pb.getNumJoints(self.hand, physicsClientId=self.client)):
            info = pb.getJointInfo(self.hand, j, physicsClientId=self.client)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.axis_joints = [self.joint_index[name] for name in sdh2.URDF_JOINTS]
        self.mimic_joint = self.joint_index[sdh2.MIMIC_JOINT]
        self.torques = np.array([sdh2.TORQUE_KNUCKLE, sdh2.TORQUE_PROXIMAL, sdh2.TORQUE_DISTAL,
                                 sdh2.TORQUE_PROXIMAL, sdh2.TORQUE_DISTAL, sdh2.TORQUE_PROXIMAL, sdh2.TORQUE_DISTAL])
        self._points: dict[int, int] = {}  # hand link -> penetrating points its stiffness is shared by
        #: Wall time spent in PyBullet's physics steps so far (s): ``harness bench`` splits a
        #: trial's time into the engine's and ours with it.
        self.physics_s = 0.0
        self._configure_hand()
        self.powered = True

    # -- set-up -------------------------------------------------------------------------------
    def _configure_hand(self) -> None:
        c = self.client
        for link in range(-1, pb.getNumJoints(self.hand, physicsClientId=c)):
            pb.changeDynamics(self.hand, link, lateralFriction=self.sim.friction, physicsClientId=c)
            self._share_stiffness(link, self.sim.points_per_contact)
            pb.setCollisionFilterGroupMask(self.hand, link, HAND_GROUP, 0xFF, physicsClientId=c)
        # PyBullet ignores <mimic>: a gear constraint keeps finger_21 equal to the knuckle angle.
        gear = pb.createConstraint(self.hand, self.joint_index["sdh_knuckle_joint"], self.hand, self.mimic_joint,
                                   pb.JOINT_GEAR, [0, 0, 1], [0, 0, 0], [0, 0, 0], physicsClientId=c)
        pb.changeConstraint(gear, gearRatio=-1, maxForce=50, erp=0.2, physicsClientId=c)
        pb.setJointMotorControl2(self.hand, self.mimic_joint, pb.VELOCITY_CONTROL, force=0, physicsClientId=c)

    def reset_joints(self, q_deg: np.ndarray) -> None:
        """Put the joints at ``q_deg`` at rest, outside the simulation (set-up only)."""
        for joint, angle in zip(self.axis_joints, np.radians(q_deg)):
            pb.resetJointState(self.hand, joint, float(angle), 0.0, physicsClientId=self.client)
        pb.resetJointState(self.hand, self.mimic_joint, float(np.radians(q_deg[0])), 0.0, physicsClientId=self.client)
        self.command(q_deg)

    # -- running ------------------------------------------------------------------------------
    def command(self, q_deg: np.ndarray, qd_deg_s: np.ndarray | None = None, axes=None) -> None:
        """Position (and velocity) setpoints for the seven axes, or for ``axes`` only (the others
        keep theirs); the servos run during ``step``. The velocity is the profile's, fed forward
        so the joint follows the setpoint without lag."""
        axes = np.arange(sdh2.N_AXES) if axes is None else axes
        velocities = np.zeros(sdh2.N_AXES) if qd_deg_s is None else qd_deg_s
        self.follow(np.asarray(q_deg)[None], np.asarray(velocities)[None], axes, lambda: None)

    def follow(self, q_deg: np.ndarray, qd_deg_s: np.ndarray, axes, step, limit_deg_s=None) -> None:
        """Setpoints (n, 7) for ``axes``, one row per substep, with ``step()`` after each: a
        move's profile, as ``command`` row by row but converted once for the whole move (this
        runs at every substep, and the conversions were a tenth of a trial's Python time).

        ``limit_deg_s`` (one per axis of ``axes``) caps the speed each servo drives its joint
        at, as the SDH2's controller never turns an axis faster than commanded. Without the cap
        Bullet's position motor, catching up the lag it built while the profile accelerated,
        overshot the profile's speed by up to 5 % (42.2 deg/s for 40 at 1/180 s substeps)."""
        axes = np.asarray(axes, dtype=int)
        joints = [self.axis_joints[i] for i in axes]
        forces, gains = self.torques[axes].tolist(), [self.sim.position_gain] * len(axes)
        caps = None if limit_deg_s is None else np.radians(np.asarray(limit_deg_s, dtype=float)).tolist()
        for q, qd in zip(np.radians(np.asarray(q_deg)[:, axes]).tolist(), np.radians(np.asarray(qd_deg_s)[:, axes]).tolist()):
            if self.powered:
                pb.setJointMotorControlArray(self.hand, joints, pb.POSITION_CONTROL, targetPositions=q,
                                             targetVelocities=qd, forces=forces, positionGains=gains,
                                             physicsClientId=self.client)
                if caps is not None:
                    self._cap_speed(joints, q, qd, forces, gains, caps)
                    caps = None
            step()

    def _cap_speed(self, joints: list[int], q: list[float], qd: list[float], forces: list[float],
                   gains: list[float], limits_rad_s: list[float]) -> None:
        """The move's first setpoints again, one joint at a time with the speed cap: Bullet keeps
        a motor's velocity clamp (its "rhs clamp") until it is set again, and only the single-joint
        call sets it, so once per move is enough; the array calls of the later substeps leave it
        (``tests/test_motion.py`` checks the speed)."""
        for joint, target, speed, force, gain, limit in zip(joints, q, qd, forces, gains, limits_rad_s):
            pb.setJointMotorControl2(self.hand, joint, pb.POSITION_CONTROL, targetPosition=target,
                                     targetVelocity=speed, force=force, positionGain=gain,
                                     maxVelocity=max(limit, 1e-6), physicsClientId=self.client)

    def power(self, on: bool) -> None:
        """Powered off, the servos exert nothing: the fingers go limp as on the real hand."""
        self.powered = on
        if not on:
            pb.setJointMotorControlArray(self.hand, self.axis_joints, pb.VELOCITY_CONTROL,
                                         forces=[0.0] * sdh2.N_AXES, physicsClientId=self.client)

    def _share_stiffness(self, link: int, points: int) -> None:
        """The pad's spring shared by ``points`` contact points of ``link``."""
        pb.changeDynamics(self.hand, link, contactStiffness=self.sensor.stiffness_n_per_m / points,
                          contactDamping=self.sim.contact_damping / points, physicsClientId=self.client)
        self._points[link] = points

    def step(self, n: int = 1) -> None:
        start = time.perf_counter()
        for _ in range(n):
            pb.stepSimulation(physicsClientId=self.client)
        self.physics_s += time.perf_counter() - start

    def balance_contacts(self, body: int) -> None:
        """Share each hand link's stiffness among its penetrating points against ``body`` now.
        Bullet stores a point's stiffness when it makes or renews the point, so the new share
        acts from the next substep on; a link that lost its contact keeps its last share."""
        counts: dict[int, int] = {}
        for point in pb.getContactPoints(self.hand, body, physicsClientId=self.client):
            if point[8] < 0.0:
                counts[point[3]] = counts.get(point[3], 0) + 1
        for link, points in counts.items():
            if self._points.get(link) != points:
                self._share_stiffness(link, points)

    def set_gravity(self, on: bool) -> None:
        pb.setGravity(0, 0, -self.sim.gravity if on else 0.0, physicsClientId=self.client)

    def joint_angles(self) -> np.ndarray:
        states = pb.getJointStates(self.hand, self.axis_joints, physicsClientId=self.client)
        return np.degrees([s[0] for s in states])

    def fastest_joint_deg_s(self) -> float:
        """The angular speed of the fastest of the seven axes (deg/s), as the joints turn now.
        Read after every substep, so plain Python: numpy's overhead on seven numbers was a few percent
        of a trial."""
        states = pb.getJointStates(self.hand, self.axis_joints, physicsClientId=self.client)
        return math.degrees(max(abs(s[1]) for s in states))

    def link_poses(self, links: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """World rotation matrices (n, 3, 3) and origins (n, 3) of hand links (URDF frames)."""
        states = pb.getLinkStates(self.hand, links, computeForwardKinematics=1, physicsClientId=self.client)
        rotations = np.array([pb.getMatrixFromQuaternion(s[5]) for s in states]).reshape(-1, 3, 3)
        return rotations, np.array([s[4] for s in states])

    def close(self) -> None:
        for client in (self.client, self.ray_client):
            if client is not None:
                try:
                    pb.disconnect(physicsClientId=client)
                except pb.error:
                    pass
        self.client = self.ray_client = None


def _connect(gui: bool) -> int:
    if gui:
        if not os.environ.get("DISPLAY") and os.name != "nt":
            raise BackendError("--gui needs a display (DISPLAY is not set); run without --gui")
        return pb.connect(pb.GUI)
    return pb.connect(pb.DIRECT)
