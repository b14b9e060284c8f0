"""What every command shares: the output (a rich table on a terminal, one JSON object with
``--json``) and the options several commands take."""

from __future__ import annotations

import json
from typing import Any

import click


def emit(data: Any, as_json: bool, human) -> None:
    """One JSON object on stdout with --json, else the human rendering."""
    if as_json:
        click.echo(json.dumps(data, indent=None, sort_keys=False))
    else:
        human(data)


def table(title: str | None, rows: list[tuple[str, str]]) -> None:
    """Two columns, keys in bold, as rich draws them on stdout."""
    from rich.console import Console
    from rich.table import Table

    grid = Table(title=title, show_header=False, title_justify="left")
    grid.add_column(style="bold")
    grid.add_column()
    for key, value in rows:
        grid.add_row(key, value)
    Console().print(grid)


def config_option(f):
    return click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
                        help="TOML file of spec settings ([grasp], [sensor], [sim], [placement]).")(f)


def json_option(f):
    return click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")(f)


def db_option(f):
    return click.option("--db", "db_path", type=click.Path(dir_okay=False), default=None,
                        help="SQLite database (default: $HARNESS_DB, else objects_db/harness.sqlite).")(f)
