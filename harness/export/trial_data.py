"""What an export reads from the database for one trial, gathered once for every format.

Exporting reads only: nothing here writes to the database (a failed export never changes stored
data). The reconstruction is computed again from the stored steps, by the method of the trial's
latest recognition result (else its spec's), exactly as ``harness recognize`` would.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import sqlite_utils

from harness import sdh2
from harness.pads import PADS
from harness.recognition.reconstruct import Reconstruction, TrialSteps, reconstruct
from harness.recognize import MIN_STEPS
from harness.storage.store import load_trial

#: Trial columns an export repeats as its metadata (plain values only).
TRIAL_FIELDS = ("id", "object", "backend", "seed", "noise", "run", "code_version", "started", "ended", "status",
                "message", "steps", "cycles_completed", "reversals", "alpha_error_rms_deg", "grasp_steps",
                "grasp_force_n", "wall_s", "hand_s", "object_height_mm")


@dataclass(frozen=True)
class TrialExport:
    trial_row: dict[str, Any]
    steps: list[dict[str, Any]]
    contour_mm: np.ndarray
    height_mm: float
    reconstruction: Reconstruction | None
    recognized: str | None

    @property
    def trial_id(self) -> int:
        return int(self.trial_row["id"])

    @property
    def has_truth(self) -> bool:
        return bool(self.steps) and all(s.get("true_theta") is not None for s in self.steps)

    @staticmethod
    def names() -> dict[str, list[str]]:
        return {"sdh_axes": list(sdh2.AXIS_NAMES), "ros_joints": list(sdh2.URDF_JOINTS),
                "pads": [p.name for p in PADS]}


def load_export(db: sqlite_utils.Database, trial_id: int) -> TrialExport:
    """The trial, its steps and its reconstruction; ``TrialNotFound`` for an unknown id."""
    trial = load_trial(db, trial_id)
    row = db["trials"].get(trial_id)  # load_trial's "steps" holds the steps; the row's is the count of moves
    result = _latest_result(db, trial_id)
    method = result["method"] if result else trial["spec"].get("match", {}).get("method", "paper")
    steps = trial["steps"]
    recon = None
    if trial["status"] == "ok" and len(steps) >= MIN_STEPS:
        recon = reconstruct(TrialSteps.from_steps(steps), method)
    return TrialExport({k: row.get(k) for k in TRIAL_FIELDS}, steps, np.asarray(trial["object_contour"]),
                       float(trial["object_height_mm"] or 100.0), recon, result["recognized"] if result else None)


def _latest_result(db: sqlite_utils.Database, trial_id: int) -> dict | None:
    rows = list(db["results"].rows_where("trial_id = ?", [trial_id], order_by="id desc", limit=1))
    return rows[0] if rows else None
