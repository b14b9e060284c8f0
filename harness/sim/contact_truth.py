"""Where the object really touches each finger, as the physics engine has it (the sim's truth).

Only for scoring and calibrating the tactile estimate (``harness.sim.sensing``): nothing that
estimates the object's pose or contour may read this. A finger's true contact is the
force-weighted mean of the engine's contact points between the object and a pad's link,
taken on the object's surface (``positionOnB``: the object is body B here), in the palm frame.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from harness import sdh2


def true_contacts(hand) -> dict[tuple[int, str], tuple[np.ndarray, float]]:
    """(finger index 0 or 2, pad part) -> (palm-frame point (m), normal force (N)) of the
    engine's contacts on that pad's link."""
    if hand.object is None:
        return {}
    world = hand.world
    points = [c for c in pb.getContactPoints(world.hand, hand.object.body, physicsClientId=world.client) if c[9] > 0.0]
    out = {}
    for finger in (sdh2.FINGER0, sdh2.FINGER2):
        for part, name in (("distal", finger.urdf_distal_link), ("proximal", finger.urdf_proximal_link)):
            mine = [c for c in points if c[3] == world.link_index[name]]
            if not mine:
                continue
            force = np.array([c[9] for c in mine])
            on_object = np.array([c[6] for c in mine])
            out[finger.index, part] = ((force[:, None] * on_object).sum(axis=0) / force.sum(), float(force.sum()))
    return out
