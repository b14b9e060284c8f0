"""The object's surface normal at each signature point, from the pads and the rotation estimate.

Where a fingertip touches the object, the object's outward normal is opposite the pad's outward
normal, which the finger kinematics give at every step; turned into the object frame by the
trial's rotation estimate alpha, it says which way the boundary faces at that point. Positions
carry the curvature only through their second differences, the normals through their first,
so the normals are what tells a 40 mm arc from a 37 mm one on a short stretch; they are
averaged over the same 0.5 mm arc bins as the signature's points (``uncertainty.arc_bins``).

Each bin's normal has its own angle scale, as each point has its own distance scale
(``uncertainty.point_scales``): the passes' disagreement in that bin (``spread_weight`` x the
RMS angle of the bin's samples from their mean) on top of ``MatchSpec.sigma_normal_deg``, what
the passes share. A contact that wanders one cell along the rounded tip turns its pad normal by
16 deg (a 3.4 mm pitch on a 12 mm radius), so the scales follow the tactile noise: median 5.1
and 90th percentile 5.4 deg on Table II at the default noise, 6.2 and 20.6 deg at ``--noise
high`` (``harness.zoo_bench`` and nightly trials). With one fixed 5 deg scale, wandering normals
counted as a misfit of every model, the right one too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.recognition.reconstruct import Reconstruction, TrialSteps
from harness.recognition.uncertainty import arc_bins
from harness.spec import MatchSpec


@dataclass(frozen=True)
class MeasuredNormals:
    """The outward normals of the signature's two curves and each one's angle scale (deg)."""

    curve1: np.ndarray  # (k1, 2) unit vectors, object frame
    curve2: np.ndarray
    scale1_deg: np.ndarray  # (k1,)
    scale2_deg: np.ndarray

    def stacked(self) -> tuple[np.ndarray, np.ndarray]:
        """Both curves' normals (k, 2) and scales (k,), curve1 first (as the signature's points)."""
        return np.vstack([self.curve1, self.curve2]), np.concatenate([self.scale1_deg, self.scale2_deg])


def object_normals(recon: Reconstruction, steps: TrialSteps, spec: MatchSpec | None = None) -> MeasuredNormals:
    """Unit outward normals for the signature's curve1 and curve2, in the object frame, with
    their scales."""
    spec = spec or MatchSpec()
    out = []
    for pad_normals, arc in ((steps.n1, recon.arc1), (steps.n2, recon.arc2)):
        normals = _object_frame(-np.asarray(pad_normals, dtype=float), steps.alpha)
        bins = arc_bins(arc * 1000.0)
        binned = np.array([normals[m].mean(axis=0) for m in bins])
        binned /= np.maximum(np.linalg.norm(binned, axis=1, keepdims=True), 1e-12)
        spread = np.array([_spread_deg(normals[m], mean) for m, mean in zip(bins, binned)])
        out.append((binned, np.hypot(spec.sigma_normal_deg, spec.spread_weight * spread)))
    return MeasuredNormals(out[0][0], out[1][0], out[0][1], out[1][1])


def _spread_deg(normals: np.ndarray, mean: np.ndarray) -> float:
    """RMS angle (deg) of a bin's sample normals from their mean direction."""
    cross = normals[:, 0] * mean[1] - normals[:, 1] * mean[0]
    angles = np.arctan2(cross, normals @ mean)
    return float(np.degrees(np.sqrt(np.mean(angles ** 2))))


def _object_frame(vectors: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Grasp-frame vectors turned by -alpha: the object frame of Fig. 3 (as reconstruction does)."""
    c, s = np.cos(alpha), np.sin(alpha)
    return np.stack([c * vectors[:, 0] + s * vectors[:, 1], -s * vectors[:, 0] + c * vectors[:, 1]], -1)
