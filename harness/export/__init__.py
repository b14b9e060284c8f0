"""Trials out of the database into the files roboticists' tools read: MCAP, npz and CSV.

``export_trials(db, ids, fmt, out)`` is the library call behind ``harness export``. All trials
are read before anything is written (an unknown id writes nothing), and each file is written to
a temporary name beside its target and renamed into place, so a failed export leaves neither a
half-written file nor a changed database.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

import sqlite_utils

from harness.errors import HarnessError
from harness.export.trial_data import TrialExport, load_export

FORMATS = ("mcap", "npz", "csv")


def writer(fmt: str) -> Callable[[TrialExport, Path], None]:
    """The writer of a format, imported only when used (MCAP needs the ``mcap`` package)."""
    if fmt == "mcap":
        from harness.export.mcap import write_mcap
        return write_mcap
    if fmt == "npz":
        from harness.export.npz import write_npz
        return write_npz
    if fmt == "csv":
        from harness.export.csv import write_csv
        return write_csv
    raise HarnessError(f"unknown export format {fmt!r}; use one of {', '.join(FORMATS)}")


def format_of(path: Path, fmt: str | None) -> str:
    """The format asked for, else the one the file name ends with."""
    suffix = path.suffix.lstrip(".").lower()
    chosen = fmt or suffix
    if chosen not in FORMATS:
        raise HarnessError(f"cannot tell the format of {str(path)!r}; give --format {'|'.join(FORMATS)}")
    if suffix in FORMATS and suffix != chosen:  # npz bytes in a .csv would mislead every tool that opens it
        raise HarnessError(f"{str(path)!r} names a .{suffix} file but --format is {chosen}; make them agree")
    return chosen


def targets(ids: list[int], out: Path, fmt: str) -> list[Path]:
    """One file per trial: ``out`` itself for one trial (unless it is a folder), else
    ``out/trial-<id>.<fmt>`` for each."""
    if len(ids) == 1 and not out.is_dir():
        return [out]
    if out.exists() and not out.is_dir():
        raise HarnessError(f"{out} is a file; several trials need a folder for --out")
    return [out / f"trial-{trial_id}.{fmt}" for trial_id in ids]


def export_trials(db: sqlite_utils.Database, ids: list[int], fmt: str, out: Path) -> list[Path]:
    """Write each trial to its own file; returns the paths written."""
    write = writer(fmt)
    paths = targets(ids, out, fmt)
    data = [load_export(db, trial_id) for trial_id in ids]
    for item, path in zip(data, paths):
        _write_atomically(write, item, path)
    return paths


def _write_atomically(write, item: TrialExport, path: Path) -> None:
    partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(item, partial)
        os.replace(partial, path)
    except OSError as exc:
        blocker = next((p for p in path.parents if p.exists() and not p.is_dir()), None)
        reason = f"{blocker} is a file, not a folder" if blocker else exc.strerror or exc
        raise HarnessError(f"cannot write {path}: {reason}") from None
    finally:
        if partial.exists():
            partial.unlink()
