"""``run_nightly``: run a plan of trials, store each as it finishes, write the report into a new
timestamped folder and compare its summary with a baseline.

The baseline is a ``summary.json``: the one given, else the newest earlier run's in the same
output folder (the first run has none and passes). What counts as worse is
``harness.report.RegressionThresholds``; the folder also gets ``nightly.json`` (the plan, the
executor, the baseline, every regression found, and which (object, noise level) cells were
compared over which seeds and which could not be), so a red night can be read without logs.
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import sqlite_utils

from harness.errors import ConfigError, HarnessError
from harness.nightly.executors import Work, execute
from harness.nightly.jobs import TrialJob, run_job
from harness.report.cells import Comparison, compare_cells
from harness.report.summary import RegressionThresholds, summarise
from harness.runner import store_outcome
from harness.text import plural
from harness.trial import TrialRecord

RUN_NAME = re.compile(r"^\d{8}T\d{6}Z(-\d+)?$")


@dataclass(frozen=True)
class NightlyResult:
    run_id: str
    folder: Path
    summary: dict
    baseline: Path | None
    regressions: tuple[str, ...]
    trial_ids: tuple[int, ...]
    wall_s: float
    #: Cells (object, noise level) only one of the run and its baseline has, said in words.
    not_compared: tuple[str, ...] = ()
    #: The cells compared, as ``object/noise``.
    compared: tuple[str, ...] = ()


def run_nightly(db: sqlite_utils.Database, jobs: list[TrialJob], out_dir: Path, executor: str = "local",
                workers: int = 1, address: str | None = None, baseline: Path | None = None,
                thresholds: RegressionThresholds | None = None,
                on_done: Callable[[TrialJob, TrialRecord], None] | None = None, work: Work = run_job) -> NightlyResult:
    from harness.report import write_report
    from harness.report.collect import collect

    if not jobs:
        raise ConfigError("the nightly has no trials to run (no objects, seeds or noise levels)")
    limits = thresholds or RegressionThresholds()
    reference = read_summary(baseline) if baseline else None
    folder = new_run_folder(Path(out_dir))
    if baseline is None:
        baseline = previous_summary(folder)
        reference = read_summary(baseline) if baseline else None
    start = time.perf_counter()
    ids = []
    try:
        for job, record in execute(jobs, executor, workers, address, work):
            ids.append(store_outcome(db, record, job.model, job.spec, run=folder.name).trial_id)
            if on_done is not None:
                on_done(job, record)
    except BaseException:
        folder.rmdir()  # nothing written there yet; the trials stored so far keep their run id
        raise
    wall = time.perf_counter() - start
    data = collect(db, f"Nightly regression {folder.name}", run=folder.name)
    summary = summarise(data)
    verdict = compare_cells(summary, reference, limits) if reference is not None else Comparison()
    regressions = tuple(verdict.regressions)
    notes = _notes(jobs, executor, workers, wall, baseline, regressions) + tuple(
        f"Not compared: {text}" for text in verdict.not_compared)
    write_report(replace(data, notes=notes), folder)
    _write_json(folder / "nightly.json", {
        "run": folder.name, "executor": executor, "workers": workers, "address": address, "wall_s": round(wall, 3),
        "trials": len(jobs), "objects": sorted({j.model.name for j in jobs}),
        "seeds": sorted({j.seed for j in jobs}), "noise": sorted({j.noise for j in jobs}),
        "trial_ids": ids, "baseline": None if baseline is None else str(baseline),
        "thresholds": limits.to_dict(), "regressions": list(regressions),
        "compared": verdict.compared, "not_compared": verdict.not_compared})
    return NightlyResult(folder.name, folder, summary, baseline, regressions, tuple(ids), wall,
                         tuple(verdict.not_compared), tuple(map(_cell_name, verdict.compared)))


def _cell_name(cell: dict) -> str:
    return f"{cell['object']}/{cell['noise']}"


def new_run_folder(out_dir: Path) -> Path:
    """A new folder named by the UTC time (a suffix if two runs start in the same second)."""
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        for n in range(1, 1000):
            folder = out_dir / (stamp if n == 1 else f"{stamp}-{n}")
            try:
                folder.mkdir()
                return folder
            except FileExistsError:
                continue
    except OSError as exc:
        raise HarnessError(f"cannot create the report folder in {out_dir}: {exc.strerror or exc}") from None
    raise HarnessError(f"too many runs named {stamp} in {out_dir}")


def previous_summary(folder: Path) -> Path | None:
    """The newest earlier run's summary.json beside ``folder`` (None for the first run)."""
    earlier = sorted(p for p in folder.parent.iterdir()
                     if p.is_dir() and RUN_NAME.match(p.name) and _run_key(p.name) < _run_key(folder.name)
                     and (p / "summary.json").is_file())
    return earlier[-1] / "summary.json" if earlier else None


def _run_key(name: str) -> tuple[str, int]:
    stamp, _, n = name.partition("-")
    return stamp, int(n or 1)


def read_summary(path: Path) -> dict:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"baseline not found: {path}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"baseline {path} is not a readable summary.json ({exc})") from None
    if not isinstance(data, dict) or not isinstance(data.get("objects"), dict):
        raise ConfigError(f"baseline {path} has no 'objects' table; is it a report's summary.json?")
    return data


def _notes(jobs, executor, workers, wall, baseline, regressions) -> tuple[str, ...]:
    notes = [f"{plural(len(jobs), 'trial')} on the {executor} executor with {plural(workers, 'worker')} in {wall:.1f} s."]
    if baseline is None:
        notes.append("No baseline: this is the first run in its folder, nothing to compare.")
    elif regressions:
        notes += [f"Compared with {baseline}: {plural(len(regressions), 'regression')}."]
        notes += [f"REGRESSION {text}" for text in regressions]
    else:
        notes.append(f"Compared with {baseline}: no regression.")
    return tuple(notes)


def _write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
