"""The picture stored with every trial, so a researcher sees at once what the hand found.

A recognised trial gets its Fig. 9 (model, reconstructed f1/f2 points, extremes, the matched
model where the matcher placed it); a trial without a reconstruction (dropped, aborted, too
short) gets its orientation track instead, which shows where it went wrong. Pictures go to
``<reports>/trials/<database>-<hash>/trial-<id>.png`` (one folder per database file);
``<reports>`` is ``$HARNESS_REPORTS`` or the checkout's ``reports/`` folder.
"""

from __future__ import annotations

import os
from pathlib import Path

import sqlite_utils

from harness.errors import HarnessError

DEFAULT_REPORTS = Path(__file__).resolve().parents[2] / "reports"


def reports_dir() -> Path:
    """Where reports and trial pictures go unless a command is told otherwise."""
    env = os.environ.get("HARNESS_REPORTS")
    return Path(env) if env else DEFAULT_REPORTS


def database_folder(db: sqlite_utils.Database) -> str:
    """A folder name of its own for each database file (its stem and a short hash of its full
    path), so two databases sharing a reports folder do not overwrite each other's trial-7.png."""
    import hashlib

    rows = [r for r in db.conn.execute("PRAGMA database_list") if r[1] == "main"]
    path = rows[0][2] if rows and rows[0][2] else ":memory:"
    stem = Path(path).stem if path != ":memory:" else "memory"
    return f"{stem}-{hashlib.sha256(str(Path(path).resolve()).encode()).hexdigest()[:8]}"


def trial_picture(db: sqlite_utils.Database, trial_id: int, folder: Path | None = None) -> Path | None:
    """Draw the trial's picture; None when it has nothing to draw (no steps).

    A folder that cannot be written is a ``HarnessError`` naming it: the trial itself is
    already stored, so the caller can report that and carry on."""
    from harness.report import plots
    from harness.report.collect import alpha_track, shape_figure

    target = (folder or reports_dir() / "trials" / database_folder(db)) / f"trial-{trial_id}.png"
    shape = shape_figure(db, trial_id)
    track = None if shape is not None else alpha_track(db, trial_id)
    if shape is None and not track.step.size:
        return None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        if shape is not None:
            return plots.plot(plots.shape_figure, shape, target)
        return plots.plot(plots.alpha_figure, track, target)
    except OSError as exc:
        raise HarnessError(f"cannot write the trial picture {target}: {exc.strerror or exc}") from None
