"""Object boundary points from a trial's steps (Section IV), by two methods.

``paper``: eqs. (9)-(16). Each step's contacts lie on circles of radius L1, L2 about the previous
points (9)-(10), d apart (11), along the contact segment's slope in the object frame (12). We
found two things in the printed solution and keep what satisfies (9)-(12):

* With eq. (10)'s centre at step i's own (d_i cos a_i, d_i sin a_i), the printed a, b, c
  degenerate (a = 0). They solve the system when the centre is the *previous* P2, written
  relative to the previous P1, while gamma and beta take step i's d and slope. We evaluate them
  in coordinates centred on the previous P1.
* Eq. (16) takes the upper half of circle (10) whatever the sign; the solution of the system is
  z2 = (psi - B x2) / A on the line (10) - (9) (A, B the printed bracketed terms). Of the two
  roots of (15) we take the one nearest where the contact was heading (continuity): the previous
  point moved along the pad's tangent by the signed L.

The slope m_i = tan(a_i) is that of the contact segment *in the object frame*: the segment's
angle in the hand minus the object's rotation (in the paper both are "alpha"; they coincide
when the segment stays level in the hand). We feed it the trial's alpha estimate (rolling by
default) so the two methods differ only in how they build the boundary.

``pose``: the measured contact points mapped into the object frame with the object pose the
rolling estimator tracked during the trial (rotation alpha and origin X): p = R(-alpha)(c - X).

Both put the object frame where the paper does (Fig. 3): origin at the first contact P1_0,
axes those of the hand at step 0. Points are in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

METHODS = ("pose", "paper")


@dataclass(frozen=True)
class TrialSteps:
    """What reconstruction reads from a trial's steps, as arrays (n steps)."""

    s1: np.ndarray  # (n, 2) object-surface contact points, grasp frame
    s2: np.ndarray
    n1: np.ndarray  # (n, 2) outward pad normals
    n2: np.ndarray
    u1: np.ndarray  # (n,) arc coordinates on the pads
    u2: np.ndarray
    alpha: np.ndarray  # (n,) the trial's rotation estimate
    origin: np.ndarray  # (n, 2) the rolling estimator's object origin
    l1: np.ndarray  # (n,) signed arc each contact moved over the object since the last step
    l2: np.ndarray
    truth: np.ndarray | None  # (n, 3) true (x, z, theta), sim only

    @staticmethod
    def from_steps(steps, alpha_key: str = "alpha") -> "TrialSteps":
        """From ``StepRecord`` objects or the step dicts ``harness.store.load_trial`` returns."""
        def get(step, key):
            return step[key] if isinstance(step, dict) else getattr(step, key)

        def truth_of(step):
            if isinstance(step, dict):
                return None if step.get("true_theta") is None else (step["true_x"], step["true_z"], step["true_theta"])
            return step.true_pose

        truths = [truth_of(s) for s in steps]
        return TrialSteps(
            s1=np.array([get(s, "s1") for s in steps]), s2=np.array([get(s, "s2") for s in steps]),
            n1=np.array([get(s, "n1") for s in steps]), n2=np.array([get(s, "n2") for s in steps]),
            u1=np.array([get(s, "u1") for s in steps], dtype=float), u2=np.array([get(s, "u2") for s in steps], dtype=float),
            alpha=np.array([get(s, alpha_key) for s in steps], dtype=float),
            origin=np.array([get(s, "est_origin") for s in steps], dtype=float),
            l1=np.array([get(s, "l1") for s in steps], dtype=float), l2=np.array([get(s, "l2") for s in steps], dtype=float),
            truth=None if any(t is None for t in truths) else np.array(truths, dtype=float),
        )


@dataclass(frozen=True)
class Reconstruction:
    """Boundary points in the object frame, per finger, and their arc positions on the object."""

    method: str
    f1: np.ndarray  # (n, 2)
    f2: np.ndarray
    arc1: np.ndarray  # (n,) position along the object's surface (m), from the pad coordinate
    arc2: np.ndarray

    def to_grasp_at_start(self, steps: TrialSteps) -> tuple[np.ndarray, np.ndarray]:
        """The points where they were in the hand at step 0 (the object frame's definition)."""
        return self.f1 + steps.s1[0], self.f2 + steps.s1[0]


def reconstruct(steps: TrialSteps, method: str = "pose") -> Reconstruction:
    if method not in METHODS:
        raise ValueError(f"unknown reconstruction method {method!r}; use one of {', '.join(METHODS)}")
    arc1, arc2 = steps.u1 - steps.u1[0], steps.u2 - steps.u2[0]
    if method == "pose":
        f1, f2 = _pose(steps)
    else:
        f1, f2 = _paper(steps)
    return Reconstruction(method, f1, f2, arc1, arc2)


