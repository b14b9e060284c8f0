"""From the database to ``ReportData``: which trials, their latest recognition results, and the
figures of a few of them. The only part of ``harness.report`` that knows the schema.

A trial recognised more than once by the same method counts with its latest result; a trial that
did not end ``ok`` has no result and appears once, unrecognised. A trial of an object that is not
enrolled now (``--object-file``) is right when it was recognised as 'unknown'.
"""

from __future__ import annotations

import json
from datetime import datetime, timezone

import numpy as np
import sqlite_utils

from harness.recognition.match import Candidate
from harness.recognition.reconstruct import place_contour
from harness.report.data import DEFAULT_METHOD, AlphaTrack, ReportData, ShapeFigure, TrialRow
from harness.storage.catalog import model_names

#: Trial ids per query (well below SQLite's limit on parameters).
CHUNK = 500


def trial_rows(db: sqlite_utils.Database, since: str | None = None, objects: list[str] | None = None,
               run: str | None = None) -> list[dict]:
    where, args = ["1 = 1"], []
    if since:
        where.append("started >= ?")
        args.append(since)
    if objects:
        where.append(f"object in ({', '.join('?' * len(objects))})")
        args += list(objects)
    if run:
        where.append("run = ?")
        args.append(run)
    return list(db.query(f"select * from trials where {' and '.join(where)} order by id", args))


def latest_results(db: sqlite_utils.Database, trial_ids: list[int]) -> dict[tuple[int, str], dict]:
    found = {}
    for start in range(0, len(trial_ids), CHUNK):  # SQLite caps the number of parameters
        chunk = list(trial_ids[start:start + CHUNK])
        marks = ", ".join("?" * len(chunk))
        rows = db.query(f"select * from results where id in (select max(id) from results where trial_id in ({marks}) "
                        "group by trial_id, method)", chunk)
        found.update({(r["trial_id"], r["method"]): r for r in rows})
    return found


def collect(db: sqlite_utils.Database, title: str, since: str | None = None, objects: list[str] | None = None,
            run: str | None = None, figures_per_object: int = 2, notes: tuple[str, ...] = ()) -> ReportData:
    trials = trial_rows(db, since, objects, run)
    results = latest_results(db, [t["id"] for t in trials])
    enrolled = set(model_names(db))
    by_trial: dict[int, list[tuple[str, dict]]] = {}
    for (trial_id, method), result in results.items():
        by_trial.setdefault(trial_id, []).append((method, result))
    rows = []
    for trial in trials:
        for method, result in by_trial.get(trial["id"], [(DEFAULT_METHOD, None)]):
            rows.append(_row(trial, method, result, trial["object"] in enrolled))
    chosen: dict[str, list[int]] = {}
    for trial in trials:
        picks = chosen.setdefault(trial["object"], [])
        if trial["status"] == "ok" and (trial["id"], DEFAULT_METHOD) in results and len(picks) < figures_per_object:
            picks.append(trial["id"])
    ids = [i for picks in chosen.values() for i in picks]
    shapes = [f for f in (shape_figure(db, i, DEFAULT_METHOD) for i in ids) if f is not None]
    tracks = [alpha_track(db, i) for i in ids]
    created = datetime.now(timezone.utc).isoformat(timespec="seconds")
    return ReportData(title=title, created=created, trials=rows, shapes=shapes, tracks=tracks, notes=list(notes))


def _row(trial: dict, method: str, result: dict | None, enrolled: bool) -> TrialRow:
    candidates = json.loads(result["candidates"]) if result and result["candidates"] else []
    best = candidates[0] if candidates else {}
    return TrialRow(
        id=trial["id"], object=trial["object"], seed=trial["seed"], status=trial["status"],
        recognized=result["recognized"] if result else None, score=best.get("score"), r2=best.get("r2"),
        reconstruction_rms_mm=result["reconstruction_rms_mm"] if result else None, method=method,
        noise=trial.get("noise") or "default", wall_s=trial["wall_s"] or 0.0, hand_s=trial["hand_s"] or 0.0,
        started=trial["started"], alpha_error_rms_deg=trial["alpha_error_rms_deg"], enrolled=enrolled,
        confidence=result.get("confidence") if result else None, grasps=(result.get("grasps") if result else None) or 1)


def shape_figure(db: sqlite_utils.Database, trial_id: int, method: str = DEFAULT_METHOD) -> ShapeFigure | None:
    """Fig. 9 of one trial: the true contour (sim), the reconstructed points, the extremes, and
    the recognised model where the matcher placed it."""
    sig_rows = list(db["signatures"].rows_where("trial_id = ? and method = ?", [trial_id, method]))
    if not sig_rows:
        return None
    sig = json.loads(sig_rows[0]["data"])
    trial = db["trials"].get(trial_id)
    first = next(db["steps"].rows_where("trial_id = ? and i = 0", [trial_id]), None)
    model = None
    if first is not None and first["true_theta"] is not None and trial["object_contour"]:
        pose = (first["true_x"], first["true_z"], first["true_theta"])
        model = place_contour(np.array(json.loads(trial["object_contour"])), pose, (first["s1x"], first["s1z"])) * 1000.0
    results = latest_results(db, [trial_id]).get((trial_id, method))
    recognized, matched = None, None
    if results and results["recognized"]:
        recognized = results["recognized"]
        candidates = json.loads(results["candidates"])
        contour_rows = list(db["models"].rows_where("name = ?", [recognized]))
        if candidates and contour_rows and "rotation" in candidates[0]:
            placement = Candidate.from_dict(candidates[0])
            matched = placement.unplace(np.array(json.loads(contour_rows[0]["contour"])))
    return ShapeFigure(trial_id=trial_id, object=trial["object"], recognized=recognized, model_contour_mm=model,
                       f1_mm=np.array(sig["curve1_mm"]), f2_mm=np.array(sig["curve2_mm"]),
                       extremes_mm=np.array(sig["extremes_mm"]), matched_contour_mm=matched,
                       enrolled=trial["object"] in model_names(db))


def alpha_track(db: sqlite_utils.Database, trial_id: int) -> AlphaTrack:
    steps = list(db.query("select i, alpha, alpha_paper, true_theta from steps where trial_id = ? order by i", [trial_id]))
    trial = db["trials"].get(trial_id)
    truth = None
    if steps and all(s["true_theta"] is not None for s in steps):
        theta = np.unwrap(np.array([s["true_theta"] for s in steps]))
        truth = np.degrees(theta - theta[0])
    return AlphaTrack(trial_id=trial_id, object=trial["object"], step=np.array([s["i"] for s in steps]),
                      alpha_deg=np.degrees([s["alpha"] for s in steps]), true_alpha_deg=truth,
                      alpha_paper_deg=np.degrees([s["alpha_paper"] for s in steps]),
                      reported=json.loads(trial["spec"] or "{}").get("manipulation", {}).get("estimator", "rolling"))
