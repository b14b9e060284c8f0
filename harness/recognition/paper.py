"""Eqs. (9)-(16) of the paper: each step's boundary points from the previous ones, L1, L2, d, alpha.

Each step's contacts lie on circles of radius L1, L2 about the previous points (9)-(10), d apart
(11), along the contact segment's slope in the object frame (12). We found two things in the
printed solution and keep what satisfies (9)-(12):

* With eq. (10)'s centre at step i's own (d_i cos a_i, d_i sin a_i), the printed a, b, c
  degenerate (a = 0). They solve the system when the centre is the *previous* P2, written
  relative to the previous P1, while gamma and beta take step i's d and slope. We evaluate them
  in coordinates centred on the previous P1.
* Eq. (16) takes the upper half of circle (10) whatever the sign; the solution of the system is
  z2 = (psi - B x2) / A on the line (10) - (9) (A, B the printed bracketed terms). Of the two
  roots of (15) we take the one nearest where the contact was heading (continuity): the previous
  point moved along the pad's tangent by the signed L.

Why the system so often has no solution: P2 = P1 + v (v the segment of step i), so P2 lies on
circle (9) moved by v and on circle (10); their centres are w = |c2 - c1 - v| apart, and w is
the length of the change of the segment, |delta-P2 - delta-P1|. Contacts on opposite sides of
the object move in opposite directions, so w is almost exactly L1 + L2 (median w / (L1 + L2) =
0.9997 over Table II): the circles are tangent to within the tactile noise, and half the time
the noise puts them just apart (the discriminant of (15) negative). ``paper_step`` then takes
the tangent point when the gap is within ``TANGENT_TOLERANCE`` (the solution the noise-free
system would have) and falls back to dead reckoning along finger 2's pad only beyond it; every
step says which of the three it was, so the fallback rate is measured, not guessed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SOLVED, TANGENT, FALLBACK = "solved", "tangent", "fallback"
#: Circles further apart than L1 + L2 by at most this fraction of L1 + L2 are taken as tangent.
TANGENT_TOLERANCE = 0.05


@dataclass(frozen=True)
class StepSolution:
    """One step's boundary points and how they were found (``SOLVED``, ``TANGENT``, ``FALLBACK``)."""

    p1: np.ndarray
    p2: np.ndarray
    case: str


