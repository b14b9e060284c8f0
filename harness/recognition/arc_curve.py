"""A contour portion as a curve over its arc length: knots every h along the surface, joined by
Catmull-Rom splines.

Why over the arc: under rolling without slip a contact moves over the object's surface by the
arc it moves over the pad, so each step's arc coordinate on the pad says *where on the curve*
the contact was without any estimate. With the arcs fixed, the curve's point and tangent at each
step are fixed linear combinations of four knots (the ``basis`` matrices), which keeps the batch
problem of ``harness.recognition.smooth`` sparse and linear in the shape.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArcCurve:
    """Knot layout for arcs in [lo, lo + intervals * h]: ``intervals + 3`` knots, one beyond each
    end (Catmull-Rom needs a neighbour on both sides of a segment)."""

    lo: float
    h: float
    intervals: int

    @staticmethod
    def covering(arcs: np.ndarray, spacing: float) -> "ArcCurve":
        lo, hi = float(np.min(arcs)), float(np.max(arcs))
        intervals = max(1, int(np.ceil((hi - lo) / spacing - 1e-9)))
        return ArcCurve(lo, max(hi - lo, spacing) / intervals, intervals)

    @property
    def knots(self) -> int:
        return self.intervals + 3

    def knot_arcs(self) -> np.ndarray:
        return self.lo + (np.arange(self.knots) - 1) * self.h

    def local(self, arcs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per arc: the four knots its segment reads (n, 4), their weights for the point and for
        the tangent d/d(arc) (n, 4 each)."""
        x = (np.asarray(arcs, dtype=float) - self.lo) / self.h
        seg = np.clip(np.floor(x).astype(int), 0, self.intervals - 1)
        t = x - seg
        weights = 0.5 * np.stack([-t + 2 * t ** 2 - t ** 3, 2 - 5 * t ** 2 + 3 * t ** 3,
                                  t + 4 * t ** 2 - 3 * t ** 3, -t ** 2 + t ** 3], -1)
        slopes = 0.5 * np.stack([-1 + 4 * t - 3 * t ** 2, -10 * t + 9 * t ** 2,
                                 1 + 8 * t - 9 * t ** 2, -2 * t + 3 * t ** 2], -1) / self.h
        return seg[:, None] + np.arange(4)[None, :], weights, slopes  # knot 0 lies before lo

    def basis(self, arcs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(B, D), each (len(arcs), knots): point = B @ knots, tangent d/d(arc) = D @ knots."""
        cols, weights, slopes = self.local(arcs)
        b = np.zeros((len(cols), self.knots))
        d = np.zeros((len(cols), self.knots))
        rows = np.arange(len(cols))[:, None]
        b[rows, cols] = weights
        d[rows, cols] = slopes
        return b, d

    def third_differences(self) -> np.ndarray:
        """(knots - 3, knots): the change of curvature between knots, the smoothness prior's rows."""
        rows = max(self.knots - 3, 0)
        out = np.zeros((rows, self.knots))
        for k in range(rows):
            out[k, k:k + 4] = (-1.0, 3.0, -3.0, 1.0)
        return out
