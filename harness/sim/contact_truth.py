"""Where the object really touches each finger, as the physics engine has it (the sim's truth).

Only for scoring and calibrating the tactile estimate (``harness.sim.sensing``): nothing that
estimates the object's pose or contour may read this. A finger's true contact is the
force-weighted mean of the engine's contact points between the object and a pad's link,
taken on the object's surface (``positionOnB``: the object is body B here), in the palm frame.

``fresh_contacts`` asks the engine again instead (``getClosestPoints``: a new narrow-phase query
that remembers nothing), its penetrating points weighted by depth: a diagnostic of how much of
the pads' error on the flat part is the solver manifold's memory of where the contact was.

``exact_contacts`` is the geometry the engine approximates: the point of the exact contour (not
the collision hull of ``SimSpec.contour_points``) that presses deepest into each pad's surface,
at the object's pose. Against it the engine's own contact shows the hull's facets, and the
pads' estimate shows what is left of its error without them (``harness.sim.sensing``).
``exact_contour_in_plane`` is that contour in the grasp plane, to measure how far off the
object's surface an estimate lies wherever along it it is.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from harness import kinematics, sdh2
from harness.pads import PADS


def true_contacts(hand) -> dict[tuple[int, str], tuple[np.ndarray, float]]:
    """(finger index 0 or 2, pad part) -> (palm-frame point (m), normal force (N)) of the
    engine's contacts on that pad's link."""
    if hand.object is None:
        return {}
    world = hand.world
    points = [c for c in pb.getContactPoints(world.hand, hand.object.body, physicsClientId=world.client) if c[9] > 0.0]
    return _weighted_per_pad(world, lambda link: [(c[6], c[9]) for c in points if c[3] == link])


def fresh_contacts(hand) -> dict[tuple[int, str], tuple[np.ndarray, float]]:
    """As ``true_contacts``, from a fresh contact query of each pad's link (weights: depth (m))."""
    if hand.object is None:
        return {}
    world = hand.world

    def query(link: int) -> list:
        return [(c[6], -c[8]) for c in pb.getClosestPoints(world.hand, hand.object.body, 0.0, linkIndexA=link,
                                                           physicsClientId=world.client) if c[8] < 0.0]

    return _weighted_per_pad(world, query)


def exact_contacts(hand) -> dict[tuple[int, str], tuple[np.ndarray, float]]:
    """(finger index 0 or 2, pad part) -> (palm-frame point (m), depth (m)) of the exact contour's
    deepest point below each pad's undeformed surface, over the pad's cells, for pads it presses
    into."""
    if hand.object is None:
        return {}
    points = _exact_contour_palm(hand)
    poses = kinematics.pad_link_poses(hand.joint_angles())
    out = {}
    for layout in PADS:
        if layout.finger not in (sdh2.FINGER0.index, sdh2.FINGER2.index):
            continue
        pose = poses[layout.matrix_index]
        local = (points - pose[:3, 3]) @ pose[:3, :3]
        depth = layout.depth_below(local[:, [0, 2]])
        lo, hi = layout.u_range
        u = layout.u_of(local[:, [0, 2]])
        depth[(u < lo) | (u > hi)] = -np.inf  # beyond the pad's cells (another link, or nothing)
        deepest = int(np.argmax(depth))
        if depth[deepest] > 0.0:
            out[layout.finger, layout.part] = (pose[:3, :3] @ local[deepest] + pose[:3, 3], float(depth[deepest]))
    return out


def exact_contour_in_plane(hand) -> np.ndarray | None:
    """The exact contour at the object's pose, as grasp-plane (x, z) points (m); None without an
    object. On a flat the contact's place along it is not defined (the flat presses evenly), so
    a reconstruction needs the estimate on the contour, not at one point of it."""
    return None if hand.object is None else kinematics.grasp_plane(_exact_contour_palm(hand))


def _exact_contour_palm(hand) -> np.ndarray:
    position, rotation = hand.object.world_pose()
    contour = hand.object.geometry.contour_m
    return np.c_[contour, np.zeros(len(contour))] @ rotation.T + position


def _weighted_per_pad(world, points_of) -> dict[tuple[int, str], tuple[np.ndarray, float]]:
    """The weighted mean point and the total weight of ``points_of(link)``, (point, weight)
    pairs, for each pad link of fingers 0 and 2 that has any."""
    out = {}
    for finger in (sdh2.FINGER0, sdh2.FINGER2):
        for part, name in (("distal", finger.urdf_distal_link), ("proximal", finger.urdf_proximal_link)):
            mine = points_of(world.link_index[name])
            if not mine:
                continue
            weight = np.array([w for _, w in mine])
            on_object = np.array([p for p, _ in mine])
            out[finger.index, part] = ((weight[:, None] * on_object).sum(axis=0) / weight.sum(), float(weight.sum()))
    return out
