"""The ``harness`` command line: parse, call one library function, print.

Every command's docstring is its ``--help`` and carries an example. Results go to stdout (one
JSON object with ``--json``, nothing else there); progress and messages go to stderr. A
``HarnessError`` becomes one line ``harness: error: ...`` and exit status 1; usage errors exit 2.
"""

from __future__ import annotations

import json
import logging
import sys
from typing import Any

import click

from harness import __version__
from harness.errors import HarnessError

log = logging.getLogger("harness")


def _emit(data: Any, as_json: bool, human) -> None:
    if as_json:
        click.echo(json.dumps(data, indent=None, sort_keys=False))
    else:
        human(data)


def _table(title: str, rows: list[tuple[str, str]]) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, show_header=False, title_justify="left")
    table.add_column(style="bold")
    table.add_column()
    for key, value in rows:
        table.add_row(key, value)
    Console().print(table)


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="harness")
@click.option("-v", "--verbose", count=True, help="More log output on stderr (-vv for debug).")
def cli(verbose: int) -> None:
    """Tactile in-hand manipulation with the Schunk SDH2: grasp, roll, reconstruct, recognise.

    \b
    Example, on the simulated hand:
        harness trial --object cylinder
        harness sensors --json
    """
    level = logging.WARNING - 10 * verbose
    logging.basicConfig(level=max(level, logging.DEBUG), stream=sys.stderr, format="%(levelname)s %(name)s: %(message)s")


def backend_option(f):
    return click.option("--backend", default="sim", show_default=True, metavar="NAME",
                        help="Hand backend, from the harness.backends registry.")(f)


def seed_option(f):
    return click.option("--seed", type=int, default=1, show_default=True, help="Seed of the trial's random streams.")(f)


def config_option(f):
    return click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
                        help="TOML file of spec settings ([grasp], [sensor], [sim], [placement]).")(f)


def json_option(f):
    return click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")(f)


@cli.command()
@json_option
def sensors(as_json: bool) -> None:
    """The six tactile pads: grid, live cells and pitch (paper Table I).

    \b
    Example:
        harness sensors --json
    """
    from harness.pads import PADS

    data = [{"name": p.name, "matrix": p.matrix_index, "rows": p.rows, "cols": p.cols,
             "live_cells": p.live_cells, "pitch_mm": round(p.pitch * 1000, 3)} for p in PADS]

    def human(rows):
        _table("Tactile pads (DSA 9205)", [(r["name"], f"{r['rows']} x {r['cols']}, {r['live_cells']} live cells, "
                                           f"{r['pitch_mm']} mm pitch") for r in rows])

    _emit(data, as_json, human)


def object_options(f):
    f = click.option("--object-file", type=click.Path(dir_okay=False), default=None,
                     help="A contour CSV (x_mm,y_mm) of an object that is not enrolled.")(f)
    return click.option("--object", "object_name", default=None, metavar="NAME", help="Object model by name.")(f)


def _model(object_name: str | None, object_file: str | None):
    from harness.recognition.contour_file import model_from_file
    from harness.recognition.models import find_builtin

    if (object_name is None) == (object_file is None):
        raise click.UsageError("give exactly one of --object NAME or --object-file FILE")
    return find_builtin(object_name) if object_file is None else model_from_file(object_file)


@cli.command()
@object_options
@backend_option
@seed_option
@config_option
@click.option("--gui", is_flag=True, help="Open the PyBullet window (needs a display).")
@json_option
def grasp(object_name: str | None, object_file: str | None, backend: str, seed: int, config_path: str | None,
          gui: bool, as_json: bool) -> None:
    """Run the grasp phase of Algorithm 1 (lines 1-5) and report the contacts.

    Fingers 0 and 2 turn to face each other, the object is presented between them, and both
    close by delta-theta per step until the mean pad force F_i reaches F^d.

    \b
    Example:
        harness grasp --object ellipse --seed 3 --json
    """
    from harness.grasp import grasp_report, run_grasp
    from harness.session import open_hand, resolve_spec

    model = _model(object_name, object_file)
    spec = resolve_spec(config_path)
    with open_hand(backend, spec, seed, gui=gui) as hand:
        result = run_grasp(hand, model, spec)
    report = {"object": model.name, "backend": backend, "seed": seed, **grasp_report(result)}

    def human(r):
        rows = [("object", r["object"]), ("F_i", f"{r['force_n']:.2f} N after {r['steps']} steps")]
        rows += [(p["name"], f"{p['contact_cells']} cells, {p['force_n']:.2f} N") for p in r["pads"] if p["contact_cells"]]
        for key in ("p1", "p2"):
            c = r["contacts"][key]
            rows.append((key.upper(), "no contact" if c is None else f"{c['point_mm']} mm on {c['pad']}"))
        _table("Grasp", rows)

    _emit(report, as_json, human)


@cli.command()
@object_options
@backend_option
@seed_option
@config_option
@click.option("--gui", is_flag=True, help="Open the PyBullet window (needs a display).")
@json_option
def trial(object_name: str | None, object_file: str | None, backend: str, seed: int, config_path: str | None,
          gui: bool, as_json: bool) -> None:
    """Run a trial on an object: grasp it, roll it ccw and cw, recognise it.

    This version runs the grasp phase only (Algorithm 1, lines 1-5); the manipulation phase
    is being built and the output says so.

    \b
    Example:
        harness trial --object cylinder
    """
    from harness.grasp import grasp_report, run_grasp
    from harness.session import open_hand, resolve_spec

    model = _model(object_name, object_file)
    spec = resolve_spec(config_path)
    with open_hand(backend, spec, seed, gui=gui) as hand:
        result = run_grasp(hand, model, spec)
    report = {"object": model.name, "backend": backend, "seed": seed, "phase": "grasp only",
              **grasp_report(result)}

    def human(r):
        click.echo("note: this build runs the grasp phase only; manipulation is not built yet", err=True)
        _table("Trial (grasp phase)", [("object", r["object"]), ("F_i", f"{r['force_n']:.2f} N"),
                                       ("steps", str(r["steps"]))])

    _emit(report, as_json, human)


@cli.command()
@click.option("--only", multiple=True, metavar="NAME", help="Run only these benchmarks (repeatable).")
@json_option
def bench(only: tuple[str, ...], as_json: bool) -> None:
    """Time the simulator: full six-pad tactile frames and physics steps per second.

    \b
    Example:
        harness bench --json
    """
    from harness import bench as benchmarks

    unknown = [name for name in only if name not in benchmarks.BENCHES]
    if unknown:
        raise HarnessError(f"unknown benchmark {unknown[0]!r}; known: {', '.join(benchmarks.BENCHES)}")
    results = benchmarks.run(only)
    _emit(results, as_json, lambda r: _table("harness bench (one core)", benchmarks.describe(r)))


def main(argv: list[str] | None = None) -> int:
    """Run the command line in-process; returns the exit status instead of exiting."""
    try:
        cli.main(args=argv, prog_name="harness", standalone_mode=False)
    except HarnessError as exc:
        click.echo(f"harness: error: {exc}", err=True)
        return 1
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.ClickException as exc:
        exc.show()
        return exc.exit_code
    except click.exceptions.Abort:
        click.echo("harness: aborted", err=True)
        return 130
    except KeyboardInterrupt:
        click.echo("harness: interrupted", err=True)
        return 130
    return 0


def run() -> None:
    """Console-script entry point."""
    sys.exit(main(sys.argv[1:]))
