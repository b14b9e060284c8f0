"""Exact convex decomposition of a simple polygon (Hertel-Mehlhorn).

PyBullet moves only convex shapes dynamically, so a concave contour is cut into convex pieces
whose union is exactly the polygon: triangulate (ear clipping through mapbox-earcut), then
remove every diagonal whose removal keeps both merged corners convex. The result has at most
four times the minimum number of pieces, which is plenty for the contours we extrude.
"""

from __future__ import annotations

import mapbox_earcut
import numpy as np


def convex_pieces(points: np.ndarray) -> list[np.ndarray]:
    """Convex polygons (each (k, 2), counter-clockwise) covering the CCW polygon ``points``."""
    points = np.asarray(points, dtype=float)
    if _is_convex(points, list(range(len(points)))):
        return [points]
    rings = np.array([len(points)], dtype=np.uint32)
    triangles = mapbox_earcut.triangulate_float64(points, rings).reshape(-1, 3)
    pieces = [[int(a), int(b), int(c)] for a, b, c in triangles]
    pieces = [p if _signed_area(points, p) > 0 else p[::-1] for p in pieces]
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                joined = _join(pieces[i], pieces[j])
                if joined is not None and _is_convex(points, joined):
                    pieces[i] = joined
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return [points[p] for p in pieces]


def is_convex(points: np.ndarray) -> bool:
    """Whether the CCW polygon ``points`` turns left (or goes straight) at every vertex."""
    points = np.asarray(points, dtype=float)
    return _is_convex(points, list(range(len(points))))


def _join(a: list[int], b: list[int]) -> list[int] | None:
    """Merge two CCW index polygons along a shared edge (u, v) in a, (v, u) in b, if any."""
    edges_b = {(b[k], b[(k + 1) % len(b)]): k for k in range(len(b))}
    for k in range(len(a)):
        u, v = a[k], a[(k + 1) % len(a)]
        if (v, u) in edges_b:
            m = edges_b[(v, u)]
            # a: ... u | v ...  ;  b: ... v | u ... -> walk a up to u, then b from u round to v.
            tail_b = [b[(m + 1 + t) % len(b)] for t in range(len(b))]  # starts at u, ends at v
            head_a = [a[(k + 1 + t) % len(a)] for t in range(len(a))]  # starts at v, ends at u
            return head_a[:-1] + tail_b[:-1]
    return None


def _signed_area(points: np.ndarray, idx: list[int]) -> float:
    p = points[idx]
    return 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


def _is_convex(points: np.ndarray, idx: list[int], tolerance: float = 1e-9) -> bool:
    p = points[idx]
    d1 = np.roll(p, -1, axis=0) - p
    d2 = np.roll(p, -2, axis=0) - np.roll(p, -1, axis=0)
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    scale = np.linalg.norm(d1, axis=1) * np.linalg.norm(d2, axis=1)
    return bool(np.all(cross >= -tolerance * np.maximum(scale, 1e-30)))
