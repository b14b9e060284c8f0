"""Matching a signature against every model (Section V), then the local comparison.

For each model (and its mirror image: a prism put in the hand upside down shows the mirrored
contour), each contour sample is tried as P1. P2 must lie about the f1 portion's arc length
further along the contour (a window of ``arc_window_mm``), at a chord within
``invariant_tol_mm`` of |P1P2|; both walking directions are tried. The rigid motion taking
P1, P2 there must bring P3 and P4 near the contour (within twice ``point_tol_mm``: a short f1
portion's noise turns the placement) and, once the placement is refined by least squares over
all the reconstructed points, the six invariants must agree within ``invariant_tol_mm`` RMS:
the f2 extremes fit too. That is the distance-invariant test, done for all models at once.

Survivors (the best few placements per model) get the local comparison of the paper: the
model's points between each pair of matched extremes are fitted by a polynomial (degree
``poly_degree``, in the frame of the segment's chord) and the coefficient of determination R^2
of the reconstructed boundary against that curve must reach ``r2_min`` on both portions. The
comparison is local: each portion is first aligned on its own (a rigid least-squares fit to the
model), since the two sides' reconstructions drift apart by up to a millimetre, which the
invariant test has already bounded. A 20 mm arc of a 40 mm circle bows out only 1.2 mm, so
with 0.3 mm of reconstruction noise the right model reaches R^2 ~ 0.6-0.9, while a model with
the same extremes but another curve between them (Fig. 7c) goes far below zero; hence
``r2_min = 0.5``. A portion that is nearly straight (points spread less than
``flat_spread_mm``) has no meaningful R^2; there the test is that its residual RMS stays under
``point_tol_mm / 2``.

Score (0..1, higher is better): ``R2 * exp(-(fit_rms / fit_sigma_mm)^2)``, where R2 is the
worse portion's and fit_rms the RMS distance of all reconstructed points to the model contour
after a least-squares refinement of the placement. The best-scoring candidate is the result;
no candidate means the object is unknown.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from harness.recognition.shapes import resample_closed
from harness.recognition.signature import Signature, invariants_of
from harness.spec import MatchSpec


@dataclass(frozen=True)
class Candidate:
    name: str
    score: float
    r2: float
    fit_rms_mm: float
    invariant_rms_mm: float
    mirrored: bool
    rotation: float  # placement: model point = R(rotation) @ signature point + translation
    translation: np.ndarray

    def place(self, points_mm: np.ndarray) -> np.ndarray:
        """Signature-frame points in the model's frame."""
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        out = points_mm @ np.array([[c, s], [-s, c]]) + self.translation
        return out * np.array([-1.0, 1.0]) if self.mirrored else out

    def unplace(self, model_mm: np.ndarray) -> np.ndarray:
        """The inverse of ``place``: model-frame points in the signature's frame."""
        pts = np.asarray(model_mm, dtype=float)
        pts = pts * np.array([-1.0, 1.0]) if self.mirrored else pts
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        return (pts - self.translation) @ np.array([[c, -s], [s, c]])

    def to_dict(self) -> dict:
        return {"name": self.name, "score": round(self.score, 4), "r2": _rounded(self.r2),
                "fit_rms_mm": round(self.fit_rms_mm, 4), "invariant_rms_mm": _rounded(self.invariant_rms_mm),
                "mirrored": self.mirrored, "rotation": float(self.rotation),
                "translation": [float(v) for v in self.translation]}

    @staticmethod
    def from_dict(data: dict) -> "Candidate":
        nan = float("nan")
        return Candidate(data["name"], data["score"], nan if data["r2"] is None else data["r2"], data.get("fit_rms_mm", 0.0),
                         nan if data.get("invariant_rms_mm") is None else data.get("invariant_rms_mm", 0.0), bool(data.get("mirrored", False)),
                         float(data.get("rotation", 0.0)), np.array(data.get("translation", [0.0, 0.0])))


def _rounded(value: float) -> float | None:
    """Rounded for storage; None for a figure the matcher did not compute (NaN is not JSON)."""
    return None if value != value else round(value, 4)


