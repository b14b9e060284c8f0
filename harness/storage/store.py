"""Trial records in the database: save one (with its steps), list them, read one back.

Frames are stored as zlib-compressed 486-texel uint16 arrays (about 10 % of their raw size,
mostly zeros); joint vectors as JSON lists. A record is stored whatever its status, so an
aborted or failed trial leaves its trace.
"""

from __future__ import annotations

import json
import subprocess
import zlib
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import sqlite_utils

from harness import __version__
from harness.errors import TrialNotFound
from harness.spec import noise_level
from harness.trial import StepRecord, TrialRecord, summary

STEP_FIELDS = {
    "p1": ("p1x", "p1z"), "p2": ("p2x", "p2z"), "s1": ("s1x", "s1z"), "s2": ("s2x", "s2z"),
    "n1": ("n1x", "n1z"), "n2": ("n2x", "n2z"), "est_origin": ("est_x", "est_z"),
}
#: Units of the stored step columns (after decoding: vectors keep their name, e.g. ``p1``).
STEP_UNITS = {
    **{name: "m" for name in ("p1", "p2", "s1", "s2", "est_origin", "u1", "u2", "d", "l1", "l2", "true_x", "true_z")},
    **{name: "rad" for name in ("delta_alpha", "alpha", "delta_alpha_paper", "alpha_paper", "true_theta")},
    **{name: "N" for name in ("force", "f1", "f2")},
    **{name: "deg" for name in ("q", "q_cmd", "target")},
    "hand_s": "s",
}
SCALARS = ("u1", "u2", "d", "l1", "l2", "delta_alpha", "alpha", "delta_alpha_paper", "alpha_paper", "force", "f1",
           "f2", "hand_s")


@lru_cache(maxsize=1)
def code_version() -> str:
    """The package version and, in a git checkout, the commit (with -dirty for local changes)."""
    root = Path(__file__).resolve().parents[2]
    try:
        out = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"], capture_output=True,
                             text=True, timeout=5)
        commit = out.stdout.strip() if out.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return f"{__version__}+{commit}" if commit else __version__


def save_trial(db: sqlite_utils.Database, record: TrialRecord, model, run: str | None = None,
               episode: int | None = None, grasp: int | None = None) -> int:
    """Store a trial and its steps in one transaction; returns the trial id. ``episode`` and
    ``grasp`` link a grasp of a several-grasp episode (``harness.episode``)."""
    figures = summary(record)
    row = {
        "noise": noise_level(record.spec), "run": run, "episode": episode, "grasp": grasp,
        "object": record.object_name, "backend": record.backend, "seed": record.seed,
        "spec": json.dumps(record.spec.to_dict()), "code_version": code_version(),
        "started": record.started, "ended": record.ended, "status": record.status, "message": record.message,
        "steps": figures["steps"], "cycles_completed": figures["cycles_completed"], "reversals": figures["reversals"],
        "reversal_log": json.dumps(record.reversals),
        **{k: figures[k] for k in ("alpha_min_deg", "alpha_max_deg", "alpha_error_rms_deg", "alpha_paper_error_rms_deg",
                                   "true_alpha_min_deg", "true_alpha_max_deg", "grasp_force_n", "wall_s", "hand_s")},
        "grasp_steps": record.grasp_steps,
        "object_contour": json.dumps(np.round(model.contour.points, 4).tolist()),
        "object_height_mm": model.height_mm,
    }
    with db.conn:
        trial_id = db["trials"].insert(row).last_pk
        db["steps"].insert_all((_step_row(trial_id, s) for s in record.steps), batch_size=200)
    return int(trial_id)


