"""The paper's manipulation equations (Section III), as small pure functions on the grasp plane.

Points are (x, z) in metres in finger 0's base frame; angles in radians; the direction of
rotation ``s`` is +1 counter-clockwise (x to the right, z up), -1 clockwise.

Two readings of ours, both documented in the README:
* Force regulation: as printed, the paper adds +rho to d when F <= F_min, which would open a
  grasp that is already too weak. We apply the signs that regulate: a weak grasp closes
  (d - rho), a strong one opens (d + rho).
* Eq. (4) gives the change of P1's z for a rotation of the contact segment by delta-alpha^d when
  the segment is horizontal; ``next_contacts`` takes Delta z from eq. (4), P1's new x from the
  circle of eq. (5) on the side P1 is on, and P2 opposite P1 through G, so the segment stays a
  diameter of the circle of diameter d_{i+1} about G.
"""

from __future__ import annotations

import numpy as np


def distance(p1: np.ndarray, p2: np.ndarray) -> float:
    """Eq. (1): d between the contact points."""
    return float(np.hypot(p1[0] - p2[0], p1[1] - p2[1]))


def centre(p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """Eqs. (2)-(3): G, the centre of the circle through both contacts."""
    return np.array([(p2[0] - p1[0]) / 2 + p1[0], (p2[1] - p1[1]) / 2 + p1[1]])


def delta_z(delta_alpha_d: float, d: float) -> float:
    """Eq. (4): the change of P1's z for a desired change of inclination delta-alpha^d."""
    return float(np.sin(delta_alpha_d) * d / 2)


def paper_delta_alpha(l1: float, l2: float, d: float, direction: int) -> float:
    """Eq. (8): delta-alpha_i = (L1 + L2) / d_i, signed by the direction of rotation."""
    return float(direction * (abs(l1) + abs(l2)) / d)


def delta_d(force: float, force_min: float, force_max: float, rho: float) -> float:
    """Force regulation of d_{i+1} = d_i + delta-d (signs that regulate; see the module note)."""
    if force <= force_min:
        return -rho
    if force >= force_max:
        return rho
    return 0.0


def next_contacts(p1: np.ndarray, p2: np.ndarray, d_next: float, delta_alpha_d: float,
                  direction: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Eqs. (4)-(5): the next contact points on the circle of diameter ``d_next`` about G.

    A counter-clockwise turn moves P1 (finger 0's contact, the left one) down and P2 up.
    Returns ``None`` when P1's new z falls outside the circle (no point to move to).
    """
    g = centre(p1, p2)
    radius = d_next / 2
    z1 = p1[1] - direction * delta_z(delta_alpha_d, distance(p1, p2))
    dz = z1 - g[1]
    if abs(dz) > radius:
        return None
    side = -1.0 if p1[0] <= g[0] else 1.0
    x1 = g[0] + side * np.sqrt(radius * radius - dz * dz)
    q1 = np.array([x1, z1])
    return q1, 2 * g - q1


def friction_angle(normal: np.ndarray, towards: np.ndarray) -> float:
    """Angle between a pad's outward contact normal and the segment to the other contact."""
    n = normal / np.linalg.norm(normal)
    t = towards / np.linalg.norm(towards)
    return float(np.arccos(np.clip(n @ t, -1.0, 1.0)))


def within_friction_cone(n1: np.ndarray, n2: np.ndarray, q1: np.ndarray, q2: np.ndarray, mu: float) -> bool:
    """The friction check of Algorithm 1: phi < atan(mu) at both contacts."""
    limit = np.arctan(mu)
    return friction_angle(n1, q2 - q1) < limit and friction_angle(n2, q1 - q2) < limit
