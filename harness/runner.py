"""One trial from start to storage: the library call behind ``harness trial`` (and the nightly).

Open the hand, run Algorithm 1, store the record whatever its status, and return what a user is
shown. An interrupted trial is stored first, then the interrupt goes on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import sqlite_utils

from harness.coverage import contour_coverage
from harness.recognize import MIN_STEPS, public, recognize_steps, store_result
from harness.session import open_hand
from harness.spec import TrialSpec
from harness.storage.store import save_trial
from harness.trial import StepRecord, TrialRecord, run_trial, summary


@dataclass(frozen=True)
class TrialOutcome:
    trial_id: int
    record: TrialRecord
    report: dict[str, Any]


def run_and_store(db: sqlite_utils.Database, backend: str, model, spec: TrialSpec, seed: int,
                  on_step: Callable[[StepRecord], None] | None = None, **options: Any) -> TrialOutcome:
    with open_hand(backend, spec, seed, **options) as hand:
        record = run_trial(hand, model, spec, seed, on_step)
    outcome = store_outcome(db, record, model, spec)
    if record.interrupted:
        raise TrialInterrupted(outcome)
    return outcome


def store_outcome(db: sqlite_utils.Database, record: TrialRecord, model, spec: TrialSpec,
                  run: str | None = None, episode: int | None = None, grasp: int | None = None) -> TrialOutcome:
    """Store a finished trial (of any status), recognise it if it ended ok, and say what it was.
    The nightly calls this in its parent process for records its workers made; an episode
    (``harness.episode``) for each of its grasps."""
    trial_id = save_trial(db, record, model, run=run, episode=episode, grasp=grasp)
    report = {"trial_id": trial_id, "object": record.object_name, "backend": record.backend, "seed": record.seed,
              **summary(record), "coverage": _coverage(record, model), "message": record.message, **_recognition(db, trial_id, record, model, spec)}
    return TrialOutcome(trial_id, record, report)


def _coverage(record: TrialRecord, model) -> float | None:
    """Share of the true contour the contacts covered (sim only: it needs the true pose)."""
    share = contour_coverage(record.steps, model.contour.points)
    return None if share is None else round(share, 4)


def _recognition(db, trial_id: int, record: TrialRecord, model, spec: TrialSpec) -> dict[str, Any]:
    """Reconstruct and recognise a finished trial; a trial that did not end ``ok`` is not."""
    empty = {"recognized": None, "confidence": None, "posterior": None, "grasps": 0, "score": None, "r2": None,
             "candidates": [], "reconstruction_rms_mm": None, "method": spec.match.method, "matcher": spec.match.matcher}
    if record.status != "ok" or len(record.steps) < MIN_STEPS:
        return empty
    if not db["models"].count:  # a contour file's trial on an empty catalogue: stored, to enrol from
        return {**empty, "not_recognized": "no models are enrolled"}
    truth = model.contour.points if record.steps[0].true_pose is not None else None
    result = recognize_steps(db, record.steps, spec.match, true_contour_mm=truth, sensor=spec.sensor)
    store_result(db, trial_id, result, spec.match)
    return public(result)


class TrialInterrupted(KeyboardInterrupt):
    """Ctrl-C during a trial, after its record was stored."""

    def __init__(self, outcome: TrialOutcome):
        super().__init__(f"trial {outcome.trial_id} interrupted and stored as aborted")
        self.outcome = outcome
