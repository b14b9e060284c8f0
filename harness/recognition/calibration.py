"""Does a stated confidence mean what it says? Reliability bins and the expected calibration error.

Answers are grouped by their confidence into ``bins`` equal-width bins over [0, 1]; in each, the
mean confidence should equal the share of answers that were right. The expected calibration
error (ECE) is the bin-size-weighted mean of |mean confidence - share right|; the calibration
gap is the same over all answers at once (|mean confidence - share right|).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ReliabilityBin:
    low: float
    high: float
    count: int
    mean_confidence: float | None
    share_right: float | None

    def to_dict(self) -> dict:
        r = lambda v: None if v is None else round(v, 4)  # noqa: E731
        return {"low": self.low, "high": self.high, "count": self.count, "mean_confidence": r(self.mean_confidence),
                "share_right": r(self.share_right)}


def reliability(confidences, right, bins: int = 10) -> list[ReliabilityBin]:
    c = np.asarray(confidences, dtype=float)
    y = np.asarray(right, dtype=float)
    edges = np.linspace(0.0, 1.0, bins + 1)
    which = np.clip(np.searchsorted(edges, c, side="right") - 1, 0, bins - 1)
    out = []
    for k in range(bins):
        members = which == k
        n = int(members.sum())
        out.append(ReliabilityBin(round(float(edges[k]), 2), round(float(edges[k + 1]), 2), n,
                                  float(c[members].mean()) if n else None, float(y[members].mean()) if n else None))
    return out


def expected_calibration_error(confidences, right, bins: int = 10) -> float | None:
    table = reliability(confidences, right, bins)
    total = sum(b.count for b in table)
    if total == 0:
        return None
    return float(sum(b.count * abs(b.mean_confidence - b.share_right) for b in table if b.count) / total)


def calibration_gap(confidences, right) -> float | None:
    if len(confidences) == 0:
        return None
    return float(abs(np.mean(confidences) - np.mean(np.asarray(right, dtype=float))))