def _pose(steps: TrialSteps) -> tuple[np.ndarray, np.ndarray]:
    """p = R(-alpha)(c - X): the tracker starts with X = P1_0 and alpha = 0 (Fig. 3's frame)."""
    return (_object_frame(steps.s1 - steps.origin, steps.alpha),
            _object_frame(steps.s2 - steps.origin, steps.alpha))


def _paper(steps: TrialSteps) -> tuple[np.ndarray, np.ndarray]:
    n = len(steps.alpha)
    seg = steps.s2 - steps.s1
    d = np.hypot(seg[:, 0], seg[:, 1])
    slope_angle = np.arctan2(seg[:, 1], seg[:, 0]) - steps.alpha
    p1 = np.zeros((n, 2))
    p2 = np.zeros((n, 2))
    p2[0] = d[0] * np.array([np.cos(slope_angle[0]), np.sin(slope_angle[0])])
    # finger 2's pad tangent (direction of growing u) in the object frame: its normal turned by
    # -90 deg (finger 2's link frame is mirrored in the grasp plane; finger 0's would be +90)
    t2 = _object_frame(_turn(steps.n2, -1), steps.alpha)
    for i in range(1, n):
        l1, l2 = steps.l1[i], steps.l2[i]
        heading2 = p2[i - 1] + t2[i] * l2
        p1[i], p2[i] = paper_step(p1[i - 1], p2[i - 1], abs(l1), abs(l2), d[i], slope_angle[i], heading2)
    return p1, p2


def paper_step(c1: np.ndarray, c2: np.ndarray, l1: float, l2: float, d: float, slope: float,
               heading2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (13)-(15) for one step, centred on the previous P1 (see the module note).

    ``c1``, ``c2``: the previous points; ``l1``, ``l2``: radii L1, L2; ``d``, ``slope``: this
    step's distance and segment angle; ``heading2``: where P2 was heading, to pick the root.
    Falls back to keeping the segment's shape when the circles do not meet (noise).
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
        # no intersection (L1, L2 and d disagree by noise): keep P2 on its circle nearest the heading
        toward = heading2 - c2
        norm = np.linalg.norm(toward)
        q2 = c2 + (toward / norm * l2 if norm > 0 else 0.0)
        return q2 - v, q2
    roots = []
    for x2 in ((-b + np.sqrt(disc)) / (2 * a), (-b - np.sqrt(disc)) / (2 * a)):
        if abs(a_term) > 1e-12:
            z2 = (psi - b_term * x2) / a_term
        else:  # the line is vertical in z: solve the circle for z instead
            z2 = cz + np.sqrt(max(l2 * l2 - (x2 - cx) ** 2, 0.0)) * np.sign((heading2 - c2)[1] or 1.0)
        roots.append(c1 + np.array([x2, z2]))
    q2 = min(roots, key=lambda r: np.linalg.norm(r - heading2))
    return q2 - v, q2


def _turn(normals: np.ndarray, sign: int) -> np.ndarray:
    return sign * np.stack([-normals[:, 1], normals[:, 0]], -1)


def _object_frame(vectors: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    c, s = np.cos(alpha), np.sin(alpha)
    return np.stack([c * vectors[:, 0] + s * vectors[:, 1], -s * vectors[:, 0] + c * vectors[:, 1]], -1)


def true_contour_in_start_frame(contour_mm: np.ndarray, steps: TrialSteps) -> np.ndarray:
    """The model contour (mm, model frame) placed in the object frame of Fig. 3 (m), using the
    simulator's true pose at step 0: what the reconstruction should have found."""
    return place_contour(contour_mm, steps.truth[0], steps.s1[0])


def place_contour(contour_mm: np.ndarray, pose, origin) -> np.ndarray:
    """The contour (mm, model frame) at ``pose`` (x, z, theta; m, rad) in the grasp frame, seen
    from ``origin`` (m): with step 0's true pose and first contact, the object frame of Fig. 3."""
    x, z, theta = pose
    c, s = np.cos(theta), np.sin(theta)
    pts = np.asarray(contour_mm) / 1000.0
    grasp = pts @ np.array([[c, s], [-s, c]]) + np.array([x, z])
    return grasp - np.asarray(origin)


def distance_to_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Distance of each point to the closed polygon (both (., 2))."""
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    ab = b - a
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip((ap * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-30), 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    return np.sqrt(((points[:, None, :] - nearest) ** 2).sum(-1)).min(axis=1)


def reconstruction_rms(recon: Reconstruction, steps: TrialSteps, contour_mm: np.ndarray) -> float:
    """RMS distance (mm) of the reconstructed points to the true contour (sim)."""
    truth = true_contour_in_start_frame(contour_mm, steps)
    points = np.vstack([recon.f1, recon.f2])
    return float(np.sqrt(np.mean(distance_to_polygon(points, truth) ** 2)) * 1000.0)
