"""A reconstruction's signature (Section V, Fig. 6): extreme points and distance invariants.

Each finger's boundary points are ordered by where the contact was on the object, which under
rolling is the contact's arc coordinate on its pad (the pad and the object's surface move past
each other by equal arcs). The trial sweeps the same stretch of boundary back and forth, so the
points are averaged in short arc bins into one curve per finger. Its two ends are the extreme
points: P1, P2 on finger f1's portion, P3, P4 on f2's. The six distances between them are the
distance invariants. Millimetres throughout.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from harness.recognition.reconstruct import Reconstruction

#: The invariants' order: P1P2, P1P3, P1P4, P2P3, P2P4, P3P4.
PAIRS = tuple(combinations(range(4), 2))
BIN_MM = 0.5


@dataclass(frozen=True)
class Signature:
    extremes: np.ndarray  # (4, 2) P1, P2 (finger f1), P3, P4 (finger f2)
    invariants: np.ndarray  # (6,) distances between the extremes, ``PAIRS`` order
    curve1: np.ndarray  # (k, 2) f1's boundary, ordered from P1 to P2
    curve2: np.ndarray  # (k, 2) f2's, from P3 to P4
    arc1: float  # length of each portion along the object's surface (mm)
    arc2: float

    def to_dict(self) -> dict:
        return {"extremes_mm": np.round(self.extremes, 4).tolist(), "invariants_mm": np.round(self.invariants, 4).tolist(),
                "curve1_mm": np.round(self.curve1, 4).tolist(), "curve2_mm": np.round(self.curve2, 4).tolist(),
                "arc1_mm": round(self.arc1, 4), "arc2_mm": round(self.arc2, 4)}

    @staticmethod
    def from_dict(data: dict) -> "Signature":
        return Signature(np.array(data["extremes_mm"]), np.array(data["invariants_mm"]), np.array(data["curve1_mm"]),
                         np.array(data["curve2_mm"]), float(data["arc1_mm"]), float(data["arc2_mm"]))


def invariants_of(points: np.ndarray) -> np.ndarray:
    return np.array([np.linalg.norm(points[a] - points[b]) for a, b in PAIRS])


def signature(recon: Reconstruction) -> Signature:
    curve1, arc1 = _binned(recon.f1 * 1000.0, recon.arc1 * 1000.0)
    curve2, arc2 = _binned(recon.f2 * 1000.0, recon.arc2 * 1000.0)
    extremes = np.array([curve1[0], curve1[-1], curve2[0], curve2[-1]])
    return Signature(extremes, invariants_of(extremes), curve1, curve2, arc1, arc2)


def _binned(points_mm: np.ndarray, arc_mm: np.ndarray) -> tuple[np.ndarray, float]:
    """Points averaged in ``BIN_MM`` arc bins, ordered along the arc; and the covered arc length.

    The end bins hold the fewest samples (the contact turns there), so each extreme is the mean
    of the points within one bin of the end rather than a single sample."""
    lo, hi = float(arc_mm.min()), float(arc_mm.max())
    edges = np.arange(lo, hi + BIN_MM, BIN_MM)
    index = np.clip(np.searchsorted(edges, arc_mm, side="right") - 1, 0, len(edges) - 1)
    curve = [points_mm[index == k].mean(axis=0) for k in range(len(edges)) if np.any(index == k)]
    if len(curve) < 2:
        curve = [points_mm[np.argmin(arc_mm)], points_mm[np.argmax(arc_mm)]]
    return np.array(curve), hi - lo