@dataclass(frozen=True)
class MatchResult:
    recognized: str | None
    candidates: tuple[Candidate, ...]
    models_tested: int


@dataclass
class ModelIndex:
    """Every model's contour resampled every ``spacing_mm``, stacked for vectorised search, with
    a distance grid per model (so "is this point on the contour?" is a look-up) and a k-d tree
    (for the refinement's nearest points). Mirrored copies are extra rows."""

    names: list[str]
    spacing_mm: float
    contours: list[np.ndarray] = field(default_factory=list)  # per row (n_k, 2), CCW, mm
    _xy: np.ndarray | None = None  # (2, rows, n_max) float32, NaN padded: x and y apart, for cheap gathers
    _count: np.ndarray | None = None
    _grids: "DistanceGrids | None" = None
    _trees: list = field(default_factory=list)
    _chords: np.ndarray | None = None  # (MAX_ARC_SAMPLES, rows, starts) uint16, 0.01 mm: |c[i+k] - c[i]|
    _diameter: np.ndarray | None = None  # (rows,)
    _width: np.ndarray | None = None  # (rows,) smallest caliper width

    @classmethod
    def build(cls, models: dict[str, np.ndarray], spacing_mm: float = 1.0) -> "ModelIndex":
        """From name -> contour points (mm)."""
        from scipy.spatial import cKDTree

        names, contours = [], []
        for name, points in models.items():
            pts = np.asarray(points, dtype=float)
            n = max(16, int(round(_perimeter(pts) / spacing_mm)))
            forward = resample_closed(pts, n)
            mirrored = forward[::-1] * np.array([-1.0, 1.0])  # still counter-clockwise
            names += [name, name]
            contours += [forward, mirrored]
        index = cls(names, spacing_mm, contours)
        n_max = max((len(c) for c in contours), default=1)
        stack = np.full((len(contours), n_max, 2), np.nan, dtype=np.float32)
        for k, c in enumerate(contours):
            stack[k, : len(c)] = c
        index._xy = np.ascontiguousarray(stack.transpose(2, 0, 1))
        index._count = np.array([len(c) for c in contours])
        index._grids = DistanceGrids.build(contours)
        index._trees = [cKDTree(c) for c in contours]
        index._chords = _chord_table(stack, index._count)
        # A mirror is an isometry: a row and its mirror share the diameter and the narrowest
        # width (the same to the bit on 1,000 random models and the zoo's), so each is found once.
        forward = contours[0::2]
        index._diameter = np.repeat([_diameter(c) for c in forward], 2)
        index._width = np.repeat([_min_width(c) for c in forward], 2)
        return index

    def samples(self, rows: np.ndarray, i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The x and y (mm, float32) of sample ``i[k]`` of row ``rows[k]``, as two columns."""
        flat = rows * self._xy.shape[2] + i
        return self._xy[0].ravel()[flat], self._xy[1].ravel()[flat]

    def rows_of(self, names) -> np.ndarray:
        """The index rows (each model's and its mirror's) of the models ``names``."""
        return np.flatnonzero([name in names for name in self.names])

    @property
    def models(self) -> int:
        return len(self.contours) // 2


@dataclass
class DistanceGrids:
    """Per row, the distance from each cell of a 1 mm grid to the contour, flattened; stored in
    0.1 mm steps as bytes (capped at 25.5 mm, far beyond any tolerance) to keep look-ups cheap."""

    cell_mm: float
    values: np.ndarray  # uint8, tenths of a millimetre, all rows' grids one after the other
    base: np.ndarray  # (rows,) start of each row's grid in ``values``
    origin: np.ndarray  # (rows, 2) grid origin (mm)
    shape: np.ndarray  # (rows, 2) (nx, ny)

    @classmethod
    def build(cls, contours: list[np.ndarray], cell_mm: float = 1.0, pad_mm: float = 6.0) -> "DistanceGrids":
        from scipy.ndimage import distance_transform_edt

        grids, base, origins, shapes, offset = [], [], [], [], 0
        for c in contours:
            lo = c.min(axis=0) - pad_mm
            nx, ny = (np.ceil((c.max(axis=0) + pad_mm - lo) / cell_mm).astype(int) + 1)
            dense = resample_closed(c, 4 * len(c))
            ij = np.clip(np.rint((dense - lo) / cell_mm).astype(int), 0, [nx - 1, ny - 1])
            occupied = np.ones((nx, ny), dtype=bool)
            occupied[ij[:, 0], ij[:, 1]] = False
            grid = np.minimum(np.rint(distance_transform_edt(occupied, sampling=cell_mm) * 10), 255).astype(np.uint8)
            grids.append(grid.ravel())
            base.append(offset)
            origins.append(lo)
            shapes.append((nx, ny))
            offset += grid.size
        return cls(cell_mm, np.concatenate(grids), np.array(base), np.array(origins), np.array(shapes))

    def at(self, rows: np.ndarray) -> "GridRows":
        """The grids of ``rows`` (one per placement to look up; rows repeat), gathered once."""
        return GridRows(self.cell_mm, self.values, self.base[rows], self.origin[rows, 0], self.origin[rows, 1],
                        self.shape[rows, 0], self.shape[rows, 1])


@dataclass(frozen=True)
class GridRows:
    """``DistanceGrids`` of one row per placement: the invariant filter looks up P3, then P4
    where P3 fits, on the same rows in both walking directions, tens of thousands of
    placements a query; gathering each row's grid once is cheaper than per look-up."""

    cell_mm: float
    values: np.ndarray
    base: np.ndarray
    origin_x: np.ndarray
    origin_y: np.ndarray
    nx: np.ndarray
    ny: np.ndarray

    def distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance (mm, +-0.7 mm) from each point (x[k], y[k]) to the contour of row k.
        Columns, not (k, 2) pairs: whole columns are cheaper to work on."""
        i = np.rint((x - self.origin_x) / self.cell_mm).astype(int)
        j = np.rint((y - self.origin_y) / self.cell_mm).astype(int)
        inside = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
        np.clip(i, 0, self.nx - 1, out=i)
        np.clip(j, 0, self.ny - 1, out=j)
        d = self.values[self.base + i * self.ny + j] * 0.1
        d[~inside] = np.inf
        return d

    def where(self, keep: np.ndarray) -> "GridRows":
        """The placements ``keep`` (a mask or indices) selects, with their rows' grids."""
        return GridRows(self.cell_mm, self.values, self.base[keep], self.origin_x[keep], self.origin_y[keep],
                        self.nx[keep], self.ny[keep])


def match(sig: Signature, index: ModelIndex, spec: MatchSpec | None = None) -> MatchResult:
    spec = spec or MatchSpec()
    if not index.contours:
        return MatchResult(None, (), 0)
    hits = _invariant_hits(sig, index, spec)
    best: dict[str, Candidate] = {}
    for row, i, j in _shortlist(hits, spec, index.names):
        name = index.names[row]
        floor = best[name].score if name in best else -1.0
        candidate = _local_comparison(sig, index, row, i, j, spec, floor)
        if candidate is not None and (candidate.name not in best or candidate.score > best[candidate.name].score):
            best[candidate.name] = candidate
    ranked = tuple(sorted(best.values(), key=lambda c: -c.score))
    recognized = ranked[0].name if ranked else None
    return MatchResult(recognized, ranked, index.models)


#: P1 is tried at every START_STRIDE-th contour sample; the refinement recovers the rest.
START_STRIDE = 2
#: The size gate: a model is searched only where the extremes' distances fit its size (below
#: its diameter, and across the fingers about its narrowest caliper width or above). A coarse,
#: cheap cut, so a loose one, by these two slacks beyond ``invariant_tol_mm``. Two contacts on
#: opposite sides are not a caliper pair when one sits on a rounded corner, below the flat's
#: line: on the zoo a grasp of mesh-731 (a rounded block 52.4 mm across at its narrowest)
#: measured 49.1 mm (0.94 of it) with its points on the contour to 0.14 mm RMS. And at
#: ``--noise high`` the extremes' distances exceeded the true model's diameter by up to 3.7 mm
#: (the 80 mm cylinder read 82.6: a reconstruction's ends are its least sure points). Each time
#: the right model was skipped in every grasp. Looser costs time: at 1,000 models (``harness
#: bench --only match``) these two took a query from 67 to 86 ms.
WIDTH_SLACK = 0.05
DIAMETER_SLACK_MM = 3.0
#: Longest f1 portion the search handles (samples of ``spacing_mm``); the chord table's depth.
MAX_ARC_SAMPLES = 96


def _chord_table(stack: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Chord lengths from every START_STRIDE-th sample to each of the next MAX_ARC_SAMPLES.

    The offset is the first axis, so that a query's window of offsets is one contiguous slice;
    lengths are hundredths of a millimetre in uint16 (compact, and integer arithmetic is fast).
    """
    m, n_max, _ = stack.shape
    starts = np.arange(0, n_max, START_STRIDE)
    table = np.empty((MAX_ARC_SAMPLES, m, len(starts)), dtype=np.uint16)
    rows = np.arange(m)[:, None]
    for k in range(MAX_ARC_SAMPLES):
        j = (starts[None, :] + k + 1) % count[:, None]
        delta = stack[rows, j] - stack[:, starts]
        table[k] = np.nan_to_num(np.rint(100 * np.sqrt(delta[..., 0] ** 2 + delta[..., 1] ** 2)), nan=65535)
    return table


def _min_width(points: np.ndarray) -> float:
    """Smallest caliper width of the convex hull (the narrowest way the object fits a gap)."""
    from scipy.spatial import ConvexHull

    hull = points[ConvexHull(points).vertices]
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.stack([-edges[:, 1], edges[:, 0]], -1) / np.linalg.norm(edges, axis=1)[:, None]
    spans = (hull @ normals.T)
    return float((spans.max(axis=0) - spans.min(axis=0)).min())


def _diameter(points: np.ndarray) -> float:
    """The largest distance between two points (over the convex hull's vertex pairs, in C: the
    pair scan in NumPy was a third of building a 1,000-model index)."""
    from scipy.spatial import ConvexHull
    from scipy.spatial.distance import pdist

    hull = points[ConvexHull(points).vertices]
    return float(np.sqrt(pdist(hull, "sqeuclidean").max()))


#: A finger whose boundary is one point (a sharp corner pressed into the pad pivots there
#: instead of rolling: 13 of 324 zoo grasps with a 320-point hull) gives P1 = P2, and a
#: two-point placement turning a model's chord onto a zero chord is undefined (its NaN turn left
#: NaN placements among the forced ones). Below this chord the filter places nothing.
DEGENERATE_CHORD_MM = 1e-6


def _invariant_hits(sig: Signature, index: ModelIndex, spec: MatchSpec, rows: np.ndarray | None = None,
                    cap_mm: float = np.inf) -> np.ndarray:
    """(k, 4) rows of (error, model row, P1 sample, P2 sample): the placements that pass the
    distance-invariant test (of the index rows ``rows`` only, if given; P3's and P4's misses
    counted at most ``cap_mm`` each, so that with no tolerance even those off the model's
    distance grid rank).

    P2 lies an arc of about ``sig.arc1`` one way or the other from P1: the other way is the same
    search with P1 and P2 swapped, so one table of forward chords serves both."""
    count, h = index._count, index.spacing_mm
    lo = max(1, int(round((sig.arc1 - spec.arc_window_mm) / h)))
    hi = min(MAX_ARC_SAMPLES, int(round((sig.arc1 + spec.arc_window_mm) / h)))
    if lo > hi:
        return np.zeros((0, 4))
    c12 = np.linalg.norm(sig.extremes[1] - sig.extremes[0])
    if c12 < DEGENERATE_CHORD_MM:  # P1 = P2: no direction to turn a model onto (``DEGENERATE_CHORD_MM``)
        return np.zeros((0, 4))
    starts = np.arange(0, index._xy.shape[2], START_STRIDE)
    # the fingers press across the object, so the extremes' cross distances lie below the
    # model's diameter and about its narrowest caliper width or above: models outside that
    # range are skipped (``WIDTH_SLACK``, ``DIAMETER_SLACK_MM``)
    across = sig.invariants[1:5]
    candidates = np.flatnonzero((index._diameter + spec.invariant_tol_mm + DIAMETER_SLACK_MM >= sig.invariants.max())
                                & ((1 - WIDTH_SLACK) * index._width - spec.invariant_tol_mm <= across.max()))
    if rows is not None:
        candidates = candidates[np.isin(candidates, rows)]
    k, e = _best_offset(index._chords[lo - 1:hi], candidates, int(round(100 * c12)))
    e[starts[None, :] >= count[candidates][:, None]] = np.inf
    passed = np.flatnonzero(e < spec.chord_tol_mm)  # flat, as (row, start) pairs would gather slower
    rr, s = np.divmod(passed, e.shape[1])
    r = candidates[rr]
    k = k.ravel()[passed]
    e = e.ravel()[passed]
    first, second = starts[s], (starts[s] + k + lo) % count[r]
    parts = []
    # P1 and P2 may be only ~10 mm apart, so their noise turns the placement: P3 and P4, 70 mm
    # away, can land 2 mm off even for the right model. The strict tests follow the refinement.
    limit = 2 * spec.point_tol_mm + index._grids.cell_mm + _turn_slack(sig, h)
    at_first, at_second = index.samples(r, first), index.samples(r, second)
    cells = index._grids.at(r)  # gathered once: both ways look at the same rows
    for i, j, origin, target in ((first, second, at_first, at_second), (second, first, at_second, at_first)):
        keep, miss = _f2_miss(sig, cells, origin, target, limit, cap_mm)  # P1 at the chord's start, then its end
        parts.append(np.stack([e[keep] + miss, r[keep], i[keep], j[keep]], -1))
    return np.concatenate(parts) if parts else np.zeros((0, 4))


def _best_offset(chords: np.ndarray, candidates: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """Per candidate row and start, the offset (into ``chords``' first axis) whose chord is
    nearest ``target`` (0.01 mm; the first such offset on a tie) and how far it misses (mm). One
    pass per offset rather than an arg-min across the table's first axis: the window is a few
    offsets and the rows x starts plane is large, and the arg-min across it was the index's
    slowest step."""
    best = np.abs(chords[0][candidates].astype(np.int32) - target)
    k = np.zeros(best.shape, dtype=np.intp)
    for offset in range(1, len(chords)):
        err = np.abs(chords[offset][candidates].astype(np.int32) - target)
        better = err < best
        k[better] = offset
        np.minimum(best, err, out=best)
    return k, best * 0.01


def _turn_slack(sig: Signature, spacing_mm: float) -> float:
    """How far P3 or P4 can land off even for the right model because P1 sits on a sample of the
    model only every ``START_STRIDE`` samples: up to half that stride along the contour, which
    turns the two-point placement by that over the P1-P2 chord, at the lever of the farther of
    P3 and P4. Negligible for a long chord; for a short one (a grasp that rolled ~10 mm on a
    sharp end) it is what lets the model be placed at all: a model enrolled from a trial's own
    reconstruction, P1 and P2 9 mm apart and P3 70 mm away, missed by 5.1 mm against 5.0."""
    chord = float(np.linalg.norm(sig.extremes[1] - sig.extremes[0]))
    lever = float(np.max(np.linalg.norm(sig.extremes[2:] - sig.extremes[0], axis=1)))
    return 0.5 * START_STRIDE * spacing_mm * lever / max(chord, spacing_mm)


def _f2_miss(sig, cells: "GridRows", origin, target, limit: float, cap_mm: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Which placements (P1 -> ``origin``, P2 -> ``target``: x and y columns of model samples,
    one per placement, on the rows of ``cells``) put P3 and P4 within ``limit`` of the contour,
    and by how much they miss (sum, mm). P4 is only looked at where P3 fits."""
    a = sig.extremes[1] - sig.extremes[0]
    ox, oy = origin
    bx, by = target[0] - ox, target[1] - oy
    norms = np.hypot(bx, by) * np.hypot(a[0], a[1])  # the turn taking a onto b, without trig
    c = (a[0] * bx + a[1] * by) / norms
    s = (a[0] * by - a[1] * bx) / norms
    n = len(ox)
    keep = np.arange(n)
    miss = np.zeros(n)
    for p in sig.extremes[2:]:
        rel = p - sig.extremes[0]
        d = cells.distance(ox + (c * rel[0] - s * rel[1]), oy + (s * rel[0] + c * rel[1]))
        if cap_mm < np.inf:
            np.minimum(d, cap_mm, out=d)
        fits = d < limit
        keep, miss = keep[fits], miss[fits] + d[fits]
        cells, c, s, ox, oy = cells.where(fits), c[fits], s[fits], ox[fits], oy[fits]
    mask = np.zeros(n, dtype=bool)
    mask[keep] = True
    return mask, miss


def _shortlist(hits: np.ndarray, spec: MatchSpec, names: list[str]) -> list[tuple[int, int, int]]:
    """The best placements by invariant error: a few per model row (spread apart), for the rows
    of the ``shortlist_models`` models (a model and its mirror are two rows) whose best placement
    is within ``shortlist_margin_mm`` of the best of all (the local comparison is the costly part)."""
    if len(hits) == 0:
        return []
    row_of = hits[:, 1].astype(int)
    present = np.flatnonzero(np.bincount(row_of) > 0)
    best = np.full(present[-1] + 1, np.inf)
    np.minimum.at(best, row_of, hits[:, 0])  # each row's best placement, without sorting every hit
    best = best[present]
    ranked = np.argsort(best, kind="stable")  # ties: the lower row first
    chosen_rows = present[ranked][best[ranked] <= best.min() + spec.shortlist_margin_mm]
    models = list(dict.fromkeys(names[int(row)] for row in chosen_rows))  # in the rows' order
    keep = set(models[: spec.shortlist_models])
    kept_rows = [int(r) for r in chosen_rows if names[int(r)] in keep]
    hits = hits[np.isin(row_of, kept_rows)]
    hits = hits[np.argsort(hits[:, 0], kind="stable")]  # best first; ties in the order found
    out = []
    for row in kept_rows:
        picked: list[int] = []
        for _, _, i, j in hits[hits[:, 1] == row]:
            if all(abs(i - other) > 3 for other in picked):
                picked.append(i)
                out.append((int(row), int(i), int(j)))
            if len(picked) == spec.placements_per_model:
                break
    return out


def _local_comparison(sig: Signature, index: ModelIndex, row: int, i: int, j: int, spec: MatchSpec,
                      floor: float = -1.0) -> Candidate | None:
    """The candidate this placement gives, or None. ``floor``: the score this model already has
    from another placement; since R^2 <= 1 bounds the score by exp(-(fit/sigma)^2), a placement
    that cannot beat it skips the costly R^2 (the result is the same, only found faster)."""
    contour, tree = index.contours[row], index._trees[row]
    rotation, translation = _two_point_transform(sig.extremes[0], sig.extremes[1], contour[i], contour[j])
    points = np.vstack([sig.curve1, sig.curve2])
    rotation, translation = _refine(points, tree, rotation, translation)
    placed = _apply(points, rotation, translation)
    fit = np.sqrt(np.mean(tree.query(placed)[0] ** 2))
    if fit > spec.point_tol_mm or np.exp(-((fit / spec.fit_sigma_mm) ** 2)) <= floor:
        return None
    ext = _apply(sig.extremes, rotation, translation)
    model_ext = contour[tree.query(ext)[1]]
    inv = float(np.sqrt(np.mean((invariants_of(model_ext) - sig.invariants) ** 2)))
    if inv > spec.invariant_tol_mm:  # cheap, so before the R^2 of both portions
        return None
    r2 = 1.0
    for portion in (sig.curve1, sig.curve2):  # the worse portion's R^2; the first failure ends it
        r2 = min(r2, _portion_r2(portion, contour, tree, rotation, translation, spec))
        if r2 < spec.r2_min:
            return None
    score = float(r2 * np.exp(-((fit / spec.fit_sigma_mm) ** 2)))
    mirrored = row % 2 == 1
    return Candidate(index.names[row], score, float(r2), float(fit), inv, mirrored, rotation, translation)


def _portion_r2(points: np.ndarray, contour: np.ndarray, tree, rotation: float, translation: np.ndarray,
                spec: MatchSpec) -> float:
    """R^2 of a portion against a polynomial through the model's points between its ends,
    after the portion's own rigid alignment starting from the common placement."""
    placed = _apply(points, *_refine(points, tree, rotation, translation))
    start, end = int(tree.query(placed[0])[1]), int(tree.query(placed[-1])[1])
    segment = _contour_between(contour, start, end, placed)
    chord = segment[-1] - segment[0]
    length = np.linalg.norm(chord)
    if length < 1e-9 or len(segment) < spec.poly_degree + 2:
        return 0.0
    ex = chord / length
    ey = np.array([-ex[1], ex[0]])
    local = lambda p: np.stack([(p - segment[0]) @ ex, (p - segment[0]) @ ey], -1)  # noqa: E731
    model_local, rec_local = local(segment), local(placed)
    degree = min(spec.poly_degree, len(segment) - 2)
    coeffs = np.polyfit(model_local[:, 0], model_local[:, 1], degree)
    residual = rec_local[:, 1] - np.polyval(coeffs, rec_local[:, 0])
    spread = rec_local[:, 1] - rec_local[:, 1].mean()
    ss_res, ss_tot = float(residual @ residual), float(spread @ spread)
    if np.sqrt(ss_tot / len(spread)) < spec.flat_spread_mm:
        return 1.0 if np.sqrt(ss_res / len(residual)) < spec.point_tol_mm / 2 else 0.0
    return 1.0 - ss_res / ss_tot


def _contour_between(contour: np.ndarray, start: int, end: int, placed: np.ndarray) -> np.ndarray:
    """The shorter way round from ``start`` to ``end`` that passes near the placed portion."""
    n = len(contour)
    forward = contour[np.arange(start, start + ((end - start) % n) + 1) % n]
    backward = contour[np.arange(start, start - ((start - end) % n) - 1, -1) % n]
    middle = placed[len(placed) // 2]
    pick = lambda seg: np.min(np.linalg.norm(seg - middle, axis=1))  # noqa: E731
    return forward if pick(forward) <= pick(backward) else backward


def _two_point_transform(a0, a1, b0, b1) -> tuple[float, np.ndarray]:
    angle = np.arctan2(*(b1 - b0)[::-1]) - np.arctan2(*(a1 - a0)[::-1])
    c, s = np.cos(angle), np.sin(angle)
    translation = b0 - np.array([c * a0[0] - s * a0[1], s * a0[0] + c * a0[1]])
    return float(angle), translation


def _apply(points: np.ndarray, rotation: float, translation: np.ndarray) -> np.ndarray:
    c, s = np.cos(rotation), np.sin(rotation)
    return points @ np.array([[c, s], [-s, c]]) + translation


def _refine(points, tree, rotation, translation, iterations: int = 5):
    """A few iterations of point-to-contour ICP (closed-form 2-D Procrustes) on a k-d tree,
    stopping early once the nearest points no longer change."""
    previous = None
    for _ in range(iterations):
        placed = _apply(points, rotation, translation)
        nearest = tree.query(placed)[1]
        if previous is not None and np.array_equal(nearest, previous):
            break
        previous = nearest
        targets = tree.data[nearest]
        pc, tc = points.mean(axis=0), targets.mean(axis=0)
        h = (points - pc).T @ (targets - tc)
        rotation = float(np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1]))
        c, s = np.cos(rotation), np.sin(rotation)
        translation = tc - np.array([c * pc[0] - s * pc[1], s * pc[0] + c * pc[1]])
    return rotation, translation


def _perimeter(points: np.ndarray) -> float:
    closed = np.vstack([points, points[:1]])
    return float(np.linalg.norm(np.diff(closed, axis=0), axis=1).sum())
