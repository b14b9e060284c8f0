"""A posterior over the enrolled models and an explicit ``unknown``, from one grasp or several.

Evidence of one grasp (``GraspEvidence``): each model's best placement and its tempered
log-likelihood (``likelihood``), and the log-likelihood of ``unknown``: the points as if every
one sat ``unknown_z`` scales off (a shape we do not have, fitted by the nearest one we do, leaves
residuals of about that size). Fusing grasps sums each hypothesis' log-likelihoods: every grasp
has its own placement, the object is the same; the sum is weighted down for the grasps'
correlation (``grasp_weight``). A model the invariant index did not place in a
grasp is given the unknown's log-likelihood minus ``missing_penalty`` there (no more than the
grasp can tell at all, ``missing_log_likelihood``): the filter is strict, and one grasp's noise
should not veto the model, but it is evidence against.

Priors: ``prior_unknown`` for unknown, the rest shared evenly by every enrolled model (so a
larger catalogue asks more of a model's fit before it beats unknown). Every enrolled model
keeps its share: those no grasp placed are charged the missing log-likelihood in every grasp
and hold their posterior mass together (``Posterior.unplaced``), so that it goes neither to
unknown nor to the placed models. A model that fails the
novelty test in any grasp (``novelty``) is not the object: its posterior mass goes to unknown.

The decision: ``recognized`` is the most probable model when its posterior reaches
``confidence``; else None, with the candidates still ranked. ``confidence`` is the posterior of
the answer (of unknown when the answer is None).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from harness.recognition.likelihood import Placement, student_t_logpdf
from harness.recognition.novelty import is_novel, novelty_statistic
from harness.spec import MatchSpec

UNKNOWN = "unknown"
#: The key, in the scores ``fuse`` normalises, of every enrolled model no grasp placed, together.
UNPLACED = "\0unplaced"


@dataclass(frozen=True)
class GraspEvidence:
    placements: dict[str, Placement]
    unknown_log_likelihood: float
    points: int
    #: The log-likelihood charged to a model the index did not place in this grasp
    #: (``missing_log_likelihood``).
    missing: float
    #: What the placements were found from (signature, scales, normals), for a second look at
    #: models another grasp placed (``probabilistic.decide``); None when not kept.
    source: tuple | None = field(default=None, compare=False, repr=False)
    #: How far the object was turned (deg) when this grasp was presented, from the episode's
    #: first orientation as the experimenter was asked to (``episode.presentations``); None
    #: when not known (``probabilistic.turn_consistent``).
    turn_deg: float | None = None


@dataclass(frozen=True)
class Posterior:
    recognized: str | None
    confidence: float  # posterior of the answer (of unknown when recognized is None)
    #: Every placed model and "unknown", most probable first; with ``unplaced`` they sum to 1.
    probabilities: dict[str, float]
    novel: frozenset[str] = field(default_factory=frozenset)  # models that failed the novelty test
    novelty: dict[str, float] = field(default_factory=dict)  # each model's worst statistic over grasps
    grasps: int = 1
    #: The posterior mass of the enrolled models no grasp placed (charged ``GraspEvidence.missing``
    #: in each), which ``probabilities`` does not list one by one.
    unplaced: float = 0.0

    @property
    def top(self) -> tuple[str, float]:
        """The most probable hypothesis (a model or unknown) and its probability."""
        name = next(iter(self.probabilities))
        return name, self.probabilities[name]

    def top_k(self, k: int = 10) -> dict[str, float]:
        """The ``k`` most probable models plus unknown, rounded for reports."""
        models = [(n, p) for n, p in self.probabilities.items() if n != UNKNOWN][:k]
        return {**{n: round(p, 4) for n, p in models}, UNKNOWN: round(self.probabilities.get(UNKNOWN, 0.0), 4)}


def grasp_evidence(placements: dict[str, Placement], points: int, spec: MatchSpec,
                   source: tuple | None = None, turn_deg: float | None = None) -> GraspEvidence:
    unknown = _every_point_at(spec.unknown_z, points, spec)
    return GraspEvidence(placements, unknown, points, missing_log_likelihood(points, unknown, spec), source, turn_deg)


def missing_log_likelihood(points: int, unknown: float, spec: MatchSpec) -> float:
    """What a model the invariant index did not place in a grasp is charged there: ``missing_penalty``
    below unknown, but never more than the grasp can tell at all: the margin a perfect fit of its
    points (every residual 0) would have over unknown. The penalty says that being left out by the
    filter is evidence against a model; a grasp that shows a few millimetres of boundary holds less
    evidence than that about anything (4 points: 0.6 nats), and the fixed charge then took the
    unplaced models' mass away and gave it to unknown (with ``fuse`` leaving the models no grasp
    placed out, the check set's ``check-546``, 95 mm across, 4 to 6 points a grasp, came back
    unknown at 0.73 in both episodes; keeping them and this charge, at 0.47 and 0.30)."""
    return unknown - min(spec.missing_penalty, best_margin(points, spec))


def best_margin(points: int, spec: MatchSpec) -> float:
    """What a grasp of ``points`` points can tell at most: the tempered log-likelihood of a
    perfect fit (every residual 0, positions alone) over unknown's. However well a model fits,
    it gains no more over unknown from this grasp."""
    return _every_point_at(0.0, points, spec) - _every_point_at(spec.unknown_z, points, spec)


def _every_point_at(z: float, points: int, spec: MatchSpec) -> float:
    """The tempered log-likelihood of ``points`` points, each ``z`` scales off."""
    return float(points * student_t_logpdf(np.array(z), spec.t_dof) / spec.points_per_dof)


def fuse(evidence: list[GraspEvidence], models_enrolled: int, spec: MatchSpec) -> Posterior:
    """The posterior after every grasp in ``evidence`` (grasps that ended ok)."""
    names = sorted({n for e in evidence for n in e.placements})
    log_prior_model = np.log((1.0 - spec.prior_unknown) / max(models_enrolled, 1))
    weight = grasp_weight(len(evidence), spec)
    scores = {UNKNOWN: np.log(spec.prior_unknown) + weight * sum(e.unknown_log_likelihood for e in evidence)}
    novel, worst = set(), {}
    for name in names:
        for e in evidence:
            placed = e.placements.get(name)
            if placed is None:
                continue
            worst[name] = max(worst.get(name, 0.0), novelty_statistic(placed.z1, placed.z2, spec))
            if is_novel(placed.z1, placed.z2, spec):
                novel.add(name)
        scores[name] = log_prior_model + weight * model_log_likelihood(evidence, name)
    unplaced = max(models_enrolled - len(names), 0)
    if unplaced:
        scores[UNPLACED] = np.log(unplaced) + log_prior_model + weight * sum(e.missing for e in evidence)
    probabilities = _normalise(scores)
    rest = probabilities.pop(UNPLACED, 0.0)
    for name in novel:
        probabilities[UNKNOWN] += probabilities[name]
        probabilities[name] = 0.0
    ranked = dict(sorted(probabilities.items(), key=lambda kv: (-kv[1], kv[0])))
    best = next((n for n in ranked if n != UNKNOWN), None)
    recognized = best if best is not None and ranked[best] >= spec.confidence else None
    confidence = ranked[recognized] if recognized is not None else ranked[UNKNOWN]
    return Posterior(recognized, float(confidence), ranked, frozenset(novel), worst, len(evidence), float(rest))


def model_log_likelihood(evidence: list[GraspEvidence], name: str) -> float:
    """A model's log-likelihood summed over the grasps: its placement's where one was placed, the
    missing charge (``GraspEvidence.missing``) where none was."""
    total = 0.0
    for e in evidence:
        placed = e.placements.get(name)
        total += e.missing if placed is None else placed.log_likelihood
    return total


def grasp_weight(grasps: int, spec: MatchSpec) -> float:
    """How much each grasp's log-likelihood counts when ``grasps`` are fused: 1 / (1 + (k - 1) rho).
    Grasps of one object are not independent: its reconstruction misfits the same way each time
    (a flat read a little bowed, a corner rounded), so k grasps are worth k / (1 + (k - 1) rho)
    independent ones, rho = ``grasp_correlation``. On the zoo rho = 0.5 narrowed the most probable
    hypothesis' calibration gap at 3 grasps (0.23 to 0.18) but widened the answers' (0.09 to
    0.14) and cost a third of the right answers, so the default is 0: the plain sum."""
    return 1.0 / (1.0 + (max(grasps, 1) - 1) * spec.grasp_correlation)


def _normalise(log_scores: dict[str, float]) -> dict[str, float]:
    names = list(log_scores)
    values = np.array([log_scores[n] for n in names])
    p = np.exp(values - values.max())
    p /= p.sum()
    return {n: float(v) for n, v in zip(names, p)}
