"""The numbers of a report (``summarise``) and the nightly's verdict on them (``compare``).

``summarise`` turns a ``ReportData`` into a JSON-ready dict, the content of ``summary.json``:

* ``objects[name]``: ``n`` trials, how many were ``ok`` / ``not_ok`` (and ``status_counts``),
  ``accuracy`` (the fraction of *ok* trials recognised as themselves; 'unknown' is wrong; None
  when no trial was ok), ``reconstruction_rms_mm`` (median over ok trials) and its max, and
  ``methods[m]`` with the same figures for each reconstruction method present;
* ``totals``: the same pooled over all objects, the noise levels run, and the wall and hand
  time spent;
* ``confusion``: true object x recognised counts over ok trials, 'unknown' the last column;
* ``recognition``: accuracy on enrolled objects, unknown precision and recall, accuracy by the
  number of grasps fused, and the calibration of the probabilistic matcher's confidence
  (reliability bins, expected calibration error, gap).
* ``cells``: object -> noise level -> seed -> that trial's outcome, for the nightly's
  like-with-like comparison (``harness.report.cells``).

Only ok trials count towards accuracy and error: a dropped or aborted trial covered a different
stretch of boundary (or none), so its numbers say little about recognition. The not-ok ones are
counted instead, and ``compare`` treats a fall in the ok fraction as a regression, so a change
that makes trials fail cannot hide behind an accuracy computed over the survivors.

The headline figures are those of one method (``DEFAULT_METHOD``, 'paper', when present): a trial
reconstructed by both methods appears once per method, and mixing them would count it twice.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass
from statistics import median

from harness.errors import ConfigError
from harness.recognition.calibration import calibration_gap, expected_calibration_error, reliability
from harness.text import plural
from harness.report.cells import cells
from harness.report.data import DEFAULT_METHOD, METHODS, STATUSES, UNKNOWN, ReportData, TrialRow

SCHEMA = 1
_DIGITS = 6
_EPS = 1e-9


def primary_method(trials) -> str:
    """The method whose figures are the headline ones: the default when any trial has it."""
    present = {row.method for row in trials}
    if DEFAULT_METHOD in present or not present:
        return DEFAULT_METHOD
    return next(m for m in METHODS if m in present)


def summarise(data: ReportData, method: str | None = None) -> dict:
    """The report's numbers as a JSON-ready dict (see the module docstring for the keys)."""
    method = method or primary_method(data.trials)
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
    objects = {}
    for name in data.objects:
        rows = [r for r in data.trials if r.object == name]
        block = _stats([r for r in rows if r.method == method])
        block["methods"] = {m: _stats([r for r in rows if r.method == m]) for m in METHODS
                            if any(r.method == m for r in rows)}
        block.update(_times(rows))
        objects[name] = block
    primary = [r for r in data.trials if r.method == method]
    totals = _stats(primary)
    totals.update(objects=len(objects), ok_fraction=_round(totals["ok"] / totals["n"]) if totals["n"] else None,
                  noise_levels=sorted({r.noise for r in primary}), **_times(data.trials))
    true, recognised, counts = confusion(data.trials, method)
    return {"schema": SCHEMA, "title": data.title, "created": data.created, "method": method,
            "objects": objects, "totals": totals,
            "confusion": {"true": true, "recognised": recognised, "counts": counts},
            "recognition": recognition_summary(primary),
            "cells": cells(primary)}


