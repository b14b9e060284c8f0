"""Closed 2-D contours (x, y in mm): the built-in shapes and the checks every contour passes.

An object in this harness is a contour extruded to a prism; the contour is what the fingers
roll on and what recognition reconstructs. Contours are stored counter-clockwise, without the
closing point repeated, centred on their area centroid.

Our reading of the paper's Table II:
- cylinder: a circle of radius ``r`` (40 mm);
- ellipse: semi-axes ``a`` (37 mm, along x) and ``b`` (20 mm);
- object-1: two circles of radii ``r1`` (45 mm) and ``r2`` (20 mm) whose centres are ``c`` mm
  apart on the x axis, joined by their two common outer tangents (the convex "egg" the paper's
  Fig. 9 suggests). The paper gives no centre distance; we use ``c = 40`` mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from shapely.geometry import LinearRing, Polygon
from shapely.validation import explain_validity

from harness.errors import ObjectError

#: Samples per built-in contour; arcs are resampled evenly, so this is also the resolution.
DEFAULT_POINTS = 512


@dataclass(frozen=True)
class Contour:
    """A closed, simple, counter-clockwise polygon in mm, centred on its centroid."""

    points: np.ndarray  # (N, 2), not repeating the first point

    @property
    def closed(self) -> np.ndarray:
        return np.vstack([self.points, self.points[:1]])

    @property
    def perimeter(self) -> float:
        return float(np.linalg.norm(np.diff(self.closed, axis=0), axis=1).sum())

    @property
    def area(self) -> float:
        return float(Polygon(self.points).area)

    @property
    def polygon(self) -> Polygon:
        return Polygon(self.points)

    def is_convex(self, tolerance_mm: float = 1e-6) -> bool:
        hull = self.polygon.convex_hull
        return hull.area - self.area <= tolerance_mm * self.perimeter

    def resampled(self, spacing_mm: float) -> np.ndarray:
        """Points evenly spaced along the perimeter (about ``spacing_mm`` apart)."""
        n = max(8, int(round(self.perimeter / spacing_mm)))
        return resample_closed(self.points, n)

    def rotated(self, angle_rad: float) -> np.ndarray:
        c, s = np.cos(angle_rad), np.sin(angle_rad)
        return self.points @ np.array([[c, s], [-s, c]])


def resample_closed(points: np.ndarray, n: int) -> np.ndarray:
    """``n`` points evenly spaced by arc length along the closed polygon ``points``."""
    closed = np.vstack([points, points[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], n, endpoint=False)
    return np.stack([np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])], -1)


#: Two points this close (mm, each coordinate, absolute: a contour far from the origin is as
#: closed as one at it) are the same point.
CLOSE_TOL_MM = 1e-6
#: The most points a contour may have: PyBullet fails to build the exact mesh of a 100,000-point
#: prism (30,000 worked), so a finer outline is refused with a clear error.
MAX_POINTS = 20_000


def make_contour(points: np.ndarray, name: str = "contour") -> Contour:
    """Check and normalise raw points into a ``Contour`` (or raise ``ObjectError``).

    A contour is closed when its last point repeats the first (within ``CLOSE_TOL_MM``), or
    when the gap from the last point back to the first is no longer than the longest other segment; an open polyline is
    refused rather than silently closed. It must be simple (no self-intersection) and enclose
    an area.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ObjectError(f"{name}: a contour needs (x, y) pairs, got shape {pts.shape}")
    if len(pts) > MAX_POINTS:
        raise ObjectError(f"{name}: {len(pts):,} points; a contour may have at most {MAX_POINTS:,} "
                          "(the simulator cannot build a finer prism); resample it")
    if not np.all(np.isfinite(pts)):
        raise ObjectError(f"{name}: contour has non-finite coordinates")
    closed = len(pts) >= 2 and bool(np.all(np.abs(pts[0] - pts[-1]) <= CLOSE_TOL_MM))
    if closed:  # the first point repeated: closed as written, whatever its closing edge's length
        pts = pts[:-1]
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9
    pts = pts[keep]
    if len(pts) < 3:
        raise ObjectError(f"{name}: a contour needs at least 3 distinct points, got {len(pts)}")
    segments = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    gap = float(np.linalg.norm(pts[-1] - pts[0]))
    if not closed and len(pts) > 3 and gap > segments.max() * (1.0 + 1e-9):
        raise ObjectError(
            f"{name}: contour is not closed: {gap:.3g} mm from the last point back to the first "
            f"(longest segment {segments.max():.3g} mm); repeat the first point at the end to close it"
        )
    ring = LinearRing(pts)
    if not ring.is_simple:
        reason = explain_validity(Polygon(pts))
        at = f" ({reason})" if reason.startswith("Self-intersection") else ""
        raise ObjectError(f"{name}: contour intersects itself{at}")
    poly = Polygon(pts)
    if poly.area < 1.0:
        raise ObjectError(f"{name}: contour encloses {poly.area:.3g} mm^2; an object needs an area")
    if not ring.is_ccw:
        pts = pts[::-1]
    centroid = np.array(poly.centroid.coords[0])
    return Contour(pts - centroid)


