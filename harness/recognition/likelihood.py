"""The likelihood of a grasp's reconstructed points under each model: best placement, then
Student-t residuals scaled per point.

Placements come from the paper's distance-invariant index (``match._invariant_hits``: P1/P2 on
the f1 chord, P3/P4 near the contour), a few per model and mirror. Each is refined by
iteratively reweighted point-to-contour ICP: the targets are the feet of the points on the
model polyline (not its nearest vertices, which sit up to half the 1 mm spacing aside and would
bias every residual), weighted by the Student-t weights so that a few bad points do not pull
the placement. The residual of a point is its distance to the placed contour divided by its
scale (``uncertainty.point_scales``).

The reconstruction's errors are smooth along the boundary (a drift, not white noise), so its
0.5 mm bins are not independent: the log-likelihood is the sum over points divided by
``MatchSpec.points_per_dof`` (how many bins one independent observation spans). That is the
tempering that keeps the posterior calibrated instead of certain; it is measured on the zoo.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.special import gammaln

from harness.recognition.match import ModelIndex, _apply, _invariant_hits, _shortlist, _two_point_transform
from harness.recognition.normals import MeasuredNormals
from harness.recognition.signature import Signature
from harness.spec import MatchSpec


@dataclass(frozen=True)
class Placement:
    """One model's best placement for one grasp, and how the points sit there."""

    name: str
    row: int  # the index row (a model and its mirror are two rows)
    rotation: float  # model point = R(rotation) @ signature point + translation (as ``Candidate``)
    translation: np.ndarray
    z1: np.ndarray  # standardised residuals of curve1's points (distance / scale)
    z2: np.ndarray
    log_likelihood: float  # tempered, see the module note
    fit_rms_mm: float
    a1: np.ndarray | None = None  # standardised normal-angle residuals (angle / sigma_normal_deg)
    a2: np.ndarray | None = None

    @property
    def mirrored(self) -> bool:
        return self.row % 2 == 1

def student_t_logpdf(z: np.ndarray, nu: float) -> np.ndarray:
    """log density of the standard Student-t with ``nu`` degrees of freedom."""
    return (gammaln((nu + 1) / 2) - gammaln(nu / 2) - 0.5 * np.log(nu * np.pi)
            - (nu + 1) / 2 * np.log1p(z * z / nu))


def tempered_log_likelihood(z: np.ndarray, spec: MatchSpec) -> float:
    """Sum of the points' t log-densities (of distance / scale), divided by ``points_per_dof``."""
    return float(np.sum(student_t_logpdf(z, spec.t_dof)) / spec.points_per_dof)


def best_placements(sig: Signature, scales: tuple[np.ndarray, np.ndarray], index: ModelIndex,
                    spec: MatchSpec, normals: MeasuredNormals | None = None,
                    only: frozenset[str] | None = None, hits: np.ndarray | None = None) -> dict[str, Placement]:
    """Per model name, its highest-likelihood placement among the invariant index's candidates.
    ``normals``: the measured outward normals of curve1 and curve2 and their scales
    (``normals.object_normals``); each point's normal, against the model's where the point
    lands, is evidence too.

    ``only``: a second look at these models alone (``probabilistic.decide``), with the filter's
    tolerances ``SECOND_LOOK_WIDEN`` times wider and no shortlist cap: a model that another grasp
    of the object placed well deserves its best placement here too, not the penalty for one the
    filter dropped (on the zoo the filter missed the right model in 20 of 249 grasps, 15 of them
    grasps of 9-19 points, whose extremes are the least sure). ``hits``: this grasp's
    ``wide_hits``, when the caller has them already."""
    if not index.contours:
        return {}
    sigma = np.concatenate(scales)
    if only is None:
        hits = _invariant_hits(sig, index, _filter_spec(spec, sigma))
    elif hits is None:
        hits = wide_hits(sig, scales, index, spec)
    shortlist_spec = _wide(spec)
    if only is not None:
        hits = hits[np.isin(hits[:, 1].astype(int), index.rows_of(only))] if len(hits) else hits
        shortlist_spec = replace(shortlist_spec, shortlist_models=max(len(only), 1), shortlist_margin_mm=np.inf)
    best: dict[str, Placement] = {}
    for row, i, j in _shortlist(hits, shortlist_spec, index.names):
        contour = index.contours[row]
        start = _two_point_transform(sig.extremes[0], sig.extremes[1], contour[i], contour[j])
        placed = _placed(sig, sigma, normals, index, row, start, spec)
        if placed.name not in best or placed.log_likelihood > best[placed.name].log_likelihood:
            best[placed.name] = placed
    return best


