"""``harness export``: stored trials to MCAP (Foxglove), npz (NumPy) or CSV files."""

from __future__ import annotations

from pathlib import Path

import click

from harness.cli_util import db_option, emit, json_option


@click.command("export")
@click.argument("trial_ids", nargs=-1, type=int, required=True, metavar="ID...")
@click.option("--format", "fmt", type=click.Choice(["mcap", "npz", "csv"]), default=None,
              help="File format (default: from the --out file's extension).")
@click.option("--out", "out_path", type=click.Path(), required=True, metavar="PATH",
              help="The file to write for one trial; a folder (trial-<id>.<format> each) for several.")
@db_option
@json_option
def export(trial_ids, fmt, out_path, db_path, as_json) -> None:
    """Write stored trials to files other tools read, every quantity with its unit.

    mcap: joint states, each pad as an image and as values, contacts and forces, the estimated
    and (sim) true object pose, the reconstructed points, on the trial's own clock; open it in
    Foxglove. npz: per-step arrays (numpy.load). csv: the step table, units in the header.

    \b
    Example:
        harness export 12 --out trial-12.mcap
        harness export 12 13 14 --format npz --out exports/
    """
    from harness.export import export_trials, format_of
    from harness.storage.db import open_db

    if not out_path.strip():  # Path("") is the working folder: files would land there unasked
        raise click.BadParameter("is empty; give a file or a folder", param_hint="--out")
    out = Path(out_path)
    chosen = format_of(out, fmt) if len(trial_ids) == 1 and not out.is_dir() else (fmt or _folder_format())
    paths = export_trials(open_db(db_path), list(trial_ids), chosen, out)
    result = {"format": chosen, "files": [str(p) for p in paths], "trials": list(trial_ids)}
    emit(result, as_json, lambda r: click.echo("\n".join(f"wrote {f}" for f in r["files"])))


def _folder_format() -> str:
    raise click.UsageError("give --format when --out is a folder")
