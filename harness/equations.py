"""The paper's manipulation equations (Section III), as small pure functions on the grasp plane.

Points are (x, z) in metres in finger 0's base frame; angles in radians; the direction of
rotation ``s`` is +1 counter-clockwise (x to the right, z up), -1 clockwise.

Two readings of ours (docs/how-it-works.md documents the first):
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


def within_friction_cone(n1: np.ndarray, n2: np.ndarray, q1: np.ndarray, q2: np.ndarray, mu: float,
                         squeeze_n: float = 1.0, weight_n: float = 0.0) -> bool:
    """The friction check of Algorithm 1: phi < atan(mu) at both contacts, phi the angle between
    each normal and the segment to the other contact (the paper's check, ``weight_n`` = 0) or,
    when larger, that of the contact force loaded with half the weight (``loaded_friction_angles``)."""
    limit = np.arctan(mu)
    phi1, phi2 = worst_friction_angles(n1, n2, q1, q2, squeeze_n, weight_n)
    return phi1 < limit and phi2 < limit


def worst_friction_angles(n1: np.ndarray, n2: np.ndarray, q1: np.ndarray, q2: np.ndarray,
                          squeeze_n: float, weight_n: float) -> tuple[float, float]:
    """Each contact's friction angle without the weight or with half of it, whichever is larger.
    Which share of the weight a contact carries depends on where the centre of mass is, which the
    hand does not know: the upper contact's relief is not counted on. (Counting it let the
    Table II ellipse at seed 4 turn on to the workspace limit, where it slid down onto the
    proximal pads.)"""
    bare = loaded_friction_angles(n1, n2, q1, q2, squeeze_n, 0.0)
    if weight_n == 0.0:
        return bare
    loaded = loaded_friction_angles(n1, n2, q1, q2, squeeze_n, weight_n)
    return max(bare[0], loaded[0]), max(bare[1], loaded[1])


#: Up in the grasp plane (z up: the palm faces up, as in the paper and the simulation).
UP = np.array([0.0, 1.0])


def loaded_friction_angles(n1: np.ndarray, n2: np.ndarray, q1: np.ndarray, q2: np.ndarray,
                           squeeze_n: float, weight_n: float) -> tuple[float, float]:
    """Each contact's friction angle when the two contacts squeeze the object with ``squeeze_n``
    along the segment between them and also carry its weight, half each: the force finger 1
    exerts is squeeze * e12 + weight / 2 * up, finger 2's squeeze * e21 + weight / 2 * up. The
    paper's check is the weightless case. A two-finger grasp whose contacts sit at different
    heights needs more friction at the lower one than the segment shows: at 3 N of squeeze a
    2 N object adds up to 18 deg there (and the upper contact needs as much less)."""
    e12 = (q2 - q1) / np.linalg.norm(q2 - q1)
    lift = 0.5 * weight_n * UP
    return (friction_angle(n1, squeeze_n * e12 + lift), friction_angle(n2, -squeeze_n * e12 + lift))