def wide_hits(sig: Signature, scales: tuple[np.ndarray, np.ndarray], index: ModelIndex, spec: MatchSpec) -> np.ndarray:
    """The invariant index's candidates (all rows) with its tolerances ``SECOND_LOOK_WIDEN``
    times wider: what a second look (``best_placements(only=...)``, ``placement_near``) starts
    from. They depend on the grasp alone, so one call serves every model looked at again."""
    return _invariant_hits(sig, index, _widened(_filter_spec(spec, np.concatenate(scales)), SECOND_LOOK_WIDEN))


def forced_hits(sig: Signature, scales: tuple[np.ndarray, np.ndarray], index: ModelIndex, spec: MatchSpec,
                names: frozenset[str]) -> np.ndarray:
    """The invariant index's candidates for the models ``names`` with no tolerance on the
    extremes' distances (the arc window stays): every P1 start with its best P2, ranked by how
    far the chord and P3, P4 miss. For a model even the second look could not place, so that its
    best placement, however poor, says how badly it fits this grasp (``probabilistic.second_look``)."""
    loose = replace(_filter_spec(spec, np.concatenate(scales)), chord_tol_mm=np.inf, point_tol_mm=np.inf,
                    invariant_tol_mm=np.inf)
    return _invariant_hits(sig, index, loose, index.rows_of(names), cap_mm=FORCED_MISS_CAP_MM)


#: A forced placement's P3 or P4 off the model's distance grid counts as this far off.
FORCED_MISS_CAP_MM = 100.0


def placement_near(sig: Signature, scales: tuple[np.ndarray, np.ndarray], index: ModelIndex, spec: MatchSpec,
                   normals: MeasuredNormals | None, row: int, rotation: float,
                   tolerance: float, also: Placement | None = None, hits: np.ndarray | None = None) -> Placement | None:
    """The best placement of index row ``row`` whose rotation is within ``tolerance`` (rad) of
    ``rotation``, or None: the index's candidates for that row (``wide_hits``; pass them as
    ``hits`` when placing several models on one grasp) that start within the window, and
    ``also`` (the grasp's own placement) if it lies there, each refined by ICP and kept only if
    it stays in the window."""
    sigma = np.concatenate(scales)
    hits = wide_hits(sig, scales, index, spec) if hits is None else hits
    hits = hits[hits[:, 1].astype(int) == row] if len(hits) else hits
    contour = index.contours[row]
    starts = [] if also is None or also.row != row else [(also.rotation, np.asarray(also.translation))]
    for _, _, i, j in hits[np.argsort(hits[:, 0], kind="stable")] if len(hits) else ():
        if len(starts) > NEAR_STARTS:
            break
        start = _two_point_transform(sig.extremes[0], sig.extremes[1], contour[int(i)], contour[int(j)])
        if abs(_wrap(start[0] - rotation)) < tolerance:
            starts.append(start)
    best = None
    for start in starts:
        if abs(_wrap(start[0] - rotation)) >= tolerance:
            continue
        placed = _placed(sig, sigma, normals, index, row, start, spec)
        if abs(_wrap(placed.rotation - rotation)) < tolerance and (best is None or placed.log_likelihood > best.log_likelihood):
            best = placed
    return best


#: How many of the index's candidates ``placement_near`` refines (best invariant error first).
NEAR_STARTS = 4


def _wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def _placed(sig: Signature, sigma: np.ndarray, normals, index: ModelIndex, row: int, start, spec: MatchSpec) -> Placement:
    """The placement ICP reaches from ``start`` (rotation, translation) on index row ``row``,
    with its residuals and tempered log-likelihood."""
    points = np.vstack([sig.curve1, sig.curve2])
    n1 = len(sig.curve1)
    rotation, translation, dist, tangent = _robust_icp(points, sigma, index.contours[row], index._trees[row], *start, spec)
    z = dist / sigma
    loglik = tempered_log_likelihood(z, spec)
    angles = None
    if normals is not None:
        measured, scale_deg = normals.stacked()
        angles = _normal_angles(measured, tangent, rotation) / scale_deg
        loglik += spec.normal_weight * tempered_log_likelihood(angles, spec)
    return Placement(index.names[row], row, rotation, translation, z[:n1], z[n1:], loglik, float(np.sqrt(np.mean(dist ** 2))),
                     None if angles is None else angles[:n1], None if angles is None else angles[n1:])


