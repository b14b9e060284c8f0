"""Planar kinematics of the SDH2's two facing fingers (axis 0 at 90 deg).

With axis 0 at 90 deg, fingers 0 and 2 bend in one plane. The *grasp frame* has its origin at
finger 0's proximal joint, x towards finger 2 and z up (the palm's +z): this is the paper's
"reference system located at the base of the finger f1". A point on a link is given in that
link's frame (x: pad normal, z: along the link; see ``harness.pads``) and mapped here.

Angles in radians unless a name says ``deg``. A finger's link angle ``phi`` is measured from the
grasp z axis, positive in the finger's closing direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness import sdh2
from harness.sdh2 import Finger


def link_axes(phi: np.ndarray | float, side: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors (along the link, pad normal) of a link at angle ``phi``, as (..., 2) arrays."""
    phi = np.asarray(phi, dtype=float)
    along = np.stack([side * np.sin(phi), np.cos(phi)], -1)
    normal = np.stack([side * np.cos(phi), -np.sin(phi)], -1)
    return along, normal


@dataclass(frozen=True)
class LinkPose:
    """Where a finger link is in the grasp frame: its joint position and angle."""

    origin: np.ndarray  # (2,) x, z
    phi: float
    side: float

    def to_grasp(self, local_xz: np.ndarray) -> np.ndarray:
        """Map (..., 2) link-frame points (x, z) into the grasp frame."""
        along, normal = link_axes(self.phi, self.side)
        local_xz = np.asarray(local_xz, dtype=float)
        return self.origin + local_xz[..., :1] * normal + local_xz[..., 1:2] * along

    def rotate(self, local_dir: np.ndarray) -> np.ndarray:
        """Map (..., 2) link-frame directions into the grasp frame."""
        along, normal = link_axes(self.phi, self.side)
        local_dir = np.asarray(local_dir, dtype=float)
        return local_dir[..., :1] * normal + local_dir[..., 1:2] * along

    def to_local(self, grasp_xz: np.ndarray) -> np.ndarray:
        """Inverse of ``to_grasp``."""
        along, normal = link_axes(self.phi, self.side)
        rel = np.asarray(grasp_xz, dtype=float) - self.origin
        return np.stack([rel @ normal, rel @ along], -1)


def finger_links(finger: Finger, theta1: float, theta2: float) -> tuple[LinkPose, LinkPose]:
    """Poses of a finger's proximal and distal links for joint angles (rad)."""
    base = np.array([finger.base_x, 0.0])
    proximal = LinkPose(base, theta1, finger.side)
    along, _ = link_axes(theta1, finger.side)
    distal = LinkPose(base + sdh2.L1 * along, theta1 + theta2, finger.side)
    return proximal, distal


def finger_links_deg(finger: Finger, q_deg: np.ndarray) -> tuple[LinkPose, LinkPose]:
    """Link poses from a 7-vector of SDH axis angles in degrees."""
    q = np.radians(np.asarray(q_deg, dtype=float))
    return finger_links(finger, q[finger.proximal_axis], q[finger.distal_axis])


def fingertip(finger: Finger, theta1: float, theta2: float) -> np.ndarray:
    """Grasp-frame position of the fingertip frame (the tip's extreme point on the centre line)."""
    _, distal = finger_links(finger, theta1, theta2)
    return distal.to_grasp(np.array([0.0, sdh2.L2]))


