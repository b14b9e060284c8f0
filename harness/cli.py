"""The ``harness`` command line: the group, its commands (one line each) and the exit statuses.

Every command's docstring is its ``--help`` and carries an example; the commands live in
``harness.commands`` (and ``report``, ``nightly``, ``real`` for theirs). Results go to stdout
(JSON with ``--json``, nothing else there); progress and messages go to stderr. A
``HarnessError`` becomes one line ``harness: error: ...``; the statuses are ``harness.exit_codes``.
"""

from __future__ import annotations

import logging
import sqlite3
import sys

import click

from harness import __version__, exit_codes, interrupt
from harness.commands.bench import bench
from harness.commands.models import enroll, forget, objects_command, recognize
from harness.commands.records import show, trials_command
from harness.commands.run import grasp, trial
from harness.commands.sensors import sensors
from harness.errors import HarnessError
from harness.export.command import export
from harness.nightly.command import nightly
from harness.real.commands import emulate, hand
from harness.report.command import report
from harness.watch.command import replay

log = logging.getLogger("harness")


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="harness")
@click.option("-v", "--verbose", count=True, help="More log output on stderr (-v: info, -vv: debug).")
def cli(verbose: int) -> None:
    """Tactile in-hand manipulation with the Schunk SDH2: grasp, roll, reconstruct, recognise.

    \b
    Example, on the simulated hand:
        harness trial --object cylinder
        harness enroll bottle --shape cylinder --param r=33
        harness report --out reports/today
        harness nightly --seeds 2 --workers 2
    """
    level = logging.WARNING - 10 * verbose
    logging.basicConfig(level=max(level, logging.DEBUG), stream=sys.stderr, format="%(levelname)s %(name)s: %(message)s")


cli.add_command(trial)
cli.add_command(grasp)
cli.add_command(trials_command)
cli.add_command(show)
cli.add_command(enroll)
cli.add_command(objects_command)
cli.add_command(forget)
cli.add_command(recognize)
cli.add_command(report)
cli.add_command(export)
cli.add_command(replay)
cli.add_command(nightly)
cli.add_command(hand)
cli.add_command(emulate)
cli.add_command(sensors)
cli.add_command(bench)


#: SQLite's messages for a database the machine would not let us write (read-only, full, locked
#: past the busy timeout, an I/O error): one line, not a traceback. Writers ask first
#: (``storage.db.require_writable``); this is for what changes under a running command.
STORAGE_FAULTS = ("readonly", "read-only", "disk", "locked", "I/O")


def main(argv: list[str] | None = None) -> int:
    """Run the command line in-process; returns the exit status instead of exiting."""
    try:
        # without standalone mode click returns a command's Exit status instead of raising it
        status = cli.main(args=argv, prog_name="harness", standalone_mode=False)
    except HarnessError as exc:
        click.echo(f"harness: error: {exc}", err=True)
        return exit_codes.REFUSED
    except sqlite3.OperationalError as exc:
        if not any(word in str(exc) for word in STORAGE_FAULTS):
            raise  # a query of ours that is wrong: a bug, with its traceback
        click.echo(f"harness: error: the database could not be written ({exc})", err=True)
        return exit_codes.REFUSED
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.exceptions.NoArgsIsHelpError as exc:  # `harness` or `harness hand` alone: the help
        click.echo(exc.ctx.get_help())
        return exit_codes.OK
    except click.UsageError as exc:
        command = exc.ctx.command_path if exc.ctx is not None else "harness"
        click.echo(f"harness: error: {exc.format_message()} (see '{command} --help')", err=True)
        return exc.exit_code
    except click.ClickException as exc:
        click.echo(f"harness: error: {exc.format_message()}", err=True)
        return exc.exit_code
    except (click.exceptions.Abort, KeyboardInterrupt):
        click.echo("harness: interrupted", err=True)
        return exit_codes.INTERRUPTED
    except Exception:
        # A library swallowed the KeyboardInterrupt and failed after it (trimesh's optional
        # imports catch BaseException, then its annotations meet the placeholder): still Ctrl-C.
        if not interrupt.pressed():
            raise
        click.echo("harness: interrupted", err=True)
        return exit_codes.INTERRUPTED
    return status if isinstance(status, int) else 0


def run() -> None:
    """Console-script entry point (``harness.cli_entry.run`` also takes Ctrl-C during start-up)."""
    from harness.cli_entry import run as entry

    entry()
