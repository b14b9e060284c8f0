"""``harness bench``: the harness's timings (figures go here and in the README, never in tests)."""

from __future__ import annotations

import click

from harness import bench as benchmarks
from harness.cli_util import emit, json_option, table

NAMES = tuple(benchmarks.BENCHES)


class _BenchCommand(click.Command):
    """``bench``, whose help lists every benchmark and what it times, from their docstrings."""

    def format_epilog(self, ctx, formatter):
        formatter.write_paragraph()
        formatter.write_text("Benchmarks (--only NAME):")
        with formatter.indentation():
            formatter.write_dl([(name, benchmarks.what_it_times(name)) for name in benchmarks.BENCHES])


@click.command(cls=_BenchCommand)
@click.option("--only", multiple=True, type=click.Choice(NAMES), metavar="NAME",
              help=f"Run only these benchmarks (repeatable): {', '.join(NAMES)}.")
@json_option
def bench(only: tuple[str, ...], as_json: bool) -> None:
    """Time the harness: tactile reads and physics steps per second, a whole trial, matching
    against 10 to 1,000 models, and the nightly with 1 and 2 workers.

    \b
    Example:
        harness bench --json
        harness bench --only match --only nightly
    """
    results = benchmarks.run(only)
    emit(results, as_json, lambda r: table("harness bench (one core)", benchmarks.describe(r)))
