"""``write_report``: one folder with summary.json, the figures (PNG, SVG, PDF), report.md and index.html.

Researchers look at pictures before tables, so the page opens with the headline numbers and
the charts, then the Fig. 9 pictures and the orientation tracks, and ends with every trial in
a table (a wrong recognition and a trial that did not end ok are marked, so they can be found
by eye). summary.json is exactly ``summarise(data)``: the nightly compares it with a baseline.
"""

from __future__ import annotations

import json
from pathlib import Path

from harness.report import plots
from harness.report.data import METHODS, AlphaTrack, ReportData, TrialRow
from harness.report.render import Bullets, Gallery, Heading, Image, Paragraph, Table, html_page, markdown
from harness.report.summary import summarise

FIGURES = "figures"
TRIAL_HEADERS = ("id", "object", "method", "noise", "seed", "status", "recognised", "result", "score", "R²",
                 "error (mm)", "wall (s)")
TRIAL_NUMERIC = (True, False, False, False, True, False, False, False, True, True, True, True)


def write_report(data: ReportData, out_dir) -> dict[str, Path]:
    """Write the report into ``out_dir`` (created if needed; files there are replaced).

    Returns the paths written, by key: ``summary``, ``report_md``, ``index_html``, ``accuracy``,
    ``confusion``, ``error_by_object``, ``error_by_method``, ``reliability``, ``grasps``, and ``shape_<trial id>`` and
    ``alpha_<trial id>`` for each Fig. 9 picture and orientation track."""
    out = Path(out_dir)
    figures = out / FIGURES
    figures.mkdir(parents=True, exist_ok=True)
    summary = summarise(data)
    paths = {"summary": out / "summary.json"}
    paths["summary"].write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    paths["accuracy"] = plots.plot(plots.accuracy_figure, data, figures / "accuracy.png")
    paths["confusion"] = plots.plot(plots.confusion_figure, data, figures / "confusion.png")
    paths["error_by_object"] = plots.plot(plots.error_by_object_figure, data, figures / "error_by_object.png")
    paths["error_by_method"] = plots.plot(plots.error_by_method_figure, data, figures / "error_by_method.png")
    paths["reliability"] = plots.plot(plots.reliability_figure, data, figures / "reliability.png")
    paths["grasps"] = plots.plot(plots.grasps_figure, data, figures / "accuracy_by_grasps.png")
    for shape in data.shapes:
        paths[f"shape_{shape.trial_id}"] = plots.plot(plots.shape_figure, shape,
                                                      figures / f"shape_trial_{shape.trial_id}.png")
    for track in data.tracks:
        paths[f"alpha_{track.trial_id}"] = plots.plot(plots.alpha_figure, track,
                                                      figures / f"alpha_trial_{track.trial_id}.png")
    blocks = report_blocks(data, summary, paths)
    paths["report_md"] = out / "report.md"
    paths["report_md"].write_text(markdown(data.title, blocks, out), encoding="utf-8")
    paths["index_html"] = out / "index.html"
    paths["index_html"].write_text(html_page(data.title, blocks), encoding="utf-8")
    return paths


def report_blocks(data: ReportData, summary: dict, paths: dict[str, Path]) -> list:
    """The report's content, in reading order, for both renderers."""
    method = summary["method"]
    blocks = [Paragraph(f"Created {data.created}."), Heading("Headline"), Bullets(tuple(_headline(summary))),
              _object_table(data, summary),
              Heading("Recognition"),
              Image(paths["accuracy"], f"Recognition accuracy per object ({method} reconstruction; "
                                       "bars labelled correct/ok trials)."),
              Image(paths["confusion"], "Confusion matrix: true object (rows) against recognised model (columns), "
                                        "ok trials; colour is the fraction of the row."),
              Bullets(tuple(_open_set(summary["recognition"]))),
              Image(paths["reliability"], "Reliability diagram: share of answers right per bin of stated confidence "
                                          "(bars; dots at the bin's mean confidence, counts above); calibrated "
                                          "answers lie on the diagonal."),
              Image(paths["grasps"], "Recognition accuracy against the number of grasps a result fused."),
              Heading("Reconstruction error"),
              Image(paths["error_by_object"], "RMS distance of the reconstructed boundary points to the true contour, "
                                              "per object; each point is a trial."),
              Image(paths["error_by_method"], "The same error for every reconstruction method present, side by side.")]
    if data.shapes:
        blocks += [Heading("Reconstructed shapes (Fig. 9)"),
                   Paragraph("Model contour (light blue line), reconstructed boundary of finger f1 (red) and f2 (dark "
                             "blue), extreme points P1..P4, and the recognised model where the matcher placed it "
                             "(dashed), in the object frame of the paper's Fig. 3."),
                   Gallery(tuple(Image(paths[f"shape_{s.trial_id}"], f"Trial {s.trial_id}: {s.object}, recognised as "
                                       f"{s.recognized or 'unknown'}.") for s in data.shapes))]
    if data.tracks:
        blocks += [Heading("Object orientation"),
                   Gallery(tuple(Image(paths[f"alpha_{t.trial_id}"], _track_caption(t)) for t in data.tracks))]
    trials = sorted(data.trials, key=lambda r: (r.id, r.method))
    blocks += [Heading("Trials"),
               Table(TRIAL_HEADERS, tuple(_trial_row(r) for r in trials), numeric=TRIAL_NUMERIC,
                     row_classes=tuple(_row_class(r) for r in trials))]
    if data.notes:
        blocks += [Heading("Notes"), Bullets(tuple(data.notes))]
    return blocks


