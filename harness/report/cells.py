"""The nightly's like-with-like comparison: per (object, noise level), over the seeds both runs share.

Pooling a run's trials per object made a change of plan read as a regression (a baseline with
``--noise none`` against a run with ``none,default,high``: the noisy trials pull the pooled
accuracy down) and let a real regression at one noise level hide in the pool. So ``summarise``
also writes ``cells``: object -> noise level -> seed -> that trial's outcome, and ``compare_cells``
judges each cell both runs have, over their common seeds, with the same thresholds as before.
A cell only one run has is named as not compared; an object of the baseline missing from the run
is still a regression.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from harness.text import plural


def cells(rows) -> dict:
    """``{object: {noise: {seed: {"status", "correct", "reconstruction_rms_mm"}}}}`` of trial rows
    (one method's); seeds as strings, as JSON keys are."""
    out: dict = {}
    for r in rows:
        out.setdefault(r.object, {}).setdefault(r.noise, {})[str(r.seed)] = {
            "status": r.status, "correct": bool(r.ok and r.correct), "reconstruction_rms_mm": r.reconstruction_rms_mm}
    return out


def cell_block(outcomes: list[dict]) -> dict:
    """The figures ``summary._object_regressions`` judges, over some trials of one cell."""
    from statistics import median

    ok = [o for o in outcomes if o["status"] == "ok"]
    errors = [o["reconstruction_rms_mm"] for o in ok if o["reconstruction_rms_mm"] is not None]
    correct = sum(o["correct"] for o in ok)
    return {"n": len(outcomes), "ok": len(ok), "not_ok": len(outcomes) - len(ok), "correct": correct,
            "accuracy": correct / len(ok) if ok else None,
            "reconstruction_rms_mm": median(errors) if errors else None}


@dataclass
class Comparison:
    """What the nightly found: regressions (exit 1), cells it could not compare (said, not
    failed), and the cells it did compare (recorded in nightly.json)."""

    regressions: list[str] = field(default_factory=list)
    not_compared: list[str] = field(default_factory=list)
    compared: list[dict] = field(default_factory=list)


def compare_cells(current: dict, baseline: dict, thresholds=None) -> Comparison:
    """Compare two ``summarise`` dicts cell by cell (see the module docstring). A baseline
    written before cells existed is compared per object, pooled, as it used to be, and said so."""
    from harness.report.summary import RegressionThresholds, _object_regressions, compare

    limits = thresholds or RegressionThresholds()
    pooled = compare(current, baseline, limits)  # also checks both are summaries
    if not isinstance(baseline.get("cells"), dict) or not isinstance(current.get("cells"), dict):
        return Comparison(pooled, ["the baseline has no per-noise-level cells (an older summary.json): "
                                   "compared per object, all noise levels and seeds pooled"])
    result = Comparison()
    result.regressions += [text for text in pooled if ": missing from this run" in text or "headline method" in text]
    cur_cells, base_cells = current["cells"], baseline["cells"]
    for name in sorted(set(cur_cells) | set(base_cells)):
        if name not in cur_cells:
            continue  # a regression already: missing from this run
        if name not in base_cells:
            result.not_compared.append(f"{name}: not in the baseline; not compared")
            continue
        for noise in sorted(set(cur_cells[name]) | set(base_cells[name])):
            _compare_cell(result, name, noise, cur_cells[name].get(noise), base_cells[name].get(noise), limits,
                          _object_regressions)
    return result


def _compare_cell(result: Comparison, name: str, noise: str, cur: dict | None, base: dict | None, limits,
                  judge) -> None:
    if base is None:
        result.not_compared.append(f"{name}: the baseline has no {noise!r} noise level; not compared")
        return
    if cur is None:
        result.not_compared.append(f"{name}: this run has no {noise!r} noise level (the baseline has); not compared")
        return
    seeds = sorted(set(cur) & set(base), key=int)
    if not seeds:
        result.not_compared.append(f"{name} at noise {noise!r}: no seed in common with the baseline; not compared")
        return
    result.compared.append({"object": name, "noise": noise, "seeds": [int(s) for s in seeds]})
    over = f"over {plural(len(seeds), 'shared seed')}"
    for text in judge(cell_block([cur[s] for s in seeds]), cell_block([base[s] for s in seeds]), limits):
        result.regressions.append(f"{name} at noise {noise!r}: {text} ({over})")
