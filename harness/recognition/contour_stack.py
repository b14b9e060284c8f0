"""Several model contours at once: where each of many placed point sets lands on its own contour.

The matcher refines tens of placements per grasp (a few per shortlisted model and mirror), each
by several ICP iterations, and each iteration asks, for every point, the nearest vertex of that
placement's contour and the foot on the two segments beside it. Asked one placement at a time,
the small-array overhead of that question was two thirds of a query's time. Here the contours are
stacked into one k-d tree, each lifted to its own plane (z = slot x ``LIFT_MM``, far beyond any
in-plane distance), so that one query finds every point's nearest vertex on its own contour,
and the segment arithmetic runs on all placements together. The nearest distance is exact (the
query's z and its contour's are the same multiple of ``LIFT_MM``, so x and y keep their float
precision); where two vertices are equally near, which one the tree returns depends on its
layout, as with any k-d tree.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

#: The height between two stacked contours' planes (mm): a point's nearest vertex is on its own
#: contour as long as it lies within this of it (model contours are at most ~0.2 m across).
LIFT_MM = 1.0e6


class ContourStack:
    """Closed polylines (each (n_k, 2), counter-clockwise, mm; at least one) stacked for ``feet``."""

    def __init__(self, contours: list[np.ndarray]):
        self.count = np.array([len(c) for c in contours])
        self.offset = np.concatenate([[0], np.cumsum(self.count)[:-1]]).astype(int)
        self.flat = np.vstack(contours).astype(float)
        plane = np.repeat(np.arange(len(contours)) * LIFT_MM, self.count)
        # built for one query's placements and dropped: the quick build (no median splits, no
        # shrunk boxes) costs less than the queries it would save; the nearest vertex is exact
        self._tree = cKDTree(np.column_stack([self.flat, plane]), balanced_tree=False, compact_nodes=False)

    def feet(self, points: np.ndarray, slots: np.ndarray, tangent: bool = True
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """For ``points`` (P, k, 2), set p placed against contour ``slots[p]``: each point's
        distance to that closed polyline (P, k), its foot there (P, k, 2) and the unit direction
        the contour runs where it lands (None unless ``tangent``: ICP iterations need only the
        feet). The two segments beside the nearest vertex are both looked at; a tie goes to the
        one before the vertex."""
        slots = np.asarray(slots, dtype=int)
        lifted = np.concatenate([points, np.broadcast_to((slots * LIFT_MM)[:, None, None], points.shape[:2] + (1,))], axis=2)
        nearest = self._tree.query(lifted.reshape(-1, 3))[1].reshape(points.shape[:2])
        offset, count = self.offset[slots][:, None], self.count[slots][:, None]
        local = nearest - offset
        a = self.flat[nearest]
        ab = self.flat[np.stack([offset + (local - 1) % count, offset + (local + 1) % count])] - a  # (2, P, k, 2)
        length2 = np.maximum(np.einsum("spkd,spkd->spk", ab, ab), 1e-12)
        t = np.clip(np.einsum("pkd,spkd->spk", points - a, ab) / length2, 0.0, 1.0)
        foot = a + t[..., None] * ab
        gap = points - foot
        d = np.sqrt(np.einsum("spkd,spkd->spk", gap, gap))
        after = (d[1] < d[0]).astype(int)
        p, k = np.indices(after.shape)
        if not tangent:
            return d[after, p, k], foot[after, p, k], None
        along = ab[after, p, k] / np.sqrt(length2[after, p, k])[..., None] * np.where(after == 1, 1.0, -1.0)[..., None]
        return d[after, p, k], foot[after, p, k], along
