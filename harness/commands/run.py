"""``harness trial`` and ``harness grasp``: run Algorithm 1 (or its grasp phase) on a hand.

A trial that ran is stored and printed whatever its status; one that did not end ``ok`` exits
``exit_codes.TRIAL_NOT_OK`` (3), and Ctrl-C exits 130 wherever it lands (a trial under way is
stored as ``aborted``). The trial command's options are a list of decorators, so a new option is
one more line.
"""

from __future__ import annotations

import click

from harness import exit_codes, interrupt
from harness.cli_util import config_option, db_option, emit, json_option, table
from harness.commands.options import (
    backend_option,
    gui_option,
    model_for,
    object_options,
    seed_option,
    spec_from,
    spec_options,
)
from harness.commands.views import most_probable_model, trial_rows
from harness.errors import HarnessError
from harness.real.commands import connection_options, fault_option
from harness.text import plural


@click.command()
@object_options
@backend_option
@seed_option
@spec_options
@db_option
@connection_options
@fault_option
@gui_option
@click.option("--stay-open", is_flag=True, help="With --gui: keep the window open at the end until it is closed.")
@click.option("--video", "video_path", type=click.Path(dir_okay=False), default=None, metavar="FILE",
              help="Record the trial to FILE.mp4 or FILE.gif (headless; the trial is the same without it).")
@click.option("--grasps", type=click.IntRange(1, 20), default=1, show_default=True,
              help="Up to N grasps of the object, each presented anew, evidence fused; stops once confident.")
@click.option("--matcher", type=click.Choice(["probabilistic", "paper"]), default=None,
              help="Recognition: the posterior with an unknown hypothesis (default) or the paper's R^2 test.")
@json_option
def trial(object_name, object_file, backend, seed, config_path, settings, cycles, delta_theta, delta_alpha, rho,
          force, mu, estimator, db_path, connection, faults, gui, stay_open, video_path, grasps, matcher, as_json) -> None:
    """Run a trial: grasp the object, roll it ccw then cw until a limit, repeat, store it.

    Algorithm 1 of the paper with Table III's parameters; the record (every step's angles,
    frames, contacts and estimates, and in sim the true pose) goes to the database. Exits 0 when
    the trial ended ok, 3 when it ended error, dropped or aborted (its record is printed and
    stored all the same), 130 on Ctrl-C.

    \b
    Example:
        harness trial --object cylinder
        harness trial --object ellipse --seed 4 --cycles 1 --json
        harness trial --object cylinder --backend real --emulate --fault drop-frame@40
        harness trial --object cylinder --grasps 3 --video cylinder.gif
    """
    from harness.episode import run_grasps
    from harness.progress import trial_progress
    from harness.runner import TrialInterrupted
    from harness.storage.db import open_db, require_writable, resolve_path
    from harness.watch import recording

    options = _hand_options(backend, connection, faults, gui, stay_open)  # flags first: nothing opened yet
    spec = spec_from(config_path, settings, cycles=cycles, delta_theta=delta_theta, delta_alpha=delta_alpha,
                     rho=rho, force=force, mu=mu, estimator=estimator, matcher=matcher)  # before the db is opened
    require_writable(db_path)  # before anything opens (or makes) it: a trial is stored at its end
    model = model_for(db_path, object_name, object_file)
    db = open_db(db_path)
    if grasps > 1 and not db["models"].count:
        raise click.UsageError("--grasps fuses the grasps' evidence about enrolled models, and none are enrolled")
    status = exit_codes.OK
    interrupt.check()
    try:
        with trial_progress(spec.manipulation.cycles, enabled=not as_json) as on_step, \
                recording(video_path, model, on_step) as on_step:  # --video: a separate visual-only scene
            outcome = run_grasps(db, backend, model, spec, seed, grasps, on_step=_checked(on_step),
                                 before_grasp=_present_again, **options)
    except TrialInterrupted as stop:
        click.echo(f"harness: trial {stop.outcome.trial_id} interrupted; stored as aborted in {resolve_path(db_path)}",
                   err=True)
        outcome, status = stop.outcome, exit_codes.INTERRUPTED
    if status == exit_codes.OK and outcome.record.status != "ok":
        status = exit_codes.TRIAL_NOT_OK
    result = {**outcome.report, "picture": _picture(db, outcome.trial_id)}
    emit(result, as_json, lambda r: table(f"Trial {r['trial_id']}", trial_rows(r, resolve_path(db_path))))
    hint = None if as_json else look_again_hint(result, grasps)
    if hint:
        click.echo(hint)
    interrupt.check()
    if status != exit_codes.OK:
        raise click.exceptions.Exit(status)


