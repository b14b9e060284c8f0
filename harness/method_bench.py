"""``harness bench --only methods``: the four reconstruction methods on the same trials.

Runs Table II x seeds 1..3 and five further shapes (so that no method is judged on the three
objects it was tuned on) x seeds 1..2 into a scratch database, then reconstructs and matches
every ok trial by each method against the same eight enrolled models, and reports per method
the median reconstruction RMS per object (against the true contour: truth scores, it never
estimates), recognition right / total, the fraction of steps where eqs. 9-16 fell back, and
what one ``smooth`` reconstruction costs. ``compare_methods`` does the same on trials already
stored, so the numbers can be re-measured without running the hand again.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import sqlite_utils

from harness.recognition.reconstruct import METHODS, TrialSteps, reconstruct

TABLE_II = ("cylinder", "ellipse", "object-1")
#: Further shapes: name, family, parameters (mm).
OTHER_SHAPES = (("wide-ellipse", "ellipse", {"a": 40.0, "b": 28.0}),
                ("rrect", "rounded-rect", {"w": 60.0, "h": 48.0, "r": 14.0}),
                ("hexagon", "polygon", {"n": 6.0, "r": 40.0, "fillet": 8.0}),
                ("squircle", "superellipse", {"a": 36.0, "b": 30.0, "n": 3.0}),
                ("bean", "bean", {}))
#: The recognition column compares reconstructions, so it uses one matcher for all of them: the
#: paper's R^2 test, which names a best model on one grasp (the probabilistic matcher answers
#: unknown when near neighbours are enrolled; ``harness.zoo_bench`` measures it).
MATCHER = "paper"
#: ``paper`` with eqs. 9-16 taken strictly, the way it was before the near-tangent case.
STRICT = "paper-strict"


def compare_methods(db: sqlite_utils.Database, trial_ids: list[int] | None = None) -> dict[str, Any]:
    """Every method on every ok sim trial (or those given) of ``db``; nothing is stored."""
    from harness.recognize import recognize_steps
    from harness.spec import MatchSpec
    from harness.storage.store import load_trial

    ids = trial_ids or [r["id"] for r in db.query("select id from trials where status = 'ok' order by id")]
    rows = []
    for trial_id in ids:
        trial = load_trial(db, trial_id)
        for method in METHODS:
            spec = MatchSpec(method=method, matcher=MATCHER)
            result = recognize_steps(db, trial["steps"], spec, method, trial["object_contour"])
            rows.append({"trial_id": trial_id, "object": trial["object"], "seed": trial["seed"], "method": method,
                         "rms_mm": result["reconstruction_rms_mm"], "right": result["recognized"] == trial["object"],
                         "recognized": result["recognized"], "fallback": result["fallback_fraction"]})
        steps = TrialSteps.from_steps(trial["steps"])
        rows.append({"trial_id": trial_id, "object": trial["object"], "seed": trial["seed"], "method": STRICT,
                     **_strict_paper(db, steps, trial["object"], trial["object_contour"])})
        start = time.perf_counter()
        reconstruct(steps, "smooth")
        rows.append({"trial_id": trial_id, "object": trial["object"], "method": "smooth-time",
                     "ms": 1000 * (time.perf_counter() - start)})
    return summarise_rows(rows)


def _strict_paper(db, steps: TrialSteps, name: str, contour_mm) -> dict[str, Any]:
    """``paper`` with eqs. 9-16 taken strictly (no tangent case): what it was before, for the
    before/after of the fallback fraction."""
    from harness.recognition.match import match
    from harness.recognition.reconstruct import reconstruction_rms
    from harness.recognition.signature import signature
    from harness.spec import MatchSpec
    from harness.storage.catalog import model_index

    spec = MatchSpec(method="paper")
    recon = reconstruct(steps, "paper", tangent_tolerance=0.0)
    found = match(signature(recon), model_index(db, spec.spacing_mm), spec)
    return {"rms_mm": round(reconstruction_rms(recon, steps, contour_mm), 4), "right": found.recognized == name,
            "recognized": found.recognized, "fallback": recon.fallback_fraction}


def summarise_rows(rows: list[dict]) -> dict[str, Any]:
    """Per method: median RMS per object, over Table II and over the others; right / total (each)
    and the misses;
    the fallback fraction's median and range; ``smooth``'s time per trial."""
    out: dict[str, Any] = {"methods_trials": len({r["trial_id"] for r in rows})}
    by_object: dict[str, dict[str, float]] = {}
    for method in (*METHODS, STRICT):
        mine = [r for r in rows if r["method"] == method]
        if not mine:
            continue
        for name in sorted({r["object"] for r in mine}):
            by_object.setdefault(name, {})[method] = _median([r["rms_mm"] for r in mine if r["object"] == name])
        out[f"{method}_rms_mm_table_ii"] = _median([r["rms_mm"] for r in mine if r["object"] in TABLE_II])
        out[f"{method}_rms_mm_others"] = _median([r["rms_mm"] for r in mine if r["object"] not in TABLE_II])
        for part, chosen in (("table_ii", [r for r in mine if r["object"] in TABLE_II]),
                             ("others", [r for r in mine if r["object"] not in TABLE_II])):
            out[f"{method}_right_{part}"] = f"{sum(r['right'] for r in chosen)}/{len(chosen)}"
        out[f"{method}_misses"] = [f"{r['object']} seed {r.get('seed')} -> {r.get('recognized') or 'unknown'}"
                                   for r in mine if not r["right"]]
        fallbacks = [r["fallback"] for r in mine if r["fallback"] is not None]
        if fallbacks:
            out[f"{method}_fallback_median"] = round(float(np.median(fallbacks)), 3)
            out[f"{method}_fallback_range"] = f"{min(fallbacks):.2f}-{max(fallbacks):.2f}"
    times = [r["ms"] for r in rows if r["method"] == "smooth-time"]
    if times:
        out["smooth_ms_median"] = round(float(np.median(times)), 1)
        out["smooth_ms_max"] = round(float(np.max(times)), 1)
    out["methods_rms_mm_by_object"] = by_object
    return out


def _median(values) -> float | None:
    values = [v for v in values if v is not None]
    return round(float(np.median(values)), 3) if values else None


def bench_methods(table_ii_seeds: int = 3, other_seeds: int = 2) -> dict[str, Any]:
    """The trials of the module note in a scratch database, then ``compare_methods`` on them."""
    import tempfile
    from pathlib import Path

    from harness.recognition.enroll import from_shape
    from harness.recognition.models import find_builtin
    from harness.runner import run_and_store
    from harness.spec import TrialSpec
    from harness.storage.catalog import add_model
    from harness.storage.db import open_db

    spec = TrialSpec()
    with tempfile.TemporaryDirectory() as scratch:
        db = open_db(Path(scratch) / "methods.sqlite")
        models = [(find_builtin(name), table_ii_seeds) for name in TABLE_II]
        for name, kind, params in OTHER_SHAPES:
            model = from_shape(name, kind, params)
            add_model(db, model)
            models.append((model, other_seeds))
        for model, seeds in models:
            for seed in range(1, seeds + 1):
                run_and_store(db, "sim", model, spec, seed)
        out = compare_methods(db)
        db.conn.close()
    return out


def main(argv: list[str] | None = None) -> None:
    """``python -m harness.method_bench DB [TRIAL_ID ...]``: ``compare_methods`` on stored trials, as JSON."""
    import json
    import sys

    from harness.storage.db import open_db

    args = sys.argv[1:] if argv is None else argv
    print(json.dumps(compare_methods(open_db(args[0]), [int(a) for a in args[1:]] or None), indent=1))


if __name__ == "__main__":
    main()
