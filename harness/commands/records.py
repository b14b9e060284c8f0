"""``harness trials`` and ``harness show``: the stored trial records, listed or one at a time."""

from __future__ import annotations

import click

from harness.cli_util import columns, db_option, emit, json_option, table
from harness.commands.options import TRIAL_ID
from harness.commands.views import trial_rows

#: The step columns ``show --steps`` prints (``--json`` has them all): name, unit, how to print.
STEP_COLUMNS = (("i", "", "{:d}"), ("direction", "", "{:+d}"), ("event", "", "{}"),
                ("alpha", "deg", "{:+.2f}"), ("alpha_paper", "deg", "{:+.2f}"), ("true_theta", "deg", "{:+.2f}"),
                ("d", "mm", "{:.2f}"), ("force", "N", "{:.2f}"), ("f1", "N", "{:.2f}"), ("f2", "N", "{:.2f}"),
                ("pad1", "", "{}"), ("pad2", "", "{}"))
#: Stored in radians and metres; shown in degrees and millimetres.
STEP_SCALE = {"alpha": "deg", "alpha_paper": "deg", "true_theta": "deg", "d": "mm"}


@click.command("trials")
@click.option("--object", "object_name", default=None, metavar="NAME", help="Only trials of this object.")
@click.option("--limit", type=click.IntRange(min=1, max=2**62), default=None, help="At most this many, newest first.")
@db_option
@json_option
def trials_command(object_name, limit, db_path, as_json) -> None:
    """List stored trials, newest first, with what each was recognised as (--json: an array of
    rows; "recognized" is null for unknown or a trial that was not recognised).

    \b
    Example:
        harness trials --object cylinder --limit 10
    """
    from harness.storage.db import open_db
    from harness.storage.store import list_trials

    rows = list_trials(open_db(db_path), object_name, limit)
    header = ("id", "object", "recognised as", "backend", "seed", "status", "moves", "cycles", "alpha range (deg)",
              "alpha error (deg)", "started")
    emit(rows, as_json, lambda rows: columns("Trials", header, [_trial_row(r) for r in rows]))


def _trial_row(r: dict) -> tuple[str, ...]:
    alpha = "" if r["alpha_min_deg"] is None else f"{r['alpha_min_deg']:+.1f}..{r['alpha_max_deg']:+.1f}"
    err = "" if r["alpha_error_rms_deg"] is None else f"{r['alpha_error_rms_deg']:.2f}"
    found = "" if r["status"] != "ok" else r["recognized"] or "unknown"
    return (str(r["id"]), r["object"], found, r["backend"], str(r["seed"]), r["status"], str(r["steps"]),
            str(r["cycles_completed"]), alpha, err, r["started"])


@click.command()
@click.argument("trial_id", type=TRIAL_ID)
@click.option("--steps", "with_steps", is_flag=True,
              help="Also every step: a table of the main columns (--json or --csv: all of them).")
@click.option("--csv", "as_csv", is_flag=True, help="With --steps: the steps as CSV on stdout, units in the header.")
@db_option
@json_option
def show(trial_id, with_steps, as_csv, db_path, as_json) -> None:
    """Print one stored trial (and with --steps its steps; --json: one object, "moves" the count
    of moves, "steps" the list of steps with --steps, "recognized" null for unknown).

    \b
    Example:
        harness show 1
        harness show 1 --steps --csv > steps.csv
    """
    from harness.storage.db import open_db, resolve_path
    from harness.storage.store import latest_result, load_trial

    if as_csv and (as_json or not with_steps):
        raise click.UsageError("--csv goes with --steps, and not with --json")
    db = open_db(db_path)
    trial = load_trial(db, trial_id, with_steps=False)
    moves = trial["steps"]  # the stored count; "steps" in the JSON is the steps themselves (--steps)
    data = {k: v for k, v in trial.items() if k not in ("object_contour", "steps")}
    data["moves"] = moves
    data["estimator"] = trial["spec"].get("manipulation", {}).get("estimator", "rolling")
    data.update(latest_result(db, trial_id))
    if with_steps:
        data["steps"] = [_jsonable(step) for step in load_trial(db, trial_id)["steps"]]
    if as_csv:
        _steps_csv(data["steps"])
        return

    def human(d):
        table(f"Trial {d['id']}", trial_rows({**d, "steps": moves, "trial_id": d["id"]}, resolve_path(db_path)))
        if with_steps:
            columns(f"Steps of trial {d['id']}", _step_header(), [_step_cells(s) for s in d["steps"]])

    emit(data, as_json, human)


def _step_header() -> tuple[str, ...]:
    return tuple(f"{name} ({unit})" if unit else name for name, unit, _ in STEP_COLUMNS)


def _step_value(step: dict, name: str):
    import math

    value = step.get(name)
    if value is None:
        return None
    if STEP_SCALE.get(name) == "deg":
        return math.degrees(value)
    if STEP_SCALE.get(name) == "mm":
        return value * 1000.0
    return value


def _step_cells(step: dict) -> tuple[str, ...]:
    cells = []
    for name, _, form in STEP_COLUMNS:
        value = _step_value(step, name)
        cells.append("" if value is None else form.format(value))
    return tuple(cells)


def _steps_csv(steps: list[dict]) -> None:
    """Every scalar column of the steps, with the stored units (m, rad, N, s) in the header."""
    import csv
    import sys

    from harness.storage.store import STEP_UNITS

    if not steps:
        return
    names = [k for k in steps[0] if k != "trial_id"]
    sizes = {n: max((len(s[n]) for s in steps if isinstance(s.get(n), list)), default=0) for n in names}
    header = []
    for n in names:
        unit = f"_{STEP_UNITS[n]}" if STEP_UNITS.get(n) else ""
        parts = ("x", "z") if sizes[n] == 2 else tuple(str(k) for k in range(sizes[n]))
        header += [f"{n}{unit}"] if not sizes[n] else [f"{n}_{p}{unit}" for p in parts]
    writer = csv.writer(sys.stdout, lineterminator="\n")
    writer.writerow(header)
    for step in steps:
        row = []
        for n in names:
            value = step.get(n)
            if sizes[n]:
                row += list(value) if isinstance(value, list) else [""] * sizes[n]
            else:
                row.append("" if value is None else value)
        writer.writerow(row)


def _jsonable(step: dict) -> dict:
    import numpy as np

    out = {}
    for key, value in step.items():
        if key == "frame":
            out["frame_nonzero"] = int(np.count_nonzero(value))
        elif isinstance(value, np.ndarray):
            out[key] = [round(float(v), 6) for v in value]
        else:
            out[key] = value
    return out
