"""The probabilistic matcher, end to end for one grasp or an episode of grasps.

signature + per-point scales (``uncertainty``) -> each model's best placement and tempered
Student-t log-likelihood (``likelihood``) -> for an episode, a second look at models another
grasp placed (``second_look``) and placements that agree with the turns between the grasps
(``turn_consistent``) -> a posterior over the models and unknown, with the novelty test
(``posterior``, ``novelty``). The invariant index stays the fast filter.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from harness.recognition.likelihood import Placement, _wrap, best_of, best_placements, forced_hits, placements_near, wide_hits
from harness.recognition.match import Candidate, ModelIndex
from harness.recognition.normals import MeasuredNormals
from harness.recognition.posterior import GraspEvidence, Posterior, fuse, grasp_evidence
from harness.recognition.signature import Signature
from harness.recognition.window_search import search, search_near
from harness.spec import MatchSpec


def evidence(sig: Signature, scales: tuple[np.ndarray, np.ndarray], index: ModelIndex, spec: MatchSpec,
             normals: MeasuredNormals | None = None, turn_deg: float | None = None) -> GraspEvidence:
    """What one grasp says about every model (``normals``: see ``likelihood.best_placements``;
    ``turn_deg``: how far the object was turned for this grasp, see ``turn_consistent``)."""
    placements = best_placements(sig, scales, index, spec, normals)
    return grasp_evidence(placements, len(sig.curve1) + len(sig.curve2), spec, (sig, scales, normals), turn_deg)


def decide(evidences: list[GraspEvidence], index: ModelIndex, spec: MatchSpec) -> Posterior:
    return fuse(placed(evidences, index, spec), index.models, spec)


def placed(evidences: list[GraspEvidence], index: ModelIndex, spec: MatchSpec) -> list[GraspEvidence]:
    """The grasps' evidence with every placement the decision weighs: a second look, placements
    consistent with the turns, the leaders' search. What ``fuse`` then makes a posterior of; kept
    apart so that ``decision_frontier`` can weigh the same placements under other settings."""
    hits = _wide_hits(evidences, index, spec)
    consistent = turn_consistent(second_look(evidences, index, spec, hits), index, spec, hits)
    return search_leaders(consistent, index, spec)


def search_leaders(evidences: list[GraspEvidence], index: ModelIndex, spec: MatchSpec) -> list[GraspEvidence]:
    """The ``spec.search_models`` leading models (``_leaders``) placed again by an exhaustive
    search (``window_search``) that does not depend on the invariant index's starts: in the
    model's best-fitting grasp over every rotation, keeping ``HYPOTHESES`` distinct ones (a nearly
    symmetric section fits a grasp turned by about 180 deg almost as well, and the index's best
    there can be the wrong one of the two), and for each of those in every other grasp within
    the turn's window, ``turn_consistent``'s placement there too when it lies in it. The set with
    the highest total replaces the model's placements if it beats theirs by ``spec.search_margin``
    (a grasp with none in the window is charged ``GraspEvidence.missing``). For an episode of
    ``spec.search_min_grasps`` or more grasps, all of known turns (as ``turn_consistent``)."""
    tolerance = np.radians(spec.turn_tolerance_deg)
    if (len(evidences) < max(2, spec.search_min_grasps) or tolerance <= 0 or spec.search_models <= 0
            or any(e.turn_deg is None or e.source is None for e in evidences)):
        return evidences
    placements = [dict(e.placements) for e in evidences]
    changed = False
    for name in _leaders(evidences, spec.search_models):
        current = [e.placements.get(name) for e in evidences]
        best_total = sum(_charge(e, p) for e, p in zip(evidences, current))
        best = None
        for chosen in _hypotheses(name, evidences, current, index, spec, tolerance):
            total = sum(_charge(e, p) for e, p in zip(evidences, chosen))
            if total > best_total + spec.search_margin:
                best_total, best = total - spec.search_margin, chosen
        if best is not None:
            changed = True
            for k, placed in enumerate(best):
                if placed is None:
                    placements[k].pop(name, None)
                else:
                    placements[k][name] = placed
    return [replace(e, placements=p) for e, p in zip(evidences, placements)] if changed else evidences


#: Distinct rotations of a model in its best grasp that ``search_leaders`` follows through.
HYPOTHESES = 3


def _hypotheses(name: str, evidences: list[GraspEvidence], current: list, index: ModelIndex, spec: MatchSpec,
                tolerance: float):
    """Per rotation hypothesis of ``name`` in its best-fitting grasp, its placement in every grasp."""
    fits = [(p.log_likelihood - e.unknown_log_likelihood, k) for k, (e, p) in enumerate(zip(evidences, current))
            if p is not None]
    if not fits:
        return
    r = max(fits)[1]
    reference, row = evidences[r], current[r].row  # a turned object is not mirrored: one row throughout
    for ref in search(*reference.source[:2], index, spec, reference.source[2], row, current[r].rotation, np.pi,
                      keep=HYPOTHESES):
        chosen = []
        for k, e in enumerate(evidences):
            if k == r:
                chosen.append(ref)
                continue
            rotation = ref.rotation - np.radians(e.turn_deg - reference.turn_deg)
            options = [p for p in (search_near(*e.source[:2], index, spec, e.source[2], row, rotation, tolerance),
                                   current[k]) if p is not None and p.row == row
                       and abs(_wrap(p.rotation - rotation)) < tolerance]
            chosen.append(best_of(options))
        yield chosen


def _charge(e: GraspEvidence, placed: Placement | None) -> float:
    return e.missing if placed is None else placed.log_likelihood


def _leaders(evidences: list[GraspEvidence], count: int) -> list[str]:
    """The ``count`` models with the most evidence over unknown where they fit (each grasp's
    log-likelihood above unknown's, none where below or unplaced): the posterior itself would
    rank last a model that a single absurd placement charged a few nats, the very model the
    search is for."""
    gain: dict[str, float] = {}
    for e in evidences:
        for name, placed in e.placements.items():
            gain[name] = gain.get(name, 0.0) + max(placed.log_likelihood - e.unknown_log_likelihood, 0.0)
    return sorted(gain, key=lambda n: (-gain[n], n))[:count]


def _wide_hits(evidences: list[GraspEvidence], index: ModelIndex, spec: MatchSpec) -> list[np.ndarray | None]:
    """Each grasp's ``wide_hits`` (None for a grasp without its source), once for both the second
    look and the turn-consistent placements; none for a single grasp, which needs neither."""
    if len(evidences) < 2:
        return [None] * len(evidences)
    return [None if e.source is None else wide_hits(*e.source[:2], index, spec) for e in evidences]


def turn_consistent(evidences: list[GraspEvidence], index: ModelIndex, spec: MatchSpec,
                    hits: list[np.ndarray | None] | None = None) -> list[GraspEvidence]:
    """Each model's placements made to agree with how the object was turned between grasps.

    Every grasp places each model on its own; but the experimenter turned the object by a known
    amount between grasps (90 deg, then 45, each presentation within ``turn_tolerance_deg`` of
    it), so a model is the object only if one orientation of it explains all grasps. A 45 x 40 mm
    ellipse fits each grasp of a 40 mm cylinder alone, always showing its 40 mm width to the
    fingers; turned by 90 deg between grasps it would have to show 45 mm, and does not fit. Per
    model, each grasp's placement is tried as the reference; the others are placed within the
    tolerance of the reference's rotation minus the turn between them (``placements_near``, same
    index row: a turned object is not mirrored), a grasp where none fits counts as one where the
    model was not placed, or by the model's own placement there if that fits worse
    (``_worse_than_missing``); the reference with the highest total wins. A symmetric model (a
    circle) fits at any rotation, so it loses nothing. Off when a grasp's turn is unknown or the
    tolerance is 0. ``hits``: each grasp's ``wide_hits``, if the caller has them."""
    tolerance = np.radians(spec.turn_tolerance_deg)
    if len(evidences) < 2 or tolerance <= 0 or any(e.turn_deg is None or e.source is None for e in evidences):
        return evidences
    placements = [dict(e.placements) for e in evidences]
    if hits is None or any(h is None for h in hits):
        hits = [wide_hits(*e.source[:2], index, spec) for e in evidences]  # each grasp's, for every model
    names = sorted({n for e in evidences for n in e.placements})
    near = _near_each_reference(names, evidences, hits, index, spec, tolerance)
    for name in names:
        chosen = _consistent_set(name, evidences, near)
        for k, placed in enumerate(chosen):
            if placed is None:
                placements[k].pop(name, None)
            else:
                placements[k][name] = placed
    return [replace(e, placements=p) for e, p in zip(evidences, placements)]


