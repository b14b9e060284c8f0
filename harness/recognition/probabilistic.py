"""The probabilistic matcher, end to end for one grasp or an episode of grasps.

signature + per-point scales (``uncertainty``) -> each model's best placement and tempered
Student-t log-likelihood (``likelihood``) -> a posterior over the models and unknown, with the
novelty test (``posterior``, ``novelty``). The invariant index stays the fast filter.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from harness.recognition.likelihood import best_placements
from harness.recognition.match import Candidate, ModelIndex
from harness.recognition.posterior import GraspEvidence, Posterior, fuse, grasp_evidence
from harness.recognition.signature import Signature
from harness.spec import MatchSpec


def evidence(sig: Signature, scales: tuple[np.ndarray, np.ndarray], index: ModelIndex, spec: MatchSpec,
             normals: tuple[np.ndarray, np.ndarray] | None = None) -> GraspEvidence:
    """What one grasp says about every model (``normals``: see ``likelihood.best_placements``)."""
    placements = best_placements(sig, scales, index, spec, normals)
    return grasp_evidence(placements, len(sig.curve1) + len(sig.curve2), spec, (sig, scales, normals))


def decide(evidences: list[GraspEvidence], index: ModelIndex, spec: MatchSpec) -> Posterior:
    return fuse(second_look(evidences, index, spec), index.models, spec)


def second_look(evidences: list[GraspEvidence], index: ModelIndex, spec: MatchSpec) -> list[GraspEvidence]:
    """Each grasp's evidence with a placement of every model some other grasp placed (searched
    for those models alone, ``best_placements(only=...)``), where the filter found none. The
    fused posterior then weighs each model by its fit in every grasp instead of charging it
    ``missing_penalty`` where the fast filter, tuned for speed on a large catalogue, dropped it."""
    if len(evidences) < 2:
        return evidences
    placed = frozenset(n for e in evidences for n in e.placements)
    out = []
    for e in evidences:
        missing = placed - set(e.placements)
        if not missing or e.source is None:
            out.append(e)
            continue
        found = best_placements(*e.source[:2], index, spec, e.source[2], only=missing)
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