def _normal_angles(measured: np.ndarray, tangent: np.ndarray, rotation: float) -> np.ndarray:
    """Angle (deg) between each measured normal, turned by the placement, and the model's
    outward normal where the point lands (the contour runs counter-clockwise)."""
    c, s = np.cos(rotation), np.sin(rotation)
    turned = measured @ np.array([[c, s], [-s, c]])
    model = np.stack([tangent[:, 1], -tangent[:, 0]], -1)
    cross = turned[:, 0] * model[:, 1] - turned[:, 1] * model[:, 0]
    return np.degrees(np.arctan2(cross, np.sum(turned * model, axis=1)))


#: How much wider the filter looks in a second look (``best_placements(only=...)``).
SECOND_LOOK_WIDEN = 2.0


def _filter_spec(spec: MatchSpec, sigma: np.ndarray) -> MatchSpec:
    """The invariant filter's tolerances widened in proportion to how uncertain this
    reconstruction is (its median point scale over ``filter_sigma_mm``, at most
    ``filter_widen_max`` times): at high tactile noise the extremes are millimetres off, and a
    filter tuned for 0.3 mm would drop the right model before its likelihood is looked at."""
    factor = float(np.clip(np.median(sigma) / spec.filter_sigma_mm, 1.0, spec.filter_widen_max))
    return spec if factor == 1.0 else _widened(spec, factor)


def _widened(spec: MatchSpec, factor: float) -> MatchSpec:
    return replace(spec, chord_tol_mm=spec.chord_tol_mm * factor, point_tol_mm=spec.point_tol_mm * factor,
                   invariant_tol_mm=spec.invariant_tol_mm * factor, arc_window_mm=spec.arc_window_mm * factor)


def _wide(spec: MatchSpec) -> MatchSpec:
    """The shortlist the probabilistic matcher scores: more models and placements than the
    paper's (the likelihood, not the invariant error, should choose among near ties)."""
    return replace(spec, shortlist_models=spec.prob_shortlist_models, shortlist_margin_mm=spec.prob_shortlist_margin_mm,
                   placements_per_model=spec.prob_placements_per_model)


def distance_to_contour(points: np.ndarray, contour: np.ndarray, tree, tangent: bool = True
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Distance of each point to the closed polyline ``contour``, the foot of it there and the
    unit direction of the segment it lands on (None unless ``tangent``: the ICP iterations need
    only the feet), looking at the two segments beside the nearest vertex (both at once: this
    runs in every ICP iteration of every placement)."""
    n = len(contour)
    nearest = tree.query(points)[1]
    a = contour[nearest]
    ab = contour[np.stack([(nearest - 1) % n, (nearest + 1) % n])] - a  # (2, k, 2): before, after
    length2 = np.maximum(np.einsum("skd,skd->sk", ab, ab), 1e-12)
    t = np.clip(np.einsum("kd,skd->sk", points - a, ab) / length2, 0.0, 1.0)
    foot = a + t[..., None] * ab
    gap = points - foot
    d = np.sqrt(np.einsum("skd,skd->sk", gap, gap))
    after = (d[1] < d[0]).astype(int)  # a tie goes to the segment before the vertex
    k = np.arange(len(points))
    if not tangent:
        return d[after, k], foot[after, k], None
    along = ab[after, k] / np.sqrt(length2[after, k])[:, None] * np.where(after == 1, 1.0, -1.0)[:, None]
    return d[after, k], foot[after, k], along  # ``along``: the way the contour runs


def _robust_icp(points, sigma, contour, tree, rotation, translation, spec: MatchSpec, iterations: int = 6):
    """Student-t-weighted point-to-contour ICP (closed-form weighted 2-D Procrustes per step)."""
    nu = spec.t_dof
    for _ in range(iterations):
        placed = _apply(points, rotation, translation)
        dist, feet, _ = distance_to_contour(placed, contour, tree, tangent=False)
        z = dist / sigma
        w = (nu + 1) / (nu + z * z) / sigma ** 2
        w = w / w.sum()
        pc, tc = w @ points, w @ feet
        h = (points - pc).T @ ((feet - tc) * w[:, None])
        new_rotation = float(np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1]))
        c, s = np.cos(new_rotation), np.sin(new_rotation)
        new_translation = tc - np.array([c * pc[0] - s * pc[1], s * pc[0] + c * pc[1]])
        settled = abs(new_rotation - rotation) < 1e-5 and np.linalg.norm(new_translation - translation) < 1e-4
        rotation, translation = new_rotation, new_translation
        if settled:
            break
    dist, _, tangent = distance_to_contour(_apply(points, rotation, translation), contour, tree)
    return rotation, translation, dist, tangent
