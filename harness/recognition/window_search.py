"""One model's placement in a grasp, searched over a window of rotations without the invariant index.

Once an episode's grasps are fused, the turn between two grasps fixes a model's rotation in one
grasp to within ``MatchSpec.turn_tolerance_deg`` of its rotation in another
(``probabilistic.turn_consistent``). The invariant index, which proposes every other placement,
starts from the grasp's extreme points; on a short or noisy stretch those are the least sure
points, and the index then offers no start near the right placement: the model is charged as if
it had not been placed, or with a placement tens of millimetres off. Here every rotation of the
window (every ``STEP_DEG``) and every ``VERTEX_STRIDE``-th contour vertex as the place of the
signature's first point is scored on a few probe points of both curves, and the best
``STARTS`` are refined by the same robust ICP and likelihood as every other placement.
"""

from __future__ import annotations

import numpy as np

from harness.recognition.likelihood import Placement, _placed_many, _wrap, ranked
from harness.recognition.match import ModelIndex, _apply
from harness.recognition.normals import MeasuredNormals
from harness.recognition.signature import Signature
from harness.spec import MatchSpec

#: Rotations of the window tried (deg apart); ICP closes the rest.
STEP_DEG = 7.5
#: Every how many contour vertices (``MatchSpec.spacing_mm`` apart) the first point is put on.
VERTEX_STRIDE = 2
#: Probe points per curve that score a start.
PROBES = 4
#: Starts refined by ICP.
STARTS = 4
#: Placements kept as separate hypotheses differ in rotation by at least this (deg).
DISTINCT_DEG = 20.0
#: A probe's squared standardised distance counts at most this much (one bad probe cannot veto).
PROBE_CAP = 16.0


def search_near(sig: Signature, scales: tuple[np.ndarray, np.ndarray], index: ModelIndex, spec: MatchSpec,
                normals: MeasuredNormals | None, row: int, rotation: float, tolerance: float) -> Placement | None:
    """The best placement of index row ``row`` whose rotation is within ``tolerance`` (rad) of
    ``rotation``, found by scoring a grid of starts (None if ICP leaves the window from all)."""
    found = search(sig, scales, index, spec, normals, row, rotation, tolerance, keep=1)
    return found[0] if found else None


def search(sig: Signature, scales: tuple[np.ndarray, np.ndarray], index: ModelIndex, spec: MatchSpec,
           normals: MeasuredNormals | None, row: int, rotation: float, tolerance: float,
           keep: int = 1) -> list[Placement]:
    """Up to ``keep`` placements of row ``row`` within the window, best first, their rotations at
    least ``DISTINCT_DEG`` apart (with ``tolerance`` = pi: the distinct ways a nearly symmetric
    model fits one grasp, each a hypothesis for the others)."""
    contour = index.contours[row]
    tree = index._trees[row]
    sigma = np.concatenate(scales)
    probe, probe_sigma = _probes(sig, sigma)
    anchor = sig.curve1[0]
    vertices = contour[::VERTEX_STRIDE]
    step = np.radians(STEP_DEG)
    whole = tolerance >= np.pi  # the whole circle, each rotation once: no window to keep to
    offsets = np.zeros(1) if tolerance <= step else np.arange(-tolerance, tolerance + (-1e-9 if whole else 1e-9), step)
    starts = []
    for angle in rotation + offsets:
        turned = _apply(probe - anchor, angle, np.zeros(2))
        distance = tree.query((vertices[:, None, :] + turned[None]).reshape(-1, 2))[0].reshape(len(vertices), -1)
        score = np.minimum((distance / probe_sigma) ** 2, PROBE_CAP).mean(axis=1)
        for v in np.argsort(score, kind="stable")[:2]:
            starts.append((float(score[v]), float(angle), vertices[v]))
    starts.sort(key=lambda s: s[0])
    chosen = [(angle, vertex - _apply(anchor, angle, np.zeros(2))) for _, angle, vertex in starts[:STARTS * keep]]
    placed = ranked([p for p in _placed_many(sig, sigma, normals, index, [row] * len(chosen), chosen, spec)
                     if whole or abs(_wrap(p.rotation - rotation)) < tolerance])
    distinct: list[Placement] = []
    for p in placed:
        if all(abs(_wrap(p.rotation - q.rotation)) >= np.radians(DISTINCT_DEG) for q in distinct):
            distinct.append(p)
    return distinct[:keep]


def _probes(sig: Signature, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``PROBES`` points spread along each curve (its ends included), and their scales."""
    n1 = len(sig.curve1)
    picks = [np.unique(np.linspace(0, len(c) - 1, PROBES).round().astype(int)) for c in (sig.curve1, sig.curve2)]
    points = np.vstack([sig.curve1[picks[0]], sig.curve2[picks[1]]])
    return points, np.concatenate([sigma[picks[0]], sigma[n1 + picks[1]]])