def _track_caption(track: AlphaTrack) -> str:
    against = "against the simulator's true orientation" if track.true_alpha_deg is not None else "(no ground truth)"
    return f"Trial {track.trial_id} ({track.object}): estimated orientation {against}; eq. 8 estimate in grey."


def _headline(summary: dict) -> list[str]:
    t = summary["totals"]
    statuses = ", ".join(f"{count} {status}" for status, count in t["status_counts"].items()
                         if status != "ok" and count)
    accuracy = (f"Accuracy: {_pct(t['accuracy'])} ({t['correct']} of {t['ok']} ok trials recognised as themselves, "
                f"{t['unknown']} unknown; {summary['method']} reconstruction)")
    noise = ", ".join(t["noise_levels"]) or "–"
    trials = (f"Trials: {t['n']} on {t['objects']} objects (noise: {noise}), {t['ok']} ok "
              f"({_pct(t['ok_fraction'])})")
    error = (f"Reconstruction error (RMS): median {_mm(t['reconstruction_rms_mm'])} mm, "
             f"worst trial {_mm(t['reconstruction_rms_max_mm'])} mm")
    time = f"Time: {t['wall_s']:.1f} s wall clock, {t['hand_s']:.1f} s of hand motion"
    return [accuracy, trials + (f"; not ok: {statuses}" if statuses else ""), error, time]


def _open_set(rec: dict) -> list[str]:
    cal = rec["calibration"]
    lines = [f"Enrolled objects: {_pct(rec['known_accuracy'])} right over {rec['known_ok']} ok trials",
             f"Unknown objects: recall {_pct(rec['unknown_recall'])} over {rec['unknown_ok']} ok trials, "
             f"precision of 'unknown' {_pct(rec['unknown_precision'])}"]
    if cal["rated"]:
        lines.append(f"Calibration over {cal['rated']} answers with a confidence: ECE {cal['ece']:.3f}, "
                     f"|mean confidence - share right| {cal['gap']:.3f}")
    return lines


def _object_table(data: ReportData, summary: dict) -> Table:
    """Per object: the headline method's figures, then the other methods' median errors, if any."""
    method = summary["method"]
    others = [m for m in METHODS if m != method and any(r.method == m for r in data.trials)]
    headers = ("object", "trials", "ok", "not ok", "accuracy", f"median error, {method} (mm)",
               f"max error, {method} (mm)", *(f"median error, {m} (mm)" for m in others))
    rows = []
    for name, block in summary["objects"].items():
        extra = (_mm(block["methods"].get(m, {}).get("reconstruction_rms_mm")) for m in others)
        rows.append((name, str(block["n"]), str(block["ok"]), str(block["not_ok"]), _pct(block["accuracy"]),
                     _mm(block["reconstruction_rms_mm"]), _mm(block["reconstruction_rms_max_mm"]), *extra))
    return Table(headers, tuple(rows), numeric=(False,) + (True,) * (len(headers) - 1))


def _trial_row(r: TrialRow) -> tuple[str, ...]:
    recognised = r.recognized_label if r.ok or r.recognized else "–"  # a failed trial was never matched
    return (str(r.id), r.object, r.method, r.noise, str(r.seed), r.status, recognised, _result(r),
            _num(r.score, 3), _num(r.r2, 3), _mm(r.reconstruction_rms_mm), f"{r.wall_s:.1f}")


def _result(r: TrialRow) -> str:
    if not r.ok:
        return "–"
    return "correct" if r.correct else "wrong"


def _row_class(r: TrialRow) -> str:
    return "notok" if not r.ok else ("" if r.correct else "wrong")


def _pct(value) -> str:
    return "–" if value is None else f"{100 * value:.1f} %"


def _mm(value) -> str:
    return _num(value, 3)


def _num(value, digits: int) -> str:
    return "–" if value is None else f"{value:.{digits}f}"
