"""Reconstruct, sign and match a trial, and store what was found (the end of every trial, and
``harness recognize TRIAL`` on a stored one, e.g. after enrolling a new model)."""

from __future__ import annotations

import json
from dataclasses import asdict, replace
from datetime import datetime, timezone
from typing import Any

import numpy as np
import sqlite_utils

from harness.errors import HarnessError
from harness.recognition import probabilistic
from harness.recognition.match import MatchResult, match
from harness.recognition.normals import object_normals
from harness.recognition.reconstruct import TrialSteps, reconstruct, reconstruction_rms
from harness.recognition.signature import signature
from harness.recognition.uncertainty import point_scales
from harness.spec import MatchSpec, SensorSpec, build
from harness.storage.catalog import model_index

#: A trial shorter than this has too little boundary to reconstruct.
MIN_STEPS = 10


def recognize_steps(db: sqlite_utils.Database, steps, spec: MatchSpec, method: str | None = None,
                    true_contour_mm: np.ndarray | None = None, sensor: SensorSpec | None = None) -> dict[str, Any]:
    """Reconstruction, signature and the match of a trial's steps against every enrolled model,
    by ``spec.matcher``. ``sensor``: the trial's sensor spec (the noise model's localisation)."""
    method = method or spec.method
    recon, trial_steps = _reconstruction(steps, method)
    sig = signature(recon)
    index = model_index(db, spec.spacing_mm)
    rms = None
    if trial_steps.truth is not None and true_contour_mm is not None and len(true_contour_mm):
        rms = round(reconstruction_rms(recon, trial_steps, true_contour_mm), 4)
    if spec.matcher == "paper":
        found = match(sig, index, spec)
        extra = {"posterior": None, "confidence": None}
    else:
        grasp = grasp_evidence(recon, trial_steps, sig, index, spec, sensor)
        posterior = probabilistic.decide([grasp], index, spec)
        found = MatchResult(posterior.recognized, probabilistic.candidates(posterior, grasp), index.models)
        extra = {"posterior": posterior.top_k(), "confidence": round(posterior.confidence, 4),
                 "evidence": grasp, "posterior_full": posterior}
    best = found.candidates[0] if found.candidates else None
    return {
        "method": method,
        "matcher": spec.matcher,
        "recognized": found.recognized,
        "score": None if best is None else round(best.score, 4),
        "r2": None if best is None or best.r2 != best.r2 else round(best.r2, 4),
        "candidates": [c.to_dict() for c in found.candidates][:10],
        "reconstruction_rms_mm": rms, "fallback_fraction": recon.fallback_fraction,
        "models_tested": found.models_tested,
        "grasps": 1,
        "signature": sig,
        "match": found,
        **extra,
    }


def grasp_evidence(recon, trial_steps: TrialSteps, sig, index, spec: MatchSpec, sensor: SensorSpec | None,
                   turn_deg: float | None = None):
    """One grasp's evidence: its points, their scales and their measured normals (and, for a
    grasp of an episode, how far the object was turned for it: ``presented_turn_deg``)."""
    return probabilistic.evidence(sig, point_scales(recon, spec, sensor), index, spec,
                                  object_normals(recon, trial_steps, spec) if spec.normal_weight > 0 else None, turn_deg)


def presented_turn_deg(trial: dict) -> float | None:
    """The orientation the experimenter was asked to present a stored trial's object at (deg;
    ``episode.grasp_spec`` turns it grasp by grasp), without the presentation's own jitter."""
    try:
        return float(trial["spec"]["placement"]["orientation_deg"])
    except (KeyError, TypeError, ValueError):
        return None


def _reconstruction(steps, method: str):
    if len(steps) < MIN_STEPS:
        raise HarnessError(f"the trial has {len(steps)} steps; recognition needs at least {MIN_STEPS}")
    trial_steps = TrialSteps.from_steps(steps)
    return reconstruct(trial_steps, method), trial_steps


def store_result(db: sqlite_utils.Database, trial_id: int, result: dict[str, Any], spec: MatchSpec) -> int:
    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    with db.conn:
        db["signatures"].upsert({"trial_id": trial_id, "method": result["method"],
                                 "data": json.dumps(result["signature"].to_dict()), "created": now},
                                pk=("trial_id", "method"))
        return int(db["results"].insert({
            "trial_id": trial_id, "method": result["method"], "recognized": result["recognized"],
            "candidates": json.dumps([c.to_dict() for c in result["match"].candidates]),
            "reconstruction_rms_mm": result["reconstruction_rms_mm"], "models_tested": result["models_tested"],
            "match_spec": json.dumps(asdict(spec)), "created": now, "matcher": result["matcher"],
            "posterior": None if result.get("posterior") is None else json.dumps(result["posterior"]),
            "confidence": result.get("confidence"), "grasps": result.get("grasps", 1),
            "episode": result.get("episode")}).last_pk)