def _near_each_reference(names: list[str], evidences: list[GraspEvidence], hits: list[np.ndarray], index: ModelIndex,
                         spec: MatchSpec, tolerance: float) -> dict[tuple[str, int, int], Placement | None]:
    """(name, reference grasp r, grasp k) -> the model's placement in grasp k within the
    tolerance of its rotation in r minus the turn between them (None: none there), for every
    model and reference at once, one batch of refinements per grasp (``placements_near``)."""
    keys: list[list[tuple[str, int, int]]] = [[] for _ in evidences]
    requests: list[list] = [[] for _ in evidences]
    for name in names:
        for r, reference in enumerate(evidences):
            ref = reference.placements.get(name)
            if ref is None:
                continue
            for k, e in enumerate(evidences):
                if k != r:
                    keys[k].append((name, r, k))
                    requests[k].append((ref.row, ref.rotation - np.radians(e.turn_deg - reference.turn_deg),
                                        e.placements.get(name)))
    near = {}
    for k, e in enumerate(evidences):
        found = placements_near(*e.source[:2], index, spec, e.source[2], requests[k], tolerance, hits[k])
        near.update(zip(keys[k], found))
    return near


def _consistent_set(name: str, evidences: list[GraspEvidence], near: dict) -> list:
    """Per grasp, ``name``'s placement consistent with the best reference grasp (None: none
    fits), from the placements ``near`` each reference (``_near_each_reference``)."""
    best_total, best = -np.inf, [None] * len(evidences)
    for r, reference in enumerate(evidences):
        ref = reference.placements.get(name)
        if ref is None:
            continue
        chosen, total = [], 0.0
        for k, e in enumerate(evidences):
            placed = ref if k == r else near[(name, r, k)]
            if placed is None:
                placed = _worse_than_missing(e, name)
            chosen.append(placed)
            total += placed.log_likelihood if placed is not None else e.missing
        if total > best_total:
            best_total, best = total, chosen
    return best


