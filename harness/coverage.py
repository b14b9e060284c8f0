"""How much of the object's true contour a trial's contacts touched (a score, sim only).

The measured object-surface contact points of every step are mapped into the object frame with
the *true* pose the simulator recorded beside them, projected onto the true contour, and the
arc between consecutive projections of one finger counts as covered when it is short (the
contact rolled over it); a jump longer than ``MAX_GAP_MM`` (a contact that slid, or one that
was re-established elsewhere) covers only its ends. Truth is allowed here because this is a
score of the manipulation, never an input to an estimate or to the controller.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

#: A step's contact moves by ~0.1-1.5 mm over the object; a longer jump was no rolling.
MAX_GAP_MM = 5.0


def contour_coverage(steps: Sequence, contour_mm: np.ndarray) -> float | None:
    """Share (0..1) of the contour's perimeter covered by the contacts of ``steps``.

    ``steps`` are ``StepRecord``s with ``true_pose`` (x, z, theta; m, rad) and object-surface
    points ``s1``, ``s2`` (m). None when a step has no true pose (the real hand).
    """
    if not steps or any(s.true_pose is None for s in steps):
        return None
    closed = np.vstack([contour_mm, contour_mm[:1]])
    seg = np.diff(closed, axis=0)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(seg, axis=1))])
    perimeter = float(cum[-1])
    intervals: list[tuple[float, float]] = []
    for key in ("s1", "s2"):
        arcs = [_arc_position(_to_object(getattr(s, key), s.true_pose) * 1000.0, closed, seg, cum) for s in steps]
        intervals.extend(_rolled_intervals(arcs, perimeter))
    return _union_length(intervals, perimeter) / perimeter


def _to_object(point_m: np.ndarray, pose: tuple[float, float, float]) -> np.ndarray:
    """A grasp-plane point in the object frame (the inverse of ``PlanarPose.transform``)."""
    x, z, theta = pose
    c, s = np.cos(theta), np.sin(theta)
    rel = np.asarray(point_m, dtype=float) - np.array([x, z])
    return np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]])


def _arc_position(point: np.ndarray, closed: np.ndarray, seg: np.ndarray, cum: np.ndarray) -> float:
    """Arc length (mm) along the contour of the contour point nearest ``point``."""
    length2 = np.einsum("ij,ij->i", seg, seg)
    t = np.clip(np.einsum("ij,ij->i", point - closed[:-1], seg) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    foot = closed[:-1] + t[:, None] * seg
    i = int(np.argmin(np.einsum("ij,ij->i", foot - point, foot - point)))
    return float(cum[i] + t[i] * np.sqrt(length2[i]))


def _rolled_intervals(arcs: Iterable[float], perimeter: float) -> list[tuple[float, float]]:
    """Arc intervals (start, signed length) between consecutive positions, short ways round."""
    out = []
    arcs = list(arcs)
    for a, b in zip(arcs, arcs[1:]):
        step = (b - a + 0.5 * perimeter) % perimeter - 0.5 * perimeter
        out.append((a, step if abs(step) <= MAX_GAP_MM else 0.0))
    return out


def _union_length(intervals: list[tuple[float, float]], perimeter: float) -> float:
    """Length of the union of arc intervals on a closed curve of length ``perimeter``."""
    pieces = []
    for start, length in intervals:
        lo = (min(start, start + length)) % perimeter
        hi = lo + abs(length)
        if hi > perimeter:
            pieces += [(lo, perimeter), (0.0, hi - perimeter)]
        else:
            pieces.append((lo, hi))
    pieces.sort()
    total, end = 0.0, -1.0
    for lo, hi in pieces:
        if lo > end:
            total += hi - lo
            end = hi
        elif hi > end:
            total += hi - end
            end = hi
    return total