def recognition_summary(rows: list[TrialRow]) -> dict:
    """Open-set figures over ok trials: accuracy on enrolled objects, unknown precision and
    recall, accuracy by grasps fused, and the calibration of the stated confidence (reliability
    bins, ECE, gap) over the results that have one."""
    ok = [r for r in rows if r.ok]
    known, novel = [r for r in ok if r.enrolled], [r for r in ok if not r.enrolled]
    said_unknown = [r for r in ok if r.recognized is None]
    rated = [r for r in ok if r.confidence is not None]
    confidence, right = [r.confidence for r in rated], [r.correct for r in rated]
    by_grasps = {}
    for n in sorted({r.grasps for r in ok}):
        group = [r for r in ok if r.grasps == n]
        by_grasps[str(n)] = {"ok": len(group), "correct": sum(r.correct for r in group),
                             "accuracy": _round(sum(r.correct for r in group) / len(group))}
    return {
        "known_ok": len(known), "known_accuracy": _ratio(sum(r.correct for r in known), len(known)),
        "unknown_ok": len(novel),
        "unknown_precision": _ratio(sum(not r.enrolled for r in said_unknown), len(said_unknown)),
        "unknown_recall": _ratio(sum(r.recognized is None for r in novel), len(novel)),
        "by_grasps": by_grasps,
        "calibration": {"rated": len(rated), "ece": _opt_round(expected_calibration_error(confidence, right)),
                        "gap": _opt_round(calibration_gap(confidence, right)),
                        "mean_confidence": _opt_round(sum(confidence) / len(confidence)) if rated else None,
                        "bins": [b.to_dict() for b in reliability(confidence, right) if b.count]},
    }


def _ratio(part: int, whole: int) -> float | None:
    return _round(part / whole) if whole else None


def _opt_round(value: float | None) -> float | None:
    return None if value is None else _round(value)


def confusion(trials, method: str) -> tuple[list[str], list[str], list[list[int]]]:
    """Counts of ok trials by (true object, recognised label): rows are the true objects in
    order of appearance, columns those objects, then any other model recognised, then 'unknown'."""
    ok = [r for r in trials if r.method == method and r.ok]
    true = list(dict.fromkeys(r.object for r in trials if r.method == method))
    others = sorted({r.recognized for r in ok if r.recognized is not None} - set(true))
    recognised = true + others + [UNKNOWN]
    pairs = Counter((r.object, r.recognized_label) for r in ok)
    return true, recognised, [[pairs[(t, c)] for c in recognised] for t in true]


def _stats(rows: list[TrialRow]) -> dict:
    ok = [r for r in rows if r.ok]
    errors = [r.reconstruction_rms_mm for r in ok if r.reconstruction_rms_mm is not None]
    correct = sum(r.correct for r in ok)
    statuses = Counter(r.status for r in rows)
    return {
        "n": len(rows), "ok": len(ok), "not_ok": len(rows) - len(ok),
        "status_counts": {s: statuses[s] for s in STATUSES},
        "correct": correct, "unknown": sum(r.recognized is None for r in ok),
        "accuracy": _round(correct / len(ok)) if ok else None,
        "reconstruction_rms_mm": _median(errors), "reconstruction_rms_max_mm": _round(max(errors)) if errors else None,
        "score_median": _median([r.score for r in ok if r.score is not None]),
        "r2_median": _median([r.r2 for r in ok if r.r2 is not None]),
        "alpha_error_rms_deg_median": _median([r.alpha_error_rms_deg for r in ok if r.alpha_error_rms_deg is not None]),
    }


def _times(rows) -> dict:
    """Time belongs to the trial, not to a method: each trial id is counted once."""
    by_id = {r.id: r for r in rows}
    return {"wall_s": _round(sum(r.wall_s for r in by_id.values())),
            "hand_s": _round(sum(r.hand_s for r in by_id.values()))}


def _median(values) -> float | None:
    return _round(median(values)) if values else None


def _round(value: float) -> float:
    return round(float(value), _DIGITS)


@dataclass(frozen=True)
class RegressionThresholds:
    """How much worse than the baseline an object may get before the nightly fails.

    accuracy_drop: allowed fall in an object's accuracy (a fraction; 0.0 = any drop fails).
    error_growth_mm: allowed growth of an object's median reconstruction RMS error, in mm.
    error_growth_ratio: allowed current/baseline ratio of that error. The error regresses when
        it grows past *either* limit; set a limit to ``float('inf')`` to switch it off.
    ok_fraction_drop: allowed fall in the fraction of an object's trials that ended 'ok'
        (accuracy counts ok trials only, so without this a crash would pass unseen).
    An object of the baseline missing from the run is always a regression.
    """

    accuracy_drop: float = 0.0
    error_growth_mm: float = 0.25
    error_growth_ratio: float = 1.2
    ok_fraction_drop: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)