def look_again_hint(result: dict, grasps: int) -> str | None:
    """For an ok trial left unknown while a model leads, and only one grasp asked for: how to
    look again. One grasp shows a stretch of boundary that names few shapes beyond Table II's
    (on the zoo 9 of 86 at one grasp, 61 of 88 at three; README, "Recognition on the shape zoo")."""
    best = most_probable_model(result)
    if best is None or result.get("status") != "ok" or grasps > 1 or best[1] <= (result.get("confidence") or 0.0):
        return None
    return (f"{best[0]} leads, but one grasp is not enough to be sure: run the same trial with --grasps 3 "
            "to present the object again and fuse the evidence")


def _present_again(k: int) -> None:
    click.echo(f"grasp {k + 1}: turn the object and present it again", err=True)


def _hand_options(backend: str, connection: dict, faults: tuple[str, ...], gui: bool, stay_open: bool = False) -> dict:
    """What ``open_hand`` gets: the connection flags (real), the faults (emulated only), the GUI (sim)."""
    options = dict(connection)
    if faults:
        if backend != "real" or not connection.get("emulate"):
            raise click.UsageError("--fault goes with --backend real --emulate (or `harness emulate --fault`)")
        from harness.real.faults import FaultPlan

        FaultPlan(faults)  # refused before anything starts
        options["emulate_faults"] = tuple(faults)
    options["gui"] = gui
    if stay_open:
        if backend != "sim" or not gui:
            raise click.UsageError("--stay-open goes with --gui on the sim backend")
        options["stay_open"] = True
    return options


def _checked(on_step):
    """The progress callback, plus a check for a Ctrl-C some library swallowed."""
    def step(record):
        interrupt.check()
        if on_step is not None:
            on_step(record)
    return step


def _picture(db, trial_id: int) -> str | None:
    """Draw the trial's picture; a folder that cannot be written is said, not fatal (the trial
    is stored already)."""
    from harness.report.picture import trial_picture

    try:
        path = trial_picture(db, trial_id)
    except HarnessError as exc:
        click.echo(f"harness: warning: {exc}", err=True)
        return None
    return None if path is None else str(path)


@click.command()
@object_options
@backend_option
@seed_option
@config_option
@connection_options
@db_option
@gui_option
@json_option
def grasp(object_name: str | None, object_file: str | None, backend: str, seed: int, config_path: str | None,
          connection: dict, db_path: str | None, gui: bool, as_json: bool) -> None:
    """Run the grasp phase of Algorithm 1 (lines 1-5) and report the contacts.

    Fingers 0 and 2 turn to face each other, the object is presented between them, and both
    close by delta-theta per step until the mean pad force F_i reaches F^d.

    \b
    Example:
        harness grasp --object ellipse --seed 3 --json
    """
    from harness.grasp import grasp_report, run_grasp
    from harness.session import open_hand, resolve_spec

    spec = resolve_spec(config_path)
    model = model_for(db_path, object_name, object_file)
    with open_hand(backend, spec, seed, **_hand_options(backend, connection, (), gui)) as hand:
        result = run_grasp(hand, model, spec)
    report = {"object": model.name, "backend": backend, "seed": seed, **grasp_report(result)}

    def human(r):
        rows = [("object", r["object"]), ("F_i", f"{r['force_n']:.2f} N after {plural(r['steps'], 'step')}")]
        rows += [(p["name"], f"{plural(p['contact_cells'], 'cell')}, {p['force_n']:.2f} N")
                 for p in r["pads"] if p["contact_cells"]]
        for key in ("p1", "p2"):
            c = r["contacts"][key]
            rows.append((key.upper(), "no contact" if c is None else f"{c['point_mm']} mm on {c['pad']}"))
        table("Grasp", rows)

    emit(report, as_json, human)