def _worse_than_missing(e: GraspEvidence, name: str) -> Placement | None:
    """What to charge ``name`` with in grasp ``e`` when no placement there agrees with the turn:
    its own placement, if that fits worse than the charge for a model the filter did not place
    (``GraspEvidence.missing``); else None, that charge. Without it a model whose best
    placement in a grasp is far off would pay less for having no turn-consistent one there than
    for fitting badly. On the zoo, three grasps of an unenrolled
    egg 100 mm long (``u-egg-40-22``) left an 80 mm cylinder the most probable answer (0.59,
    unknown 0.001): the grasp across the egg's length, which no circle of 80 mm fits (20 below
    unknown), was charged the penalty. Charged its fit, unknown is at 0.999 (the other
    episode of the egg: 0.971, was 0.72)."""
    own = e.placements.get(name)
    return own if own is not None and own.log_likelihood < e.missing else None


def second_look(evidences: list[GraspEvidence], index: ModelIndex, spec: MatchSpec,
                hits: list[np.ndarray | None] | None = None) -> list[GraspEvidence]:
    """Each grasp's evidence with a placement of every model some other grasp placed (searched
    for those models alone, ``best_placements(only=...)``), where the filter found none. The
    fused posterior then weighs each model by its fit in every grasp instead of charging it
    ``missing_penalty`` where the fast filter, tuned for speed on a large catalogue, dropped it.
    A model the widened filter still finds nowhere is placed from the best starts of all
    (``forced_hits``, no tolerance on the extremes): the filter also drops a model that cannot
    fit, and then its fit, not the penalty, is the evidence (``_consistent_set``).
    ``hits``: each grasp's ``wide_hits``, if the caller has them."""
    if len(evidences) < 2:
        return evidences
    placed = frozenset(n for e in evidences for n in e.placements)
    out = []
    for k, e in enumerate(evidences):
        missing = placed - set(e.placements)
        if not missing or e.source is None:
            out.append(e)
            continue
        found = best_placements(*e.source[:2], index, spec, e.source[2], only=missing,
                                hits=None if hits is None else hits[k])
        unplaced = frozenset(missing - set(found))
        if unplaced:
            found.update(best_placements(*e.source[:2], index, spec, e.source[2], only=unplaced,
                                         hits=forced_hits(*e.source[:2], index, spec, unplaced)))
        out.append(replace(e, placements={**e.placements, **found}))
    return out


def candidates(posterior: Posterior, grasp: GraspEvidence) -> tuple[Candidate, ...]:
    """The models ranked by posterior, each with its placement in ``grasp`` (for pictures)."""
    out = []
    for name, p in posterior.probabilities.items():
        placed = grasp.placements.get(name)
        if placed is None:
            continue
        out.append(Candidate(name, float(p), float("nan"), placed.fit_rms_mm, float("nan"), placed.mirrored,
                             placed.rotation, np.asarray(placed.translation)))
    return tuple(out)
