"""``harness nightly``: the regression suite, its report and its verdict (exit 1 on regression,
or when an object had no trial that ended ok)."""

from __future__ import annotations

import os
from pathlib import Path

import click

from harness.cli_util import config_option, db_option, emit, json_option, table
from harness.text import plural


@click.command()
@click.option("--objects", "objects", multiple=True, default=("all",), show_default=True, metavar="all|NAME",
              help="Objects to run: 'all' enrolled models, or names (repeatable, or comma-separated).")
@click.option("--seeds", type=click.IntRange(1, 100_000), default=5, show_default=True, metavar="N",
              help="Seeds 1..N of every object (at most 100,000).")
@click.option("--noise", default="default", show_default=True, metavar="LEVELS",
              help="Comma-separated sensor-noise levels: none, default, high.")
@click.option("--workers", type=click.IntRange(1, 1024), default=None, metavar="N",
              help="Trials run at once [default: the number of CPUs].")
@click.option("--executor", type=click.Choice(["local", "ray"]), default="local", show_default=True,
              help="local: a process pool here; ray: Ray tasks (pip install -e \".[ray]\").")
@click.option("--address", default=None, metavar="ADDR",
              help="Ray cluster to use: 'auto' or ray://HOST:10001 [default: start a local Ray].")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None, metavar="DIR",
              help="Where run folders go [default: reports/nightly].")
@click.option("--baseline", type=click.Path(dir_okay=False), default=None, metavar="FILE",
              help="summary.json to compare with [default: the previous run's in --out].")
@config_option
@db_option
@json_option
def nightly(objects, seeds, noise, workers, executor, address, out_dir, baseline, config_path, db_path,
            as_json) -> None:
    """Run every object x seed x noise level, store every trial, write the report into a new
    timestamped folder of --out and compare its summary.json with the baseline.

    Compares per object and noise level, over the seeds both runs share; exits 1 naming each
    regression: a cell's accuracy or ok fraction fell, or its median reconstruction error grew
    by more than 0.25 mm or 20 % (harness.report.RegressionThresholds), or an object of the
    baseline is missing. A cell only one run has (another noise plan) is named, not a failure.
    Also exits 1 when no trial of an object ended ok: its accuracy is then not measured.

    \b
    Example:
        harness nightly --seeds 2 --workers 2
        harness nightly --objects cylinder,ellipse --noise none,default,high
        harness nightly --executor ray --address auto --seeds 20
    """
    from harness.nightly.jobs import plan
    from harness.nightly.run import run_nightly
    from harness.progress import nightly_progress
    from harness.report.picture import reports_dir
    from harness.session import resolve_spec
    from harness.storage.catalog import get_model, model_names
    from harness.storage.db import open_db, require_writable

    db = open_db(require_writable(db_path))
    names = _names(objects, model_names(db))
    jobs = plan([get_model(db, n) for n in names], seeds, _levels(noise), resolve_spec(config_path))
    folder = Path(out_dir) if out_dir else reports_dir() / "nightly"
    with nightly_progress(len(jobs), enabled=not as_json) as on_done:
        result = run_nightly(db, jobs, folder, executor, workers or os.cpu_count() or 1, address,
                             Path(baseline) if baseline else None, on_done=on_done)
    out = {"run": result.run_id, "folder": str(result.folder), "index_html": str(result.folder / "index.html"),
           "trials": len(result.trial_ids), "wall_s": round(result.wall_s, 2),
           "objects": {n: {k: b[k] for k in ("n", "ok", "accuracy", "reconstruction_rms_mm")}
                       for n, b in result.summary["objects"].items()},
           "baseline": None if result.baseline is None else str(result.baseline),
           "regressions": list(result.regressions), "compared": list(result.compared),
           "not_compared": list(result.not_compared)}
    emit(out, as_json, _human)
    for text in result.not_compared:
        click.echo(f"harness: not compared: {text}", err=True)
    for text in result.regressions:
        click.echo(f"harness: regression: {text}", err=True)
    unmeasured = [n for n, b in result.summary["objects"].items() if not b["ok"]]
    for name in unmeasured:  # every trial of it failed: its accuracy says nothing, and that is no pass
        click.echo(f"harness: no trial of {name} ended ok; its accuracy is not measured", err=True)
    if result.regressions or unmeasured:
        raise click.exceptions.Exit(1)


def _names(objects: tuple[str, ...], enrolled: list[str]) -> list[str]:
    wanted = [n.strip() for item in objects for n in item.split(",") if n.strip()]
    if not wanted:  # "--objects ," names nothing: not the same as every object
        raise click.BadParameter("no object given; use all or NAME[,NAME...]", param_hint="--objects")
    if wanted == ["all"]:
        return enrolled
    if "all" in wanted:
        raise click.BadParameter("'all' cannot be mixed with names", param_hint="--objects")
    return list(dict.fromkeys(wanted))  # get_model names an unknown one


def _levels(text: str) -> list[str]:
    from harness.spec import NOISE_LEVELS

    levels = list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    known = ", ".join(NOISE_LEVELS)
    if not levels:
        raise click.BadParameter(f"no level given; use {known}", param_hint="--noise")
    unknown = [n for n in levels if n not in NOISE_LEVELS]
    if unknown:
        raise click.BadParameter(f"unknown level {unknown[0]!r}; use {known}", param_hint="--noise")
    return levels


def _human(r: dict) -> None:
    rows = [("run", r["run"]), ("trials", f"{r['trials']} in {r['wall_s']:.1f} s")]
    for name, block in r["objects"].items():
        accuracy = "n/a" if block["accuracy"] is None else f"{block['accuracy']:.0%}"
        error = "" if block["reconstruction_rms_mm"] is None else f", {block['reconstruction_rms_mm']:.2f} mm"
        rows.append((name, f"{accuracy} recognised of {block['ok']} ok / {block['n']}{error}"))
    rows.append(("baseline", r["baseline"] or "none (first run)"))
    rows.append(("compared", ", ".join(r["compared"]) or "nothing"))
    rows.append(("verdict", plural(len(r["regressions"]), "regression") if r["regressions"] else "no regression"))
    rows.append(("report", r["index_html"]))
    table("Nightly", rows)