def solve_point_ik(
    finger: Finger,
    local_point: np.ndarray,
    target: np.ndarray,
    current: tuple[float, float],
) -> tuple[float, float] | None:
    """Joint angles that put a distal-link point at a grasp-frame target.

    ``local_point`` is (x, z) in the distal link frame. Of the two elbow solutions the one nearer
    ``current`` (theta1, theta2) is returned; ``None`` when the target is out of reach. Joint limits
    are not applied here (see ``within_limits``): the caller decides what out-of-limits means.
    """
    px, pz = float(local_point[0]), float(local_point[1])
    reach = np.hypot(px, pz)
    offset = np.arctan2(px, pz)  # angle of the point from the distal link axis, closing positive
    rel = np.asarray(target, dtype=float) - np.array([finger.base_x, 0.0])
    rx, rz = finger.side * rel[0], rel[1]
    dist2 = rx * rx + rz * rz
    cos_elbow = (dist2 - sdh2.L1**2 - reach**2) / (2 * sdh2.L1 * reach)
    if abs(cos_elbow) > 1.0:
        return None
    best = None
    for sign in (1.0, -1.0):
        elbow = sign * np.arccos(cos_elbow)  # angle between proximal axis and the point's ray
        phi1 = np.arctan2(rx, rz) - np.arctan2(reach * np.sin(elbow), sdh2.L1 + reach * np.cos(elbow))
        theta2 = elbow - offset
        candidate = (float(_wrap(phi1)), float(_wrap(theta2)))
        cost = abs(candidate[0] - current[0]) + abs(candidate[1] - current[1])
        if best is None or cost < best[0]:
            best = (cost, candidate)
    return best[1]


def within_limits(finger: Finger, theta1: float, theta2: float, margin_deg: float = 0.0) -> bool:
    """True when both joints are inside the SDH limits shrunk by ``margin_deg``."""
    lo, hi = sdh2.MIN_DEG + margin_deg, sdh2.MAX_DEG - margin_deg
    t1, t2 = np.degrees(theta1), np.degrees(theta2)
    a1, a2 = finger.proximal_axis, finger.distal_axis
    return bool(lo[a1] <= t1 <= hi[a1] and lo[a2] <= t2 <= hi[a2])


def _wrap(angle: float) -> float:
    return (angle + np.pi) % (2 * np.pi) - np.pi


# --- Full 3-D forward kinematics (palm frame), the chain of ``urdf/sdh2.urdf`` -----------------

def _rz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.eye(4)
    out[:2, :2] = [[c, -s], [s, c]]
    return out


def _ry(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.eye(4)
    out[0, 0], out[0, 2], out[2, 0], out[2, 2] = c, s, -s, c
    return out


def _trans(x: float, y: float, z: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def _finger_chain(base: np.ndarray, theta1: float, theta2: float) -> tuple[np.ndarray, np.ndarray]:
    proximal = base @ _trans(0, 0, sdh2.KNUCKLE_TO_PROXIMAL) @ _ry(theta1)
    distal = proximal @ _trans(0, 0, sdh2.L1) @ _ry(theta2)
    return proximal, distal


def pad_link_poses(q_deg: np.ndarray) -> np.ndarray:
    """(6, 4, 4) palm-frame transforms of the six pad links, in matrix order, for SDH angles (deg).

    Matrix order is finger 0 (proximal, distal), thumb, finger 2; see ``harness.pads``.
    """
    q = np.radians(np.asarray(q_deg, dtype=float))
    finger0_base = _trans(*sdh2.FINGER21_XYZ) @ _rz(np.pi) @ _rz(-q[0])
    finger2_base = _trans(*sdh2.KNUCKLE_XYZ) @ _rz(np.pi) @ _rz(q[0])
    thumb_base = _trans(*sdh2.THUMB1_XYZ)
    poses = [
        *_finger_chain(finger0_base, q[1], q[2]),
        *_finger_chain(thumb_base, q[3], q[4]),
        *_finger_chain(finger2_base, q[5], q[6]),
    ]
    return np.stack(poses)


def fingertip_positions(q_deg: np.ndarray) -> np.ndarray:
    """(3, 3) palm-frame positions of the fingertip frames of fingers 0, 1 (thumb) and 2."""
    poses = pad_link_poses(q_deg)
    tip = np.array([0.0, 0.0, sdh2.L2, 1.0])
    return np.stack([(poses[i] @ tip)[:3] for i in (1, 3, 5)])


def grasp_plane(points_palm: np.ndarray) -> np.ndarray:
    """(..., 2) grasp-frame (x, z) of palm-frame points (the plane of fingers 0 and 2)."""
    g = sdh2.grasp_from_palm(points_palm)
    return g[..., [0, 2]]