def _step_row(trial_id: int, step: StepRecord) -> dict[str, Any]:
    row = {"trial_id": trial_id, "i": step.index, "direction": step.direction, "event": step.event,
           "q": _vec(step.q), "q_cmd": _vec(step.q_cmd), "target": None if step.target is None else _vec(step.target),
           "frame": zlib.compress(np.asarray(step.frame, dtype="<u2").tobytes(), 6)}
    for name, (xk, zk) in STEP_FIELDS.items():
        value = getattr(step, name)
        row[xk], row[zk] = (None, None) if value is None else (float(value[0]), float(value[1]))
    for name in SCALARS:
        row[name] = float(getattr(step, name))
    truth = step.true_pose
    row["true_x"], row["true_z"], row["true_theta"] = truth if truth is not None else (None, None, None)
    row["pad1"], row["pad2"] = step.pad1, step.pad2
    return row


def _vec(values) -> str:
    return json.dumps([round(float(v), 6) for v in values])


#: The latest recognition result of a trial (``harness recognize`` may add more than one).
_LATEST = "(select {col} from results where results.trial_id = trials.id order by results.id desc limit 1)"


def list_trials(db: sqlite_utils.Database, object_name: str | None = None, limit: int | None = None) -> list[dict]:
    """Trials newest first, each with ``recognized``: the latest result's answer (None for
    unknown, or a trial that was never recognised)."""
    where, args = ("object = ?", [object_name]) if object_name else (None, [])
    columns = ("id, object, backend, seed, status, steps, cycles_completed, reversals, alpha_min_deg, alpha_max_deg, "
               f"alpha_error_rms_deg, wall_s, hand_s, started, {_LATEST.format(col='recognized')} as recognized")
    return list(db["trials"].rows_where(where, args, select=columns, order_by="id desc", limit=limit))


def latest_result(db: sqlite_utils.Database, trial_id: int) -> dict[str, Any]:
    """The latest recognition of a trial as the trial report has it (``recognized`` None when
    unknown; the probabilistic matcher's ``confidence``, ``posterior`` and ``grasps`` with it);
    empty when it was never recognised."""
    rows = list(db.query("select recognized, candidates, reconstruction_rms_mm, method, matcher, posterior, confidence, "
                         "grasps from results where trial_id = ? order by id desc limit 1", [trial_id]))
    if not rows:
        return {}
    row = rows[0]
    top = next((c for c in json.loads(row["candidates"] or "[]") if c.get("name") == row["recognized"]), {})
    return {"recognized": row["recognized"], "score": top.get("score"), "r2": top.get("r2"),
            "reconstruction_rms_mm": row["reconstruction_rms_mm"], "method": row["method"],
            "matcher": row["matcher"] or "paper", "confidence": row["confidence"],
            "posterior": json.loads(row["posterior"]) if row["posterior"] else None, "grasps": row["grasps"] or 1}


def load_trial(db: sqlite_utils.Database, trial_id: int, with_steps: bool = True) -> dict[str, Any]:
    """A stored trial as a dict; ``steps`` holds per-step dicts with arrays decoded."""
    try:
        row = db["trials"].get(trial_id)
    except sqlite_utils.db.NotFoundError:
        raise TrialNotFound(f"no trial {trial_id} in the database") from None
    trial = dict(row)
    trial["spec"] = json.loads(trial["spec"])
    trial["reversal_log"] = json.loads(trial["reversal_log"] or "[]")
    trial["object_contour"] = np.array(json.loads(trial["object_contour"] or "[]"))
    if with_steps:
        trial["steps"] = [_decode_step(s) for s in db["steps"].rows_where("trial_id = ?", [trial_id], order_by="i")]
    return trial


def _decode_step(row: dict[str, Any]) -> dict[str, Any]:
    step = dict(row)
    for key in ("q", "q_cmd", "target"):
        step[key] = None if step[key] is None else np.array(json.loads(step[key]))
    step["frame"] = np.frombuffer(zlib.decompress(step["frame"]), dtype="<u2")
    for name, (xk, zk) in STEP_FIELDS.items():
        x, z = step.pop(xk), step.pop(zk)
        step[name] = None if x is None else np.array([x, z])
    return step
