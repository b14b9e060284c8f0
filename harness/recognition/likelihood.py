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

from harness.recognition.contour_stack import ContourStack
from harness.recognition.match import ModelIndex, _invariant_hits, _shortlist, _two_point_transform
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


def tempered_log_likelihood(z: np.ndarray, spec: MatchSpec) -> np.ndarray | float:
    """Sum of the points' t log-densities (of distance / scale) along the last axis, divided by
    ``points_per_dof``: a float for one placement's residuals (k,), one per row for (P, k)."""
    total = np.sum(student_t_logpdf(z, spec.t_dof), axis=-1) / spec.points_per_dof
    return float(total) if np.ndim(total) == 0 else total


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
    chosen = _shortlist(hits, shortlist_spec, index.names)
    starts = [_two_point_transform(sig.extremes[0], sig.extremes[1], index.contours[row][i], index.contours[row][j])
              for row, i, j in chosen]
    best: dict[str, Placement] = {}
    for placed in _placed_many(sig, sigma, normals, index, [row for row, _, _ in chosen], starts, spec):
        if beats(placed, best.get(placed.name)):
            best[placed.name] = placed
    return best


#: A placement replaces the one kept only if its log-likelihood is higher by more than this
#: (nats). A symmetric model fits one grasp equally well turned by pi or mirrored; those
#: placements' log-likelihoods then differ by float noise (1e-13), and which one is kept,
#: and so the placement's mirror flag and turn that later grasps are checked against, would
#: depend on the order of the arithmetic. The first found is kept instead.
TIE_NATS = 1e-9


def beats(placed: Placement, kept: Placement | None) -> bool:
    """Whether ``placed`` is better than ``kept`` (None: nothing kept yet) by more than a tie."""
    return kept is None or placed.log_likelihood > kept.log_likelihood + TIE_NATS


def ranked(options: list[Placement]) -> list[Placement]:
    """``options`` best first; placements within ``TIE_NATS`` of each other in the order given."""
    return sorted(options, key=lambda p: -round(p.log_likelihood / TIE_NATS))


def best_of(options: list[Placement]) -> Placement | None:
    """The best of ``options`` (None if there are none); on a near tie the first (``beats``)."""
    best = None
    for placed in options:
        if beats(placed, best):
            best = placed
    return best