# --- built-in shapes ---------------------------------------------------------------------------

def cylinder(r: float = 40.0, points: int = DEFAULT_POINTS) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, points, endpoint=False)
    return np.stack([r * np.cos(t), r * np.sin(t)], -1)


def ellipse(a: float = 37.0, b: float = 20.0, points: int = DEFAULT_POINTS) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, 4 * points, endpoint=False)
    return resample_closed(np.stack([a * np.cos(t), b * np.sin(t)], -1), points)


def object1(r1: float = 45.0, r2: float = 20.0, c: float = 40.0, points: int = DEFAULT_POINTS) -> np.ndarray:
    """Two circles (radii r1, r2, centres c apart) joined by their outer common tangents."""
    if c <= abs(r1 - r2):
        raise ObjectError("object-1: one circle lies inside the other; increase c")
    # Tangent points sit at polar angle +-beta from the line of centres on both circles.
    beta = np.arccos((r1 - r2) / c)
    big = np.linspace(beta, 2 * np.pi - beta, 2048)
    small = np.linspace(-beta, beta, 2048)
    outline = np.vstack([
        np.stack([-c / 2 + r1 * np.cos(big), r1 * np.sin(big)], -1),
        np.stack([c / 2 + r2 * np.cos(small), r2 * np.sin(small)], -1),
    ])
    return resample_closed(outline, points)


def rounded_rect(w: float = 70.0, h: float = 45.0, r: float = 10.0, points: int = DEFAULT_POINTS) -> np.ndarray:
    if not 0 < r <= min(w, h) / 2:
        raise ObjectError("rounded-rect: need 0 < r <= min(w, h) / 2")
    centres = [(w / 2 - r, h / 2 - r), (-w / 2 + r, h / 2 - r), (-w / 2 + r, -h / 2 + r), (w / 2 - r, -h / 2 + r)]
    arcs = []
    for k, (cx, cy) in enumerate(centres):
        t = np.linspace(k * np.pi / 2, (k + 1) * np.pi / 2, 512)
        arcs.append(np.stack([cx + r * np.cos(t), cy + r * np.sin(t)], -1))
    return resample_closed(np.vstack(arcs), points)


def polygon(n: int = 6, r: float = 40.0, fillet: float = 6.0, points: int = DEFAULT_POINTS) -> np.ndarray:
    """A regular n-gon of circumradius r with corners rounded by ``fillet`` mm."""
    n = int(n)
    if n < 3:
        raise ObjectError("polygon: n must be at least 3")
    inradius = r * np.cos(np.pi / n)
    if fillet >= inradius:
        raise ObjectError(f"polygon: fillet must be below the inradius r cos(pi/n) = {inradius:.3g} mm")
    corners = np.stack([r * np.cos(2 * np.pi * np.arange(n) / n), r * np.sin(2 * np.pi * np.arange(n) / n)], -1)
    rounded = Polygon(corners).buffer(-fillet, join_style="mitre").buffer(fillet, quad_segs=64) if fillet > 0 else Polygon(corners)
    return resample_closed(np.array(rounded.exterior.coords)[:-1], points)


def superellipse(a: float = 38.0, b: float = 30.0, n: float = 4.0, points: int = DEFAULT_POINTS) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, 4 * points, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    x = a * np.sign(c) * np.abs(c) ** (2.0 / n)
    y = b * np.sign(s) * np.abs(s) ** (2.0 / n)
    return resample_closed(np.stack([x, y], -1), points)


def bean(r: float = 38.0, dent: float = 0.18, points: int = DEFAULT_POINTS) -> np.ndarray:
    """A concave kidney: a circle with one side pushed in by ``dent`` of its radius."""
    t = np.linspace(0, 2 * np.pi, 4 * points, endpoint=False)
    rho = r * (1.0 - dent * np.exp(-((np.angle(np.exp(1j * (t - np.pi / 2)))) ** 2) / 0.35))
    return resample_closed(np.stack([rho * np.cos(t), rho * np.sin(t)], -1), points)