def public(result: dict[str, Any]) -> dict[str, Any]:
    """The JSON-ready part of a result (what ``--json`` prints)."""
    return {k: result.get(k) for k in ("recognized", "confidence", "posterior", "grasps", "score", "r2", "candidates",
                                       "reconstruction_rms_mm", "fallback_fraction", "method", "matcher")}


def recognize_stored(db: sqlite_utils.Database, trial_id: int, spec: MatchSpec, method: str | None = None) -> dict:
    """Re-run reconstruction and matching on a stored trial (no hand involved) and store it."""
    from harness.storage.store import load_trial

    trial = load_trial(db, trial_id)
    result = recognize_steps(db, trial["steps"], spec, method, trial["object_contour"], _sensor(trial))
    store_result(db, trial_id, result, spec)
    return {"trial_id": trial_id, "object": trial["object"], **public(result)}


def recognize_again(db: sqlite_utils.Database, ident: int, method: str | None = None, matcher: str | None = None,
                    episode: bool = False) -> dict[str, Any]:
    """``harness recognize``: a stored trial (or, with ``episode``, the fused grasps of an episode)
    against today's models, with the default match spec and the given method and matcher."""
    spec = MatchSpec() if matcher is None else replace(MatchSpec(), matcher=matcher)
    if not episode:
        return recognize_stored(db, ident, spec, method)
    if spec.matcher != "probabilistic":
        raise HarnessError("an episode's grasps are fused by the probabilistic matcher; use --matcher probabilistic")
    result = recognize_episode(db, ident, spec, method)
    return {"trial_id": result["trial_ids"][-1] if result["trial_ids"] else None,
            "object": db["episodes"].get(ident)["object"], **result}


def _sensor(trial: dict) -> SensorSpec:
    """The sensor spec a stored trial ran with (its noise sets the localisation scale)."""
    try:
        return build(SensorSpec, trial["spec"].get("sensor", {}))
    except HarnessError:
        return SensorSpec()


def episode_trials(db: sqlite_utils.Database, episode_id: int) -> list[dict]:
    """The episode's trials that ended ok with enough steps, in grasp order (steps loaded)."""
    from harness.storage.store import load_trial

    if not db["episodes"].count_where("id = ?", [episode_id]):
        raise HarnessError(f"no episode {episode_id} in the database")
    rows = db.query("select id from trials where episode = ? and status = 'ok' and steps >= ? order by grasp",
                    [episode_id, MIN_STEPS])
    return [load_trial(db, row["id"]) for row in rows]


def recognize_episode(db: sqlite_utils.Database, episode_id: int, spec: MatchSpec, method: str | None = None,
                      store: bool = True) -> dict[str, Any]:
    """The fused recognition of every ok grasp of an episode (each its own placement; the
    log-likelihoods summed per model), stored on the episode's last ok trial."""
    method = method or spec.method
    trials = episode_trials(db, episode_id)
    index = model_index(db, spec.spacing_mm)
    evidences = []
    for trial in trials:
        recon, trial_steps = _reconstruction(trial["steps"], method)
        evidences.append(grasp_evidence(recon, trial_steps, signature(recon), index, spec, _sensor(trial),
                                        presented_turn_deg(trial)))
    if not evidences:
        return {"episode": episode_id, "recognized": None, "confidence": None, "posterior": None, "grasps": 0,
                "candidates": [], "matcher": "probabilistic", "method": method, "trial_ids": []}
    posterior = probabilistic.decide(evidences, index, spec)
    found = MatchResult(posterior.recognized, probabilistic.candidates(posterior, evidences[-1]), index.models)
    result = {"episode": episode_id, "recognized": posterior.recognized, "confidence": round(posterior.confidence, 4),
              "posterior": posterior.top_k(), "grasps": len(evidences), "matcher": "probabilistic", "method": method,
              "candidates": [c.to_dict() for c in found.candidates][:10], "trial_ids": [t["id"] for t in trials]}
    if store:
        sig = signature(_reconstruction(trials[-1]["steps"], method)[0])
        store_result(db, trials[-1]["id"], {**result, "signature": sig, "match": found, "reconstruction_rms_mm": None,
                                             "models_tested": index.models}, spec)
    return result
