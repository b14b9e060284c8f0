"""What one nightly trial is (``TrialJob``) and the function a worker runs for it.

A job carries everything its trial needs (model, full spec, seed), so a worker on another
machine needs only the installed package, and the same job gives the same record wherever it
runs. The worker only simulates: storing and recognising happen in the parent, which keeps
SQLite to one writer.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timezone

from harness.recognition.models import ObjectModel
from harness.session import open_hand
from harness.spec import TrialSpec, with_noise
from harness.trial import TrialRecord, run_trial


@dataclass(frozen=True)
class TrialJob:
    index: int  # position in the plan: results are stored in this order
    model: ObjectModel
    seed: int
    noise: str
    spec: TrialSpec
    backend: str = "sim"

    @property
    def label(self) -> str:
        return f"{self.model.name} seed {self.seed} noise {self.noise}"


def plan(models: list[ObjectModel], seeds: int, noise_levels: list[str], spec: TrialSpec,
         backend: str = "sim") -> list[TrialJob]:
    """Every model x seed (1..seeds) x noise level, objects outermost."""
    specs = {level: with_noise(spec, level) for level in noise_levels}
    combos = [(m, s, n) for m in models for n in noise_levels for s in range(1, seeds + 1)]
    return [TrialJob(i, m, s, n, specs[n], backend) for i, (m, s, n) in enumerate(combos)]


def run_job(job: TrialJob) -> TrialRecord:
    """The worker's function: one trial on a fresh hand (its own PyBullet DIRECT client)."""
    with open_hand(job.backend, job.spec, job.seed) as hand:
        return run_trial(hand, job.model, job.spec, job.seed)


def failed_record(job: TrialJob, message: str) -> TrialRecord:
    """The record of a job whose worker died or raised: stored with status 'error'."""
    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    return TrialRecord(job.model.name, job.backend, job.seed, job.spec, now, status="error", message=message,
                       ended=now)
