"""What every command shares: the output (a rich table on a terminal, JSON with ``--json``) and
the options several commands take."""

from __future__ import annotations

import json
import sys
from typing import Any

import click

#: Width of tables written to a pipe or a file: wide enough that no column is cut (a terminal
#: gets its own width).
PIPE_WIDTH = 400

#: The sections of a ``--config`` file, one per spec of ``harness.spec.TrialSpec``.
CONFIG_SECTIONS = ("grasp", "manipulation", "sensor", "sim", "placement", "match")


def emit(data: Any, as_json: bool, human) -> None:
    """JSON on stdout with --json (an object, or an array for the listing commands), else the
    human rendering."""
    if as_json:
        click.echo(json.dumps(data, indent=None, sort_keys=False))
    else:
        human(data)


def console():
    """A rich console on stdout; not cut to 80 columns when stdout is not a terminal."""
    from rich.console import Console

    return Console() if sys.stdout.isatty() else Console(width=PIPE_WIDTH, soft_wrap=True)


def table(title: str | None, rows: list[tuple[str, str]]) -> None:
    """Two columns, keys in bold, as rich draws them on stdout."""
    from rich.table import Table

    grid = Table(title=title, show_header=False, title_justify="left")
    grid.add_column(style="bold")
    grid.add_column()
    for key, value in rows:
        grid.add_row(key, value)
    console().print(grid)


def columns(title: str | None, header: tuple[str, ...], rows: list[tuple[str, ...]]) -> None:
    """A table with a header row, as rich draws it on stdout."""
    from rich.table import Table

    grid = Table(title=title, title_justify="left")
    for name in header:
        grid.add_column(name)
    for row in rows:
        grid.add_row(*row)
    console().print(grid)


def config_option(f):
    sections = ", ".join(f"[{s}]" for s in CONFIG_SECTIONS)
    return click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
                        help=f"TOML file of spec settings, in the sections {sections}.")(f)


def json_option(f):
    return click.option("--json", "as_json", is_flag=True, help="Print JSON on stdout.")(f)


def db_option(f):
    return click.option("--db", "db_path", type=click.Path(dir_okay=False), default=None,
                        help="SQLite database (default: $HARNESS_DB, else objects_db/harness.sqlite).")(f)