@dataclass(frozen=True)
class ShapeKind:
    """A parametric family: its builder and the parameters it takes (with defaults)."""

    name: str
    build: Callable[..., np.ndarray]
    defaults: dict[str, float]
    summary: str


SHAPES: dict[str, ShapeKind] = {
    kind.name: kind
    for kind in (
        ShapeKind("cylinder", cylinder, {"r": 40.0}, "circle of radius r"),
        ShapeKind("ellipse", ellipse, {"a": 37.0, "b": 20.0}, "ellipse with semi-axes a (x) and b (y)"),
        ShapeKind("object-1", object1, {"r1": 45.0, "r2": 20.0, "c": 40.0},
                  "circles r1, r2 with centres c apart joined by common tangents"),
        ShapeKind("rounded-rect", rounded_rect, {"w": 70.0, "h": 45.0, "r": 10.0}, "w x h rectangle, corner radius r"),
        ShapeKind("polygon", polygon, {"n": 6.0, "r": 40.0, "fillet": 6.0}, "regular n-gon, circumradius r, filleted"),
        ShapeKind("superellipse", superellipse, {"a": 38.0, "b": 30.0, "n": 4.0}, "|x/a|^n + |y/b|^n = 1"),
        ShapeKind("bean", bean, {"r": 38.0, "dent": 0.18}, "concave kidney: circle r with a dent"),
    )
}


#: The largest length a shape parameter may have (mm): the SDH2 spans a few hundred mm at most,
#: and beyond this the outline's arithmetic overflows.
MAX_SIZE_MM = 1000.0
#: The widest contour enrolled or grasped (mm): wider than any built-in shape (object-1 at its
#: largest parameters spans about 3,000 mm). A contour in micrometres read as millimetres is far
#: wider; enrolled at 1e9 mm one broke every later recognition on its database (arrays past
#: memory).
MAX_EXTENT_MM = 4 * MAX_SIZE_MM


def check_extent(points: np.ndarray, name: str) -> None:
    """An ``ObjectError`` for a contour wider than ``MAX_EXTENT_MM``. Checked where contours come
    in (enrolment, a contour file's trial) and where the index is built, not on every contour
    made: a model an older harness stored stays listable and forgettable."""
    extent = float(np.ptp(points, axis=0).max()) if len(points) else 0.0
    if extent > MAX_EXTENT_MM:
        raise ObjectError(f"{name}: contour is {extent:.4g} mm across; at most {MAX_EXTENT_MM:g} mm (the SDH2 "
                          "holds objects up to ~140 mm): check its units are mm")


#: Parameters that are not lengths, with their ranges (the polygon's corners, the bean's dent as
#: a fraction of its radius, the superellipse's exponent).
PARAM_RANGES = {"n": (0.0, 64.0), "dent": (0.0, 0.9)}
#: Parameters that count something, with their least value: a polygon's corners (3.5 used to
#: become a triangle silently).
WHOLE_PARAMS = {("polygon", "n"): 3}


def build_shape(kind: str, params: dict[str, float] | None = None) -> tuple[Contour, dict[str, float]]:
    """The contour of a built-in family with ``params`` over its defaults; returns both."""
    if kind not in SHAPES:
        raise ObjectError(f"unknown shape {kind!r}; known shapes: {', '.join(SHAPES)}")
    family = SHAPES[kind]
    params = dict(params or {})
    unknown = sorted(set(params) - set(family.defaults))
    if unknown:
        raise ObjectError(f"shape {kind} has no parameter {unknown[0]!r}; it takes {', '.join(family.defaults)}")
    resolved = {**family.defaults, **{k: float(v) for k, v in params.items()}}
    for key, value in resolved.items():
        if not np.isfinite(value) or (value <= 0 and key not in ("dent",)):
            raise ObjectError(f"shape {kind}: parameter {key} must be a positive number, got {value}")
        low, high = PARAM_RANGES.get(key, (0.0, MAX_SIZE_MM))
        if not low <= value <= high:
            raise ObjectError(f"shape {kind}: parameter {key} must be within {low:g}..{high:g}, got {value:g}")
        least = WHOLE_PARAMS.get((kind, key))
        if least is not None and (value != round(value) or value < least):
            raise ObjectError(f"shape {kind}: parameter {key} must be a whole number of at least {least}, got {value:g}")
    return make_contour(family.build(**resolved), kind), resolved
