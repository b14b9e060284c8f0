"""What the decision's settings can and cannot do on stored episodes: top-1 against unknowns rejected.

The probabilistic matcher decides in two steps. It places every model it weighs in every grasp
(``probabilistic.placed``), then makes a posterior of those placements (``posterior.fuse``), whose
settings say how much a fit is worth against unknown: the tempering ``points_per_dof``, the
unknown hypothesis' ``unknown_z`` and its prior ``prior_unknown``, the novelty threshold
``novelty_max`` and the decision threshold ``confidence``. Tuning them one at a time on the zoo
always traded named knowns for unknowns let through; this module asks it of all of them at once.
It places once, at the spec given, then decides again for every setting of a grid (``Grid``),
and reports how many settings reach a target on both counts and the best trade-offs (the Pareto
front). The tempering is rescored on the same placements: every log-likelihood scaled by
``factor``, as ``points_per_dof / factor`` would give it; the placement search, which compares
likelihoods with the charge for a missing model, is not re-run for it.

The ceiling: in how many episodes of enrolled shapes the shape's own model has the highest fused
log-likelihood of the models placed (at the spec given). ``fuse`` ranks the models by that plus
one shared prior, so without a novelty test no setting names more of them right. A bench
diagnostic, like ``zoo_bench``'s oracle: it reads stored trials and chooses nothing at run time.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

from harness.recognition import probabilistic
from harness.recognition.match import ModelIndex
from harness.recognition.posterior import GraspEvidence, fuse, grasp_evidence, model_log_likelihood
from harness.spec import MatchSpec


@dataclass(frozen=True)
class Grid:
    """The settings tried: every combination (1,800 by default)."""

    temper_factor: tuple[float, ...] = (0.33, 0.5, 1.0, 1.5, 2.0, 3.0)
    unknown_z: tuple[float, ...] = (1.5, 2.0, 2.5, 3.0, 4.0)
    prior_unknown: tuple[float, ...] = (0.01, 0.03, 0.1, 0.25, 0.5)
    confidence: tuple[float, ...] = (0.5, 0.8, 0.95)
    novelty_max: tuple[float, ...] = (2.0, 4.0, 8.0, 16.0)


@dataclass(frozen=True)
class Episode:
    """One stored episode as the decision sees it: the object, whether it is enrolled, and its
    grasps' evidence with every placement the matcher weighs (``probabilistic.placed``)."""

    object: str
    enrolled: bool
    evidence: tuple[GraspEvidence, ...]


def placed_episodes(grouped: dict[str, list[list[GraspEvidence]]], enrolled: set[str], index: ModelIndex,
                    spec: MatchSpec) -> list[Episode]:
    """Per object, per episode, the grasps' evidence placed as the matcher places it."""
    return [Episode(name, name in enrolled, tuple(probabilistic.placed(grasps, index, spec)))
            for name, episodes in grouped.items() for grasps in episodes if grasps]


def ceiling(episodes: list[Episode]) -> int:
    """How many episodes of enrolled shapes have their own model first by fused log-likelihood."""
    return sum(1 for e in episodes if e.enrolled and _leader(e.evidence) == e.object)


def _leader(evidence: tuple[GraspEvidence, ...]) -> str | None:
    names = sorted({n for g in evidence for n in g.placements})
    return max(names, key=lambda n: model_log_likelihood(list(evidence), n)) if names else None


def rescored(grasp: GraspEvidence, factor: float, spec: MatchSpec) -> GraspEvidence:
    """``grasp`` with its placements' log-likelihoods scaled by ``factor`` and unknown's and the
    missing charge computed afresh under ``spec`` (whose ``points_per_dof`` the caller has divided
    by ``factor``)."""
    placements = {n: replace(p, log_likelihood=p.log_likelihood * factor) for n, p in grasp.placements.items()}
    return grasp_evidence(placements, grasp.points, spec, grasp.source, grasp.turn_deg)


def sweep(episodes: list[Episode], models: int, spec: MatchSpec, grid: Grid = Grid()) -> list[dict]:
    """One row per setting of ``grid``: knowns named right, wrong models, unknowns rejected."""
    rows = []
    for factor, unknown_z in itertools.product(grid.temper_factor, grid.unknown_z):
        tempered = replace(spec, points_per_dof=spec.points_per_dof / factor, unknown_z=unknown_z)
        weighed = [(e, [rescored(g, factor, tempered) for g in e.evidence]) for e in episodes]
        for prior, confidence, novelty in itertools.product(grid.prior_unknown, grid.confidence, grid.novelty_max):
            decided = replace(tempered, prior_unknown=prior, confidence=confidence, novelty_max=novelty)
            answers = [(e, fuse(g, models, decided).recognized) for e, g in weighed]
            rows.append({"temper_factor": factor, "unknown_z": unknown_z, "prior_unknown": prior,
                         "confidence": confidence, "novelty_max": novelty,
                         "named": sum(1 for e, a in answers if e.enrolled and a == e.object),
                         "wrong": sum(1 for e, a in answers if e.enrolled and a not in (None, e.object)),
                         "rejected": sum(1 for e, a in answers if not e.enrolled and a is None)})
    return rows


def pareto(rows: list[dict]) -> list[dict]:
    """The rows no other names more knowns right and rejects at least as many unknowns, most
    rejected first; of rows that tie on both, the first."""
    front: list[dict] = []
    for row in sorted(rows, key=lambda r: (-r["rejected"], -r["named"])):
        if not front or row["named"] > front[-1]["named"]:
            front.append(row)
    return front


def summary(episodes: list[Episode], rows: list[dict], spec: MatchSpec) -> dict:
    """The figures: how many settings reach 90 % and 95 % on both counts, the row nearest to
    both (the largest smaller share), the front, the spec's own setting, and the ceiling."""
    known = sum(1 for e in episodes if e.enrolled)
    unknowns = len(episodes) - known

    def shares(row: dict) -> tuple[float, float]:
        return row["named"] / max(known, 1), row["rejected"] / max(unknowns, 1)

    own = next((r for r in rows if r["temper_factor"] == 1.0 and r["unknown_z"] == spec.unknown_z
                and r["prior_unknown"] == spec.prior_unknown and r["confidence"] == spec.confidence
                and r["novelty_max"] == spec.novelty_max), None)
    return {"episodes_known": known, "episodes_unknown": unknowns, "ceiling": ceiling(episodes),
            "settings": len(rows), "most_named": max((r["named"] for r in rows), default=0),
            "reaching_90_both": sum(1 for r in rows if min(shares(r)) >= 0.9),
            "reaching_95_both": sum(1 for r in rows if min(shares(r)) >= 0.95),
            "best_balanced": max(rows, key=lambda r: min(shares(r)), default=None),
            "at_the_specs_settings": own, "pareto": pareto(rows)}
