"""``harness sensors``: the six tactile pads as the harness models them (paper Table I)."""

from __future__ import annotations

import click

from harness.cli_util import emit, json_option, table


@click.command()
@json_option
def sensors(as_json: bool) -> None:
    """The six tactile pads: grid, live cells and pitch (paper Table I; --json: an array).

    \b
    Example:
        harness sensors --json
    """
    from harness.pads import PADS

    data = [{"name": p.name, "matrix": p.matrix_index, "rows": p.rows, "cols": p.cols,
             "live_cells": p.live_cells, "pitch_mm": round(p.pitch * 1000, 3)} for p in PADS]

    def human(rows):
        table("Tactile pads (DSA 9205)", [(r["name"], f"{r['rows']} x {r['cols']}, {r['live_cells']} live cells, "
                                           f"{r['pitch_mm']} mm pitch") for r in rows])

    emit(data, as_json, human)
