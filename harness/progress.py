"""A progress bar on stderr while the fingers roll the object (rich), off for --json or no TTY."""

from __future__ import annotations

import sys
from contextlib import contextmanager

import numpy as np


@contextmanager
def trial_progress(cycles: int, enabled: bool = True):
    """Yields an ``on_step`` callback: the bar counts reversals out of 2 x cycles."""
    if not enabled or not sys.stderr.isatty():
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[state]}"), TimeElapsedColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task("rolling", total=2 * cycles, state="grasp")
        reversals = 0

        def on_step(step):
            nonlocal reversals
            if step.event.startswith("reverse"):
                reversals += 1
            direction = "ccw" if step.direction > 0 else "cw"
            bar.update(task, completed=reversals,
                       state=f"step {step.index}  {direction}  alpha {np.degrees(step.alpha):+6.1f} deg")

        yield on_step


@contextmanager
def nightly_progress(total: int, enabled: bool = True):
    """Yields an ``on_done(job, record)`` callback: trials done out of ``total``, with the ETA.

    Redrawn only when a trial finishes (no refresh thread), so worker processes forked while it
    is shown do not inherit a thread."""
    if not enabled or not sys.stderr.isatty():
        yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (TextColumn("nightly"), BarColumn(), MofNCompleteColumn(), TextColumn("ETA"), TimeRemainingColumn(),
               TimeElapsedColumn(), TextColumn("{task.fields[last]}"))
    with Progress(*columns, console=Console(stderr=True), auto_refresh=False, transient=True) as bar:
        task = bar.add_task("trials", total=total, last="")
        bar.refresh()

        def on_done(job, record):
            bar.update(task, advance=1, last=f"{job.label}: {record.status}")
            bar.refresh()

        yield on_done


@contextmanager
def activity(text: str, enabled: bool = True):
    """A spinner with a line of what is being done on stderr (off for --json or no TTY); yields
    ``say(text)`` to change the line as the work moves on."""
    if not enabled or not sys.stderr.isatty():
        yield lambda _text: None
        return
    from rich.console import Console

    with Console(stderr=True).status(text) as status:
        yield status.update
