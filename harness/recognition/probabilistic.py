"""The probabilistic matcher, end to end for one grasp or an episode of grasps.

signature + per-point scales (``uncertainty``) -> each model's best placement and tempered
Student-t log-likelihood (``likelihood``) -> a posterior over the models and unknown, with the
novelty test (``posterior``, ``novelty``). The invariant index stays the fast filter.
"""

from __future__ import annotations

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
    return grasp_evidence(placements, len(sig.curve1) + len(sig.curve2), spec)


def decide(evidences: list[GraspEvidence], index: ModelIndex, spec: MatchSpec) -> Posterior:
    return fuse(evidences, index.models, spec)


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
