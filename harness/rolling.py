"""The object's rotation and pose from two rolling contacts (our estimator, the default).

Eq. (8) of the paper, delta-alpha = (L1 + L2) / d, holds for a round object between flat pads
that do not turn; on the SDH2's rounded fingertips it reported 28.5 deg for a true 60 deg
(``sim-notes.md``). This estimator uses what the pads and the kinematics measure instead.

Rolling without slip: the contact point moves over the object's surface by the same world
vector tau_i as over the finger's surface, tau_i = t_i * delta-u_i, where t_i is the pad's unit
tangent at the contact (in the grasp frame) and delta-u_i the contact's arc displacement on the
pad (the tactile centroid). For a rigid object turning by delta-theta and translating by
delta-X, each contact point c_i (on the object's surface) then moves by

    delta-c_i = delta-X + delta-theta J (c_i - X) + tau_i,     J = rotation by +90 deg.

Subtracting the two contacts removes delta-X:  delta-D - (tau2 - tau1) = delta-theta J D with
D = c2 - c1, whose least-squares solution is

    delta-theta = (J D) . (delta-D - tau2 + tau1) / |D|^2.

The translation follows from either contact (we average both), so the object frame's pose is
tracked from step 0, where its origin is P1_0 and its x axis is the grasp x axis (Fig. 3).
Quantities at the middle of the step are used (midpoint rule): a rigid turn by theta comes out
as 2 tan(theta/2), an error of theta^3/12 (4e-7 rad for a 1 deg step), and rolling between flat
pads comes out exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

J = np.array([[0.0, -1.0], [1.0, 0.0]])


@dataclass(frozen=True)
class ContactSample:
    """One contact at one step: surface point, pad tangent (direction of growing u), arc coordinate."""

    point: np.ndarray  # (2,) object-surface contact point, grasp frame
    tangent: np.ndarray  # (2,) unit
    u: float  # arc coordinate of the contact on its pad (m)
    pad: str


def rotation_step(a1: ContactSample, a2: ContactSample, b1: ContactSample, b2: ContactSample) -> float:
    """Object rotation (rad, ccw positive) between steps a and b from both contacts."""
    tau1 = _tau(a1, b1)
    tau2 = _tau(a2, b2)
    d_mid = 0.5 * ((a2.point - a1.point) + (b2.point - b1.point))
    delta_d = (b2.point - b1.point) - (a2.point - a1.point)
    return float((J @ d_mid) @ (delta_d - tau2 + tau1) / (d_mid @ d_mid))


def translation_step(a1: ContactSample, a2: ContactSample, b1: ContactSample, b2: ContactSample,
                     origin: np.ndarray, delta_theta: float) -> np.ndarray:
    """delta-X of the object frame's origin, averaged over both contacts."""
    out = []
    for a, b in ((a1, b1), (a2, b2)):
        c_mid = 0.5 * (a.point + b.point)
        out.append((b.point - a.point) - delta_theta * (J @ (c_mid - origin)) - _tau(a, b))
    return 0.5 * (out[0] + out[1])


def _tau(a: ContactSample, b: ContactSample) -> np.ndarray:
    """World displacement of the contact over the pad surface between two samples."""
    if a.pad != b.pad:
        return np.zeros(2)  # the contact moved to another pad: arc coordinates do not compare
    tangent = a.tangent + b.tangent
    norm = np.linalg.norm(tangent)
    return (tangent / norm if norm > 0 else a.tangent) * (b.u - a.u)


@dataclass
class PoseTracker:
    """Integrates the object frame's pose (origin X, angle theta) from contact samples."""

    origin: np.ndarray
    theta: float = 0.0

    @classmethod
    def start(cls, first: ContactSample) -> "PoseTracker":
        return cls(first.point.copy(), 0.0)

    def advance(self, a1: ContactSample, a2: ContactSample, b1: ContactSample, b2: ContactSample) -> float:
        """One step. The origin's lever arm is taken at mid-step, X + delta-X / 2, as the midpoint
        rule wants: with the old X instead, each step errs by delta-theta J delta-X / 2, and since
        delta-X ~ delta-theta r (the origin, P1_0, sits ~r from the centre of rotation) the error is
        delta-theta^2 r / 2 with one sign whichever the direction: 6 um a 1-deg step on a 37 mm
        ellipse, 1.4 mm of drift over a trial. Solved exactly: (I - delta-theta/2 J) delta-X = rhs."""
        delta_theta = rotation_step(a1, a2, b1, b2)
        rhs = translation_step(a1, a2, b1, b2, self.origin, delta_theta)
        self.origin = self.origin + np.linalg.solve(np.eye(2) - 0.5 * delta_theta * J, rhs)
        self.theta += delta_theta
        return delta_theta

    def to_object(self, point: np.ndarray) -> np.ndarray:
        """A grasp-frame point in the object frame at the current pose."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        rel = np.asarray(point) - self.origin
        return np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]])
