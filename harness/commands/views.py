"""How a trial reads in a table: shared by ``harness trial`` (just run) and ``harness show`` (stored)."""

from __future__ import annotations

from harness.recognition.posterior import UNKNOWN
from harness.text import plural


def _deg(r: dict, key: str) -> str:
    return "n/a" if r.get(key) is None else f"{r[key]:+.1f} deg"


def trial_rows(r: dict, where) -> list[tuple[str, str]]:
    """Rows of the trial table from a trial's report (``runner``) or stored row (``store``)."""
    estimator = r.get("estimator") or "rolling"
    rows = [("object", r["object"]), ("status", r["status"] + (f" ({r['message']})" if r.get("message") else "")),
            ("steps", f"{plural(r['steps'], 'move')}, {plural(r['cycles_completed'], 'cycle')}, "
                      f"{plural(r['reversals'], 'reversal')}"),
            (f"rotation ({'eq. 8' if estimator == 'paper' else 'estimate'})",
             f"{_deg(r, 'alpha_min_deg')} .. {_deg(r, 'alpha_max_deg')}")]
    if r.get("true_alpha_min_deg") is not None:
        rows.append(("rotation (true)", f"{_deg(r, 'true_alpha_min_deg')} .. {_deg(r, 'true_alpha_max_deg')}"))
        rows.append(("alpha error (RMS)", _alpha_error(r, estimator)))
    if "recognized" in r:
        found = r["recognized"] or "unknown"
        detail = "" if r.get("score") is None or r.get("r2") is None else f" (score {r['score']:.2f}, R^2 {r['r2']:.2f})"
        if r.get("confidence") is not None:
            detail = _confidence(r)
        if r.get("not_recognized"):
            found, detail = "not recognised", f" ({r['not_recognized']})"
        rows.insert(1, ("recognised", found + detail))
        if r.get("reconstruction_rms_mm") is not None:
            rows.append(("reconstruction error", f"{r['reconstruction_rms_mm']:.2f} mm RMS ({r['method']} method)"))
    rows.append(("time", _time(r)))
    if r.get("dead_cells"):
        rows.append(("dead cells", _dead_cells(r["dead_cells"])))
    rows.append(("stored", f"trial {r['trial_id']} in {where}"))
    if r.get("picture"):
        rows.append(("picture", r["picture"]))
    return rows


def most_probable_model(r: dict) -> tuple[str, float] | None:
    """For an answer left unknown, the most probable model of its posterior and its probability
    (the first of equals, in the posterior's order); None when a model was named or none is listed."""
    models = {n: p for n, p in (r.get("posterior") or {}).items() if n != UNKNOWN}
    if r.get("recognized") or not models:
        return None
    leader = max(models, key=models.get)
    return leader, models[leader]


def _confidence(r: dict) -> str:
    """The probabilistic answer's confidence, and for unknown the leading model beside it: an
    unknown at 0.06 means a model leads at about 0.94 but short of ``match.confidence``, which
    the bare figure does not say."""
    grasps = plural(r.get("grasps") or 1, "grasp")
    best = most_probable_model(r)
    if best is None:
        return f" (confidence {r['confidence']:.2f}, {grasps})"
    leader, p = best
    if p > r["confidence"]:
        return f" ({leader} leads at {p:.2f}, below match.confidence; {grasps})"
    return f" (confidence {r['confidence']:.2f}; {leader} next at {p:.2f}; {grasps})"


def _dead_cells(found: dict) -> str:
    """'finger0_distal row 5 col 2; ...': the cells the frames showed dead, filled in for the
    contact estimate (``harness.dead_cells``)."""
    return "; ".join(f"{pad} " + ", ".join(f"row {r} col {c}" for r, c in cells) for pad, cells in found.items())


def _time(r: dict) -> str:
    """Wall time beside the hand's: simulated on ``sim`` (the joints move at the hand's speed),
    the wall clock on ``real``."""
    if r.get("backend") == "sim":
        return f"{r['wall_s']:.1f} s here, {r['hand_s']:.1f} s of simulated hand time"
    return f"{r['wall_s']:.1f} s here, {r['hand_s']:.1f} s on the hand"


def _alpha_error(r: dict, estimator: str) -> str:
    """The reported estimator's error first, the other one's in brackets."""
    if estimator == "paper":
        rolling = r.get("alpha_rolling_error_rms_deg")
        other = "" if rolling is None else f" (rolling estimator: {rolling:.2f})"
        return f"{r['alpha_error_rms_deg']:.1f} deg, eq. 8{other}"
    return f"{r['alpha_error_rms_deg']:.2f} deg (eq. 8: {r['alpha_paper_error_rms_deg']:.1f})"
