"""The object's surface normal at each signature point, from the pads and the rotation estimate.

Where a fingertip touches the object, the object's outward normal is opposite the pad's outward
normal, which the finger kinematics give at every step; turned into the object frame by the
trial's rotation estimate alpha, it says which way the boundary faces at that point. Positions
carry the curvature only through their second differences, the normals through their first,
so the normals are what tells a 40 mm arc from a 37 mm one on a short stretch; they are
averaged over the same 0.5 mm arc bins as the signature's points (``uncertainty.arc_bins``).
"""

from __future__ import annotations

import numpy as np

from harness.recognition.reconstruct import Reconstruction, TrialSteps
from harness.recognition.uncertainty import arc_bins


def object_normals(recon: Reconstruction, steps: TrialSteps) -> tuple[np.ndarray, np.ndarray]:
    """Unit outward normals (k, 2) for the signature's curve1 and curve2, in the object frame."""
    out = []
    for pad_normals, arc in ((steps.n1, recon.arc1), (steps.n2, recon.arc2)):
        normals = _object_frame(-np.asarray(pad_normals, dtype=float), steps.alpha)
        binned = np.array([normals[m].mean(axis=0) for m in arc_bins(arc * 1000.0)])
        out.append(binned / np.maximum(np.linalg.norm(binned, axis=1, keepdims=True), 1e-12))
    return out[0], out[1]


def _object_frame(vectors: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Grasp-frame vectors turned by -alpha: the object frame of Fig. 3 (as reconstruction does)."""
    c, s = np.cos(alpha), np.sin(alpha)
    return np.stack([c * vectors[:, 0] + s * vectors[:, 1], -s * vectors[:, 0] + c * vectors[:, 1]], -1)
