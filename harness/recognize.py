"""Reconstruct, sign and match a trial, and store what was found (the end of every trial, and
``harness recognize TRIAL`` on a stored one, e.g. after enrolling a new model)."""

from __future__ import annotations

import json
from dataclasses import asdict
from datetime import datetime, timezone
from typing import Any

import numpy as np
import sqlite_utils

from harness.catalog import model_index
from harness.errors import HarnessError
from harness.recognition.match import match
from harness.recognition.reconstruct import TrialSteps, reconstruct, reconstruction_rms
from harness.recognition.signature import signature
from harness.spec import MatchSpec

#: A trial shorter than this has too little boundary to reconstruct.
MIN_STEPS = 10


def recognize_steps(db: sqlite_utils.Database, steps, spec: MatchSpec, method: str | None = None,
                    true_contour_mm: np.ndarray | None = None) -> dict[str, Any]:
    """Reconstruction, signature and the match of a trial's steps against every enrolled model."""
    method = method or spec.method
    if len(steps) < MIN_STEPS:
        raise HarnessError(f"the trial has {len(steps)} steps; recognition needs at least {MIN_STEPS}")
    trial_steps = TrialSteps.from_steps(steps)
    recon = reconstruct(trial_steps, method)
    sig = signature(recon)
    found = match(sig, model_index(db, spec.spacing_mm), spec)
    rms = None
    if trial_steps.truth is not None and true_contour_mm is not None and len(true_contour_mm):
        rms = round(reconstruction_rms(recon, trial_steps, true_contour_mm), 4)
    best = found.candidates[0] if found.candidates else None
    return {
        "method": method,
        "recognized": found.recognized,
        "score": None if best is None else round(best.score, 4),
        "r2": None if best is None else round(best.r2, 4),
        "candidates": [{"name": c.name, "score": round(c.score, 4), "r2": round(c.r2, 4)} for c in found.candidates],
        "reconstruction_rms_mm": rms, "fallback_fraction": recon.fallback_fraction,
        "models_tested": found.models_tested,
        "signature": sig,
        "match": found,
    }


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
            "match_spec": json.dumps(asdict(spec)), "created": now}).last_pk)


def public(result: dict[str, Any]) -> dict[str, Any]:
    """The JSON-ready part of a result (what ``--json`` prints)."""
    return {k: result[k] for k in ("recognized", "score", "r2", "candidates", "reconstruction_rms_mm", "fallback_fraction",
                                   "method")}


def recognize_stored(db: sqlite_utils.Database, trial_id: int, spec: MatchSpec, method: str | None = None) -> dict:
    """Re-run reconstruction and matching on a stored trial (no hand involved) and store it."""
    from harness.store import load_trial

    trial = load_trial(db, trial_id)
    result = recognize_steps(db, trial["steps"], spec, method, trial["object_contour"])
    store_result(db, trial_id, result, spec)
    return {"trial_id": trial_id, "object": trial["object"], **public(result)}