def compare(current: dict, baseline: dict, thresholds: RegressionThresholds | None = None) -> list[str]:
    """Every way ``current`` is worse than ``baseline`` (both ``summarise`` dicts, e.g. read back
    from summary.json), one sentence each naming the object; an empty list when nothing got worse.
    A baseline that is not such a summary raises ``ConfigError`` (the user chose the file)."""
    limits = thresholds or RegressionThresholds()
    for name, summary in (("current", current), ("baseline", baseline)):
        if not isinstance(summary, dict) or not isinstance(summary.get("objects"), dict):
            raise ConfigError(f"the {name} summary has no 'objects' table; is it a report's summary.json?")
        if summary.get("schema", SCHEMA) != SCHEMA:
            raise ConfigError(f"the {name} summary has schema {summary['schema']}; this harness reads {SCHEMA}")
    found = []
    cur_method, base_method = current.get("method"), baseline.get("method")
    if cur_method != base_method:
        found.append(f"the run's headline method is {cur_method!r} but the baseline's is {base_method!r}: "
                     "their numbers are not comparable")
    for name, base in baseline["objects"].items():
        cur = current["objects"].get(name)
        if cur is None or not cur.get("n"):
            found.append(f"{name}: missing from this run (the baseline had {plural(base.get('n', 0), 'trial')})")
            continue
        found.extend(f"{name}: {text}" for text in _object_regressions(cur, base, limits))
    return found


def _object_regressions(cur: dict, base: dict, limits: RegressionThresholds) -> list[str]:
    found = []
    cur_ok, base_ok = _fraction(cur), _fraction(base)
    if base_ok is not None and cur_ok is not None and base_ok - cur_ok > limits.ok_fraction_drop + _EPS:
        found.append(f"ok trials fell from {base_ok:.1%} to {cur_ok:.1%} ({cur['not_ok']} of {cur['n']} not ok; "
                     f"allowed drop {limits.ok_fraction_drop:.1%})")
    cur_acc, base_acc = cur.get("accuracy"), base.get("accuracy")
    if base_acc is not None and cur_acc is None:
        found.append(f"no ok trial to measure accuracy (baseline {base_acc:.1%})")
        return found
    if base_acc is not None and base_acc - cur_acc > limits.accuracy_drop + _EPS:
        found.append(f"accuracy fell from {base_acc:.1%} to {cur_acc:.1%} ({cur['correct']} of {cur['ok']} ok trials "
                     f"recognised; allowed drop {limits.accuracy_drop:.1%})")
    cur_err, base_err = cur.get("reconstruction_rms_mm"), base.get("reconstruction_rms_mm")
    if base_err is not None and cur_err is None:
        found.append(f"reconstruction error not measured in this run (baseline {base_err:.3f} mm)")
    elif base_err is not None:
        growth = cur_err - base_err
        too_far = growth > limits.error_growth_mm + _EPS
        too_many_times = base_err > 0 and cur_err / base_err > limits.error_growth_ratio + _EPS
        if too_far or too_many_times:
            ratio = f"x{cur_err / base_err:.2f}" if base_err > 0 else "from zero"
            found.append(f"reconstruction error (median RMS) grew from {base_err:.3f} mm to {cur_err:.3f} mm "
                         f"(+{growth:.3f} mm, {ratio}; allowed +{limits.error_growth_mm:g} mm "
                         f"or x{limits.error_growth_ratio:g})")
    return found


def _fraction(block: dict) -> float | None:
    return block["ok"] / block["n"] if block.get("n") else None
