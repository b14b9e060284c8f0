"""``harness report``: a report folder from the trials stored in the database."""

from __future__ import annotations

from pathlib import Path

import click

from harness.cli_util import db_option, emit, json_option, table
from harness.text import plural


@click.command()
@db_option
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None, metavar="DIR",
              help="Folder to write (default: reports/report in the checkout, or $HARNESS_REPORTS/report).")
@click.option("--since", default=None, metavar="DATE", help="Only trials started on or after this date (YYYY-MM-DD).")
@click.option("--object", "objects", multiple=True, metavar="NAME", help="Only trials of this object (repeatable).")
@click.option("--run", default=None, metavar="ID", help="Only the trials of one nightly run (its folder name).")
@click.option("--title", default="Recognition accuracy", show_default=True, help="The report's title.")
@json_option
def report(db_path, out_dir, since, objects, run, title, as_json) -> None:
    """Write a recognition-accuracy report of stored trials: report.md, index.html, summary.json
    and the figures (accuracy, confusion matrix, reconstruction error, Fig. 9 pictures and
    orientation tracks), each a 300 dpi PNG with SVG and PDF copies beside it.

    \b
    Example:
        harness report --out reports/today
        harness report --object cylinder --object ellipse --since 2026-12-01
    """
    from harness.errors import HarnessError
    from harness.progress import activity
    from harness.report import write_report
    from harness.report.collect import collect
    from harness.report.picture import reports_dir
    from harness.report.summary import summarise
    from harness.storage.db import open_db

    since = _date(since)
    db = open_db(db_path)
    folder = Path(out_dir) if out_dir else reports_dir() / "report"
    with activity("reading the stored trials", enabled=not as_json) as say:
        data = collect(db, title, since, list(objects), run, notes=(_command_note(since, objects, run),))
        if not data.trials:
            raise HarnessError("no stored trials match; run `harness trial` or widen --since/--object/--run")
        say(f"drawing the figures of {plural(len({t.id for t in data.trials}), 'trial')} into {folder}")
        try:
            paths = write_report(data, folder)
        except OSError as exc:
            raise HarnessError(f"cannot write the report in {folder}: {exc.strerror or exc}") from None
    totals = summarise(data)["totals"]
    result = {"folder": str(folder), "index_html": str(paths["index_html"]), "report_md": str(paths["report_md"]),
              "summary": str(paths["summary"]), "figures": len([k for k in paths if k not in
                                                                ("summary", "report_md", "index_html")]),
              "trials": totals["n"], "ok": totals["ok"], "accuracy": totals["accuracy"],
              "reconstruction_rms_mm": totals["reconstruction_rms_mm"]}
    emit(result, as_json, _human)


def _human(r: dict) -> None:
    accuracy = "n/a" if r["accuracy"] is None else f"{r['accuracy']:.1%}"
    error = "n/a" if r["reconstruction_rms_mm"] is None else f"{r['reconstruction_rms_mm']:.2f} mm (median RMS)"
    table("Report", [("trials", f"{r['trials']} ({r['ok']} ok)"), ("accuracy", accuracy),
                     ("reconstruction error", error), ("figures", str(r["figures"])),
                     ("open", r["index_html"]), ("markdown", r["report_md"]), ("numbers", r["summary"])])


def _date(text: str | None) -> str | None:
    """``--since`` as the ISO prefix trials' start times compare against."""
    if text is None:
        return None
    from datetime import date

    try:
        return date.fromisoformat(text).isoformat()
    except ValueError:
        raise click.BadParameter(f"{text!r} is not a date like 2026-12-14", param_hint="--since") from None


def _command_note(since, objects, run) -> str:
    parts = ["harness report"] + ([f"--since {since}"] if since else []) + [f"--object {o}" for o in objects]
    return "Made by: " + " ".join(parts + ([f"--run {run}"] if run else [])) + "."