def wide_hits(sig: Signature, scales: tuple[np.ndarray, np.ndarray], index: ModelIndex, spec: MatchSpec) -> np.ndarray:
    """The invariant index's candidates (all rows) with its tolerances ``SECOND_LOOK_WIDEN``
    times wider: what a second look (``best_placements(only=...)``, ``placements_near``) starts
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


def placements_near(sig: Signature, scales: tuple[np.ndarray, np.ndarray], index: ModelIndex, spec: MatchSpec,
                    normals: MeasuredNormals | None, requests: list[tuple[int, float, Placement | None]],
                    tolerance: float, hits: np.ndarray | None = None) -> list[Placement | None]:
    """Per (row, rotation, also) of ``requests`` on one grasp, the best placement of index row
    ``row`` whose rotation is within ``tolerance`` (rad) of ``rotation``, or None: the index's
    candidates for that row (``wide_hits``; pass them as ``hits`` if the caller has them) that
    start within the window, and ``also`` (the grasp's own placement) if it lies there, each
    refined by ICP and kept only if it stays in the window. All requests are refined together:
    an episode asks this of every model, each grasp's placement as the reference for the
    others, and one at a time the small refinements' overhead was a third of an episode's
    recognition."""
    sigma = np.concatenate(scales)
    hits = wide_hits(sig, scales, index, spec) if hits is None else hits
    by_row = _hits_by_row(hits, {row for row, _, _ in requests})
    rows, starts, owner = [], [], []
    for q, (row, rotation, also) in enumerate(requests):
        for start in _near_starts(sig, index, row, rotation, tolerance, also, by_row.get(row)):
            rows.append(row)
            starts.append(start)
            owner.append(q)
    out: list[Placement | None] = [None] * len(requests)
    for placed, q in zip(_placed_many(sig, sigma, normals, index, rows, starts, spec), owner):
        if abs(_wrap(placed.rotation - requests[q][1])) < tolerance and beats(placed, out[q]):
            out[q] = placed
    return out


def _hits_by_row(hits: np.ndarray, rows: set[int]) -> dict[int, np.ndarray]:
    """The index's candidates of ``rows``, per row, each row's best invariant error first (ties
    in the order found)."""
    hits = hits[np.isin(hits[:, 1].astype(int), list(rows))] if len(hits) else hits
    if not len(hits):
        return {}
    hits = hits[np.argsort(hits[:, 0], kind="stable")]
    of = hits[:, 1].astype(int)
    order = np.argsort(of, kind="stable")
    bounds = np.flatnonzero(np.diff(of[order])) + 1
    return {int(of[group[0]]): hits[group] for group in np.split(order, bounds)}


def _near_starts(sig: Signature, index: ModelIndex, row: int, rotation: float, tolerance: float,
                 also: Placement | None, hits: np.ndarray | None) -> list:
    """The starts ``placements_near`` refines for one request: ``also`` and the row's best candidates, up to
    ``NEAR_STARTS`` beside ``also`` (which counts even outside the window), those whose rotation
    is within ``tolerance`` of ``rotation``."""
    contour = index.contours[row]
    starts = [] if also is None or also.row != row else [(also.rotation, np.asarray(also.translation))]
    for _, _, i, j in hits if hits is not None else ():
        if len(starts) > NEAR_STARTS:
            break
        start = _two_point_transform(sig.extremes[0], sig.extremes[1], contour[int(i)], contour[int(j)])
        if abs(_wrap(start[0] - rotation)) < tolerance:
            starts.append(start)
    return [start for start in starts if abs(_wrap(start[0] - rotation)) < tolerance]


#: How many of the index's candidates ``placements_near`` refines per request (best invariant error first).
NEAR_STARTS = 4


def _wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def _placed_many(sig: Signature, sigma: np.ndarray, normals, index: ModelIndex, rows, starts,
                 spec: MatchSpec) -> list[Placement]:
    """The placements ICP reaches from each of ``starts`` (rotation, translation) on the index
    row beside it in ``rows``, with their residuals and tempered log-likelihoods, all refined
    together (``contour_stack``)."""
    if not len(rows):
        return []
    points = np.vstack([sig.curve1, sig.curve2])
    n1 = len(sig.curve1)
    unique, slots = np.unique(np.asarray(rows, dtype=int), return_inverse=True)
    stack = ContourStack([index.contours[r] for r in unique])
    rotations, translations, dist, tangent = _robust_icp(points, sigma, stack, slots, starts, spec)
    z = dist / sigma
    loglik = tempered_log_likelihood(z, spec)
    angles = None
    if normals is not None:
        measured, scale_deg = normals.stacked()
        angles = _normal_angles(measured, tangent, rotations) / scale_deg
        loglik = loglik + spec.normal_weight * tempered_log_likelihood(angles, spec)
    rms = np.sqrt(np.mean(dist ** 2, axis=1))
    return [Placement(index.names[row], int(row), float(rotations[p]), translations[p], z[p, :n1], z[p, n1:],
                      float(loglik[p]), float(rms[p]), None if angles is None else angles[p, :n1],
                      None if angles is None else angles[p, n1:])
            for p, row in enumerate(rows)]


def _normal_angles(measured: np.ndarray, tangent: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Angle (deg) between each measured normal (k, 2), turned by each placement's ``rotation``
    (P,), and the model's outward normal where the point lands (``tangent`` (P, k, 2): the
    contour runs counter-clockwise)."""
    c, s = np.cos(rotation)[:, None], np.sin(rotation)[:, None]
    turned = np.stack([measured[:, 0] * c - measured[:, 1] * s, measured[:, 0] * s + measured[:, 1] * c], -1)
    model = np.stack([tangent[..., 1], -tangent[..., 0]], -1)
    cross = turned[..., 0] * model[..., 1] - turned[..., 1] * model[..., 0]
    return np.degrees(np.arctan2(cross, np.sum(turned * model, axis=-1)))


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


def _robust_icp(points, sigma, stack: ContourStack, slots: np.ndarray, starts, spec: MatchSpec, iterations: int = 6):
    """Student-t-weighted point-to-contour ICP (closed-form weighted 2-D Procrustes per step) of
    the points from each start on contour ``slots[p]`` of ``stack``; a placement stops once a
    step moves it by less than 1e-5 rad and 1e-4 mm. Returns the rotations (P,), translations
    (P, 2), and the final distances (P, k) and contour directions (P, k, 2)."""
    nu = spec.t_dof
    rotation = np.array([float(r) for r, _ in starts])
    translation = np.array([np.asarray(t, dtype=float) for _, t in starts]).reshape(-1, 2)
    moving = np.arange(len(starts))
    for _ in range(iterations):
        if not len(moving):
            break
        dist, feet, _ = stack.feet(_apply_many(points, rotation[moving], translation[moving]), slots[moving], tangent=False)
        z = dist / sigma
        w = (nu + 1) / (nu + z * z) / sigma ** 2
        w = w / w.sum(axis=1, keepdims=True)
        pc, tc = w @ points, np.einsum("pk,pkd->pd", w, feet)
        h = np.einsum("pkd,pke->pde", points[None] - pc[:, None], (feet - tc[:, None]) * w[..., None])
        new_rotation = np.arctan2(h[:, 0, 1] - h[:, 1, 0], h[:, 0, 0] + h[:, 1, 1])
        c, s = np.cos(new_rotation), np.sin(new_rotation)
        new_translation = tc - np.stack([c * pc[:, 0] - s * pc[:, 1], s * pc[:, 0] + c * pc[:, 1]], -1)
        settled = (np.abs(new_rotation - rotation[moving]) < 1e-5) & (np.linalg.norm(new_translation - translation[moving], axis=1) < 1e-4)
        rotation[moving], translation[moving] = new_rotation, new_translation
        moving = moving[~settled]
    dist, _, tangent = stack.feet(_apply_many(points, rotation, translation), slots)
    return rotation, translation, dist, tangent


def _apply_many(points: np.ndarray, rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """``points`` (k, 2) under each rigid motion (P,), (P, 2): (P, k, 2), as ``match._apply``."""
    c, s = np.cos(rotation)[:, None], np.sin(rotation)[:, None]
    x, y = points[:, 0], points[:, 1]
    return np.stack([x * c - y * s, x * s + y * c], -1) + translation[:, None, :]
