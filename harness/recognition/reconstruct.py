"""Object boundary points from a trial's steps (Section IV), by four methods named for what they use.

``paper``: eqs. (9)-(16) (``harness.recognition.paper``) fed the *rolling estimator's* alpha
(``harness.rolling``), not eq. (8)'s: the paper's construction of the boundary with our rotation.
``paper-eq8``: the paper as printed, eqs. (9)-(16) fed eq. (8)'s alpha (``alpha_paper``, stored
per step). The slope m_i = tan(a_i) is that of the contact segment *in the object frame*: the
segment's angle in the hand minus the object's rotation (in the paper both are "alpha"; they
coincide when the segment stays level in the hand). Both report per step whether eqs. 9-16 had a
solution, were taken at the tangent point, or fell back (``Reconstruction.cases``).

``pose``: the measured contact points mapped into the object frame with the object pose the
rolling estimator tracked during the trial (rotation alpha and origin X): p = R(-alpha)(c - X).

``smooth``: one batch least-squares estimate of the whole pose track and both contour portions
from every step's contacts, normals and arc coordinates (``harness.recognition.smooth``).

All put the object frame where the paper does (Fig. 3): origin at the first contact P1_0,
axes those of the hand at step 0. Points are in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.recognition.paper import FALLBACK, TANGENT_TOLERANCE, object_frame, paper_points

METHODS = ("paper", "paper-eq8", "pose", "smooth")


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
    truth: np.ndarray | None  # (n, 3) true (x, z, theta), sim only: for scoring, never for estimating
    alpha_paper: np.ndarray | None = None  # (n,) eq. (8)'s rotation, when the steps carry it

    @staticmethod
    def from_steps(steps, alpha_key: str = "alpha") -> "TrialSteps":
        """From ``StepRecord`` objects or the step dicts ``harness.storage.store.load_trial`` returns."""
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
            alpha_paper=_optional(steps, "alpha_paper"),
        )


def _optional(steps, key: str) -> np.ndarray | None:
    values = [s.get(key) if isinstance(s, dict) else getattr(s, key, None) for s in steps]
    return None if any(v is None for v in values) else np.array(values, dtype=float)


@dataclass(frozen=True)
class Reconstruction:
    """Boundary points in the object frame, per finger, and their arc positions on the object.

    ``pose``: the object's pose track the method used or estimated, (n, 3) x, z (m, grasp frame,
    the object frame's origin) and theta (rad). ``cases``: for the eqs. 9-16 methods, each step's
    ``harness.recognition.paper`` case (solved, tangent, fallback); None for the others."""

    method: str
    f1: np.ndarray  # (n, 2)
    f2: np.ndarray
    arc1: np.ndarray  # (n,) position along the object's surface (m), from the pad coordinate
    arc2: np.ndarray
    pose: np.ndarray | None = None
    cases: np.ndarray | None = None

    @property
    def fallback_fraction(self) -> float | None:
        """The fraction of steps (after step 0) where eqs. 9-16 had no solution and fell back."""
        if self.cases is None or len(self.cases) < 2:
            return None
        return float(np.mean(self.cases[1:] == FALLBACK))

    def to_grasp_at_start(self, steps: TrialSteps) -> tuple[np.ndarray, np.ndarray]:
        """The points where they were in the hand at step 0 (the object frame's definition)."""
        return self.f1 + steps.s1[0], self.f2 + steps.s1[0]


def reconstruct(steps: TrialSteps, method: str = "pose", tangent_tolerance: float = TANGENT_TOLERANCE) -> Reconstruction:
    """``method``'s boundary points; ``tangent_tolerance`` is eqs. 9-16's (0: strictly, as until
    the near-tangent case was handled; ``harness.recognition.paper``)."""
    if method not in METHODS:
        raise ValueError(f"unknown reconstruction method {method!r}; use one of {', '.join(METHODS)}")
    if method == "smooth":
        from harness.recognition.smooth import smooth  # scipy's optimiser, loaded when used
        return smooth(steps)
    arc1, arc2 = steps.u1 - steps.u1[0], steps.u2 - steps.u2[0]
    if method == "pose":
        f1, f2 = _pose(steps)
        return Reconstruction(method, f1, f2, arc1, arc2, pose=np.column_stack([steps.origin, steps.alpha]))
    alpha = steps.alpha
    if method == "paper-eq8":
        if steps.alpha_paper is None:
            raise ValueError("paper-eq8 needs eq. (8)'s alpha (alpha_paper) in the steps")
        alpha = steps.alpha_paper
    f1, f2, cases = paper_points(steps.s1, steps.s2, steps.n2, steps.l1, steps.l2, alpha, tangent_tolerance)
    return Reconstruction(method, f1, f2, arc1, arc2, cases=cases)


def _pose(steps: TrialSteps) -> tuple[np.ndarray, np.ndarray]:
    """p = R(-alpha)(c - X): the tracker starts with X = P1_0 and alpha = 0 (Fig. 3's frame)."""
    return (object_frame(steps.s1 - steps.origin, steps.alpha),
            object_frame(steps.s2 - steps.origin, steps.alpha))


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


def nearest_on_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """The point of the closed polygon nearest to each point (both (., 2))."""
    a = polygon
    ab = np.roll(polygon, -1, axis=0) - a
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip((ap * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-30), 0.0, 1.0)
    feet = a[None] + t[..., None] * ab[None]  # (points, segments, 2)
    nearest = ((points[:, None, :] - feet) ** 2).sum(-1).argmin(axis=1)
    return feet[np.arange(len(points)), nearest]


def distance_to_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Distance of each point to the closed polygon (both (., 2))."""
    return np.sqrt(((points - nearest_on_polygon(points, polygon)) ** 2).sum(-1))


def reconstruction_rms(recon: Reconstruction, steps: TrialSteps, contour_mm: np.ndarray) -> float:
    """RMS distance (mm) of the reconstructed points to the true contour (sim)."""
    truth = true_contour_in_start_frame(contour_mm, steps)
    points = np.vstack([recon.f1, recon.f2])
    return float(np.sqrt(np.mean(distance_to_polygon(points, truth) ** 2)) * 1000.0)