def paper_points(s1: np.ndarray, s2: np.ndarray, n2: np.ndarray, l1: np.ndarray, l2: np.ndarray,
                 alpha: np.ndarray, tolerance: float = TANGENT_TOLERANCE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eqs. (9)-(16) over a trial: f1, f2 boundary points (n, 2) and each step's case (n,).

    ``alpha`` is the rotation the equations are fed (the rolling estimator's or eq. 8's); step 0
    is the frame's definition (P1_0 at the origin) and counts as solved."""
    n = len(alpha)
    seg = s2 - s1
    d = np.hypot(seg[:, 0], seg[:, 1])
    slope_angle = np.arctan2(seg[:, 1], seg[:, 0]) - alpha
    p1 = np.zeros((n, 2))
    p2 = np.zeros((n, 2))
    cases = np.full(n, SOLVED, dtype=object)
    p2[0] = d[0] * np.array([np.cos(slope_angle[0]), np.sin(slope_angle[0])])
    # finger 2's pad tangent (direction of growing u) in the object frame: its normal turned by
    # -90 deg (finger 2's link frame is mirrored in the grasp plane; finger 0's would be +90)
    t2 = object_frame(turn(n2, -1), alpha)
    for i in range(1, n):
        heading2 = p2[i - 1] + t2[i] * l2[i]
        out = paper_step(p1[i - 1], p2[i - 1], abs(l1[i]), abs(l2[i]), d[i], slope_angle[i], heading2, tolerance)
        p1[i], p2[i], cases[i] = out.p1, out.p2, out.case
    return p1, p2, cases


def paper_step(c1: np.ndarray, c2: np.ndarray, l1: float, l2: float, d: float, slope: float,
               heading2: np.ndarray, tolerance: float = TANGENT_TOLERANCE) -> StepSolution:
    """Eqs. (13)-(15) for one step, centred on the previous P1 (see the module note).

    ``c1``, ``c2``: the previous points; ``l1``, ``l2``: radii L1, L2; ``d``, ``slope``: this
    step's distance and segment angle; ``heading2``: where P2 was heading, to pick the root.
    No intersection: the tangent point when the circles miss by at most ``tolerance`` of
    L1 + L2, else the fallback (P2 moved by L2 towards ``heading2``, the segment kept).
    """
    m = np.tan(slope)
    gamma = np.sign(np.cos(slope)) * np.sqrt(d * d / (1 + m * m))
    beta = m * gamma
    cx, cz = c2 - c1  # the previous P2 relative to the previous P1: d' cos a', d' sin a'
    a_term = -2 * cz + 2 * beta  # the printed (-2 d sin a + 2 beta)
    b_term = -2 * cx + 2 * gamma  # the printed (-2 d cos a + 2 gamma)
    psi = l2 * l2 - l1 * l1 - cx * cx - cz * cz + gamma * gamma + beta * beta
    a = a_term ** 2 + b_term ** 2
    b = -2 * cx * a_term ** 2 - 2 * psi * b_term + 2 * cz * a_term * b_term
    c = cx * cx * a_term ** 2 + psi * psi - 2 * psi * cz * a_term + cz * cz * a_term ** 2 - l2 * l2 * a_term ** 2
    v = np.array([gamma, beta])
    disc = b * b - 4 * a * c
    if a < 1e-18 or disc < 0:
        return _no_intersection(c1, c2, l1, l2, v, heading2, tolerance)
    roots = []
    for x2 in ((-b + np.sqrt(disc)) / (2 * a), (-b - np.sqrt(disc)) / (2 * a)):
        if abs(a_term) > 1e-12:
            z2 = (psi - b_term * x2) / a_term
        else:  # the line is vertical in z: solve the circle for z instead
            z2 = cz + np.sqrt(max(l2 * l2 - (x2 - cx) ** 2, 0.0)) * np.sign((heading2 - c2)[1] or 1.0)
        roots.append(c1 + np.array([x2, z2]))
    q2 = min(roots, key=lambda r: np.linalg.norm(r - heading2))
    return StepSolution(q2 - v, q2, SOLVED)


def _no_intersection(c1, c2, l1, l2, v, heading2, tolerance) -> StepSolution:
    """Circles (9) + v and (10) do not meet. Just apart (the near-tangent case): the point on
    their line of centres that splits the gap in proportion to the radii, which is the tangent
    point when the gap is zero. Further apart, or nested: the fallback, dead reckoning."""
    w = (c1 + v) - c2  # from circle (10)'s centre to circle (9)'s, moved by v
    gap = np.linalg.norm(w)
    reach = l1 + l2
    if reach > 0 and reach <= gap <= reach * (1 + tolerance):
        q2 = c2 + w * (l2 / reach)
        return StepSolution(q2 - v, q2, TANGENT)
    toward = heading2 - c2
    norm = np.linalg.norm(toward)
    q2 = c2 + (toward / norm * l2 if norm > 0 else 0.0)
    return StepSolution(q2 - v, q2, FALLBACK)


def turn(normals: np.ndarray, sign: int) -> np.ndarray:
    """Normals turned by ``sign`` x 90 deg: a pad's tangent (finger 0: +1, finger 2: -1)."""
    return sign * np.stack([-normals[:, 1], normals[:, 0]], -1)


def object_frame(vectors: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Grasp-frame vectors (n, 2) seen in the object frame turned by ``alpha`` (n,)."""
    c, s = np.cos(alpha), np.sin(alpha)
    return np.stack([c * vectors[:, 0] + s * vectors[:, 1], -s * vectors[:, 0] + c * vectors[:, 1]], -1)
