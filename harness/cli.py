"""The ``harness`` command line: parse, call one library function, print.

Every command's docstring is its ``--help`` and carries an example. Results go to stdout (one
JSON object with ``--json``, nothing else there); progress and messages go to stderr. A
``HarnessError`` becomes one line ``harness: error: ...`` and exit status 1; usage errors exit 2.
"""

from __future__ import annotations

import logging
import sys

import click

from harness import __version__
from harness.cli_util import config_option, db_option, emit, json_option, table
from harness.errors import HarnessError
from harness.export.command import export
from harness.nightly.command import nightly
from harness.real.commands import connection_options, emulate, hand
from harness.report.command import report
from harness.watch import recording
from harness.watch.command import replay

log = logging.getLogger("harness")


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="harness")
@click.option("-v", "--verbose", count=True, help="More log output on stderr (-vv for debug).")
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


def backend_option(f):
    return click.option("--backend", default="sim", show_default=True, metavar="NAME",
                        help="Hand backend, from the harness.backends registry.")(f)


def seed_option(f):
    return click.option("--seed", type=int, default=1, show_default=True, help="Seed of the trial's random streams.")(f)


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
        table("Tactile pads (DSA 9205)", [(r["name"], f"{r['rows']} x {r['cols']}, {r['live_cells']} live cells, "
                                           f"{r['pitch_mm']} mm pitch") for r in rows])

    emit(data, as_json, human)


def object_options(f):
    f = click.option("--object-file", type=click.Path(dir_okay=False), default=None,
                     help="A contour CSV (x_mm,y_mm) of an object that is not enrolled.")(f)
    return click.option("--object", "object_name", default=None, metavar="NAME", help="Object model by name.")(f)


def _model(db_path, object_name: str | None, object_file: str | None):
    """The object to use: an enrolled model by name, or a contour file that is not enrolled."""
    from harness.catalog import get_model
    from harness.db import open_db
    from harness.recognition.contour_file import model_from_file

    if (object_name is None) == (object_file is None):
        raise click.UsageError("give exactly one of --object NAME or --object-file FILE")
    return get_model(open_db(db_path), object_name) if object_file is None else model_from_file(object_file)


@cli.command()
@object_options
@backend_option
@seed_option
@config_option
@connection_options
@click.option("--db", "db_path", type=click.Path(dir_okay=False), default=None,
              help="SQLite database of models (default: $HARNESS_DB, else objects_db/harness.sqlite).")
@click.option("--gui", is_flag=True, help="Open the PyBullet window (needs a display).")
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

    model = _model(db_path, object_name, object_file)
    spec = resolve_spec(config_path)
    with open_hand(backend, spec, seed, gui=gui, **connection) as hand:
        result = run_grasp(hand, model, spec)
    report = {"object": model.name, "backend": backend, "seed": seed, **grasp_report(result)}

    def human(r):
        rows = [("object", r["object"]), ("F_i", f"{r['force_n']:.2f} N after {r['steps']} steps")]
        rows += [(p["name"], f"{p['contact_cells']} cells, {p['force_n']:.2f} N") for p in r["pads"] if p["contact_cells"]]
        for key in ("p1", "p2"):
            c = r["contacts"][key]
            rows.append((key.upper(), "no contact" if c is None else f"{c['point_mm']} mm on {c['pad']}"))
        table("Grasp", rows)

    emit(report, as_json, human)


#: Flags that set one trial-spec value each (``--set`` reaches every other one).
SPEC_FLAGS = {
    "cycles": "manipulation.cycles", "delta_theta": "grasp.delta_theta_deg", "delta_alpha": "manipulation.delta_alpha_deg",
    "rho": "manipulation.rho_mm", "force": "grasp.force_desired_n", "mu": "manipulation.mu",
    "estimator": "manipulation.estimator", "matcher": "match.matcher",
}


def spec_options(f):
    f = click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
                     help="Any spec value, e.g. --set manipulation.force_max_n=5 (repeatable).")(f)
    f = click.option("--estimator", type=click.Choice(["rolling", "paper"]), default=None,
                     help="Which alpha the trial reports (both are recorded).")(f)
    f = click.option("--mu", type=float, default=None, help="Friction coefficient of the friction check.")(f)
    f = click.option("--force", type=float, default=None, metavar="N", help="Desired grasp force F^d (N).")(f)
    f = click.option("--rho", type=float, default=None, metavar="MM", help="Force regulation step of d (mm).")(f)
    f = click.option("--delta-alpha", type=float, default=None, metavar="DEG", help="Desired rotation per step.")(f)
    f = click.option("--delta-theta", type=float, default=None, metavar="DEG", help="Closing step of the grasp.")(f)
    f = click.option("--cycles", type=int, default=None, help="ccw/cw cycles (default 3, as the paper).")(f)
    return config_option(f)


def _spec_from(config_path, settings, **flags):
    from harness.session import resolve_spec

    overrides = {SPEC_FLAGS[name]: value for name, value in flags.items() if value is not None}
    for item in settings:
        key, sep, raw = item.partition("=")
        if not sep:
            raise click.BadParameter(f"expected KEY=VALUE, got {item!r}", param_hint="--set")
        overrides[key.strip()] = _parse_value(raw.strip())
    return resolve_spec(config_path, overrides)


def _parse_value(raw: str):
    import tomllib

    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


@cli.command()
@object_options
@backend_option
@seed_option
@spec_options
@db_option
@connection_options
@click.option("--gui", is_flag=True, help="Open the PyBullet window (needs a display).")
# --video (harness.sim.video): one picture a step, drawn in a separate visual-only scene
@click.option("--video", "video_path", type=click.Path(dir_okay=False), default=None, metavar="FILE",
              help="Record the trial to FILE.mp4 or FILE.gif (headless; the trial is the same without it).")
@click.option("--grasps", type=click.IntRange(1, 20), default=1, show_default=True, help="Up to N grasps, fused; stops once confident.")
@click.option("--matcher", type=click.Choice(["probabilistic", "paper"]), default=None, help="Recognition matcher.")
@json_option
def trial(object_name, object_file, backend, seed, config_path, settings, cycles, delta_theta, delta_alpha, rho,
          force, mu, estimator, db_path, connection, gui, video_path, grasps, matcher, as_json) -> None:
    """Run a trial: grasp the object, roll it ccw then cw until a limit, repeat, store it.

    Algorithm 1 of the paper with Table III's parameters; the record (every step's angles,
    frames, contacts and estimates, and in sim the true pose) goes to the database.

    \b
    Example:
        harness trial --object cylinder
        harness trial --object ellipse --seed 4 --cycles 1 --json
        harness trial --object cylinder --backend real --emulate
    """
    from harness.db import open_db, resolve_path
    from harness.progress import trial_progress
    from harness.episode import run_grasps
    from harness.runner import TrialInterrupted

    model = _model(db_path, object_name, object_file)
    spec = _spec_from(config_path, settings, cycles=cycles, delta_theta=delta_theta, delta_alpha=delta_alpha,
                      rho=rho, force=force, mu=mu, estimator=estimator, matcher=matcher)
    db = open_db(db_path)
    try:
        with trial_progress(spec.manipulation.cycles, enabled=not as_json) as on_step, \
                recording(video_path, model, on_step) as on_step:  # --video
            outcome = run_grasps(db, backend, model, spec, seed, grasps, on_step=on_step, gui=gui, **connection,
                                 before_grasp=lambda k: click.echo(f"grasp {k + 1}: turn the object and present it again", err=True))
    except TrialInterrupted as stop:
        click.echo(f"harness: trial {stop.outcome.trial_id} interrupted; stored as aborted in {resolve_path(db_path)}",
                   err=True)
        raise click.exceptions.Exit(130)
    result = {**outcome.report, "picture": _picture(db, outcome.trial_id)}
    emit(result, as_json, lambda r: table(f"Trial {r['trial_id']}", _trial_rows(r, resolve_path(db_path))))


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


def _trial_rows(r: dict, where) -> list[tuple[str, str]]:
    def deg(key):
        return "n/a" if r.get(key) is None else f"{r[key]:+.1f} deg"

    rows = [("object", r["object"]), ("status", r["status"] + (f" ({r['message']})" if r.get("message") else "")),
            ("steps", f"{r['steps']} moves, {r['cycles_completed']} cycles, {r['reversals']} reversals"),
            ("rotation (estimate)", f"{deg('alpha_min_deg')} .. {deg('alpha_max_deg')}")]
    if r.get("true_alpha_min_deg") is not None:
        rows.append(("rotation (true)", f"{deg('true_alpha_min_deg')} .. {deg('true_alpha_max_deg')}"))
        rows.append(("alpha error (RMS)", f"{r['alpha_error_rms_deg']:.2f} deg (eq. 8: {r['alpha_paper_error_rms_deg']:.1f})"))
    if "recognized" in r:
        found = r["recognized"] or "unknown"
        detail = "" if r.get("score") is None or r.get("r2") is None else f" (score {r['score']:.2f}, R^2 {r['r2']:.2f})"
        if r.get("confidence") is not None:
            detail = f" (confidence {r['confidence']:.2f}, {r.get('grasps') or 1} grasp(s))"
        rows.insert(1, ("recognised", found + detail))
        if r.get("reconstruction_rms_mm") is not None:
            rows.append(("reconstruction error", f"{r['reconstruction_rms_mm']:.2f} mm RMS ({r['method']} method)"))
    rows.append(("time", f"{r['wall_s']:.1f} s here, {r['hand_s']:.1f} s on the real hand"))
    rows.append(("stored", f"trial {r['trial_id']} in {where}"))
    if r.get("picture"):
        rows.append(("picture", r["picture"]))
    return rows


@cli.command("trials")
@click.option("--object", "object_name", default=None, metavar="NAME", help="Only trials of this object.")
@click.option("--limit", type=int, default=None, help="At most this many, newest first.")
@db_option
@json_option
def trials_command(object_name, limit, db_path, as_json) -> None:
    """List stored trials, newest first.

    \b
    Example:
        harness trials --object cylinder --limit 10
    """
    from harness.db import open_db
    from harness.store import list_trials

    rows = list_trials(open_db(db_path), object_name, limit)

    def human(rows):
        from rich.console import Console
        from rich.table import Table

        table = Table(title="Trials")
        for col in ("id", "object", "backend", "seed", "status", "steps", "cycles", "alpha range", "error", "started"):
            table.add_column(col)
        for r in rows:
            alpha = "" if r["alpha_min_deg"] is None else f"{r['alpha_min_deg']:+.1f}..{r['alpha_max_deg']:+.1f}"
            err = "" if r["alpha_error_rms_deg"] is None else f"{r['alpha_error_rms_deg']:.2f}"
            table.add_row(str(r["id"]), r["object"], r["backend"], str(r["seed"]), r["status"], str(r["steps"]),
                          str(r["cycles_completed"]), alpha, err, r["started"])
        Console().print(table)

    emit(rows, as_json, human)


@cli.command()
@click.argument("trial_id", type=int)
@click.option("--steps", "with_steps", is_flag=True, help="Include every step (angles, contacts, estimates).")
@db_option
@json_option
def show(trial_id, with_steps, db_path, as_json) -> None:
    """Print one stored trial.

    \b
    Example:
        harness show 1 --steps --json
    """
    from harness.db import open_db, resolve_path
    from harness.store import load_trial

    trial = load_trial(open_db(db_path), trial_id, with_steps=with_steps)
    data = {k: v for k, v in trial.items() if k not in ("object_contour", "steps")}
    if with_steps:
        data["steps"] = [_jsonable(step) for step in trial["steps"]]

    def human(d):
        table(f"Trial {d['id']}", _trial_rows({**d, "trial_id": d["id"]}, resolve_path(db_path)))

    emit(data, as_json, human)


def _jsonable(step: dict) -> dict:
    import numpy as np

    out = {}
    for key, value in step.items():
        if key == "frame":
            out["frame_nonzero"] = int(np.count_nonzero(value))
        elif isinstance(value, np.ndarray):
            out[key] = [round(float(v), 6) for v in value]
        else:
            out[key] = value
    return out


@cli.command()
@click.option("--only", multiple=True, metavar="NAME", help="Run only these benchmarks (repeatable).")
@json_option
def bench(only: tuple[str, ...], as_json: bool) -> None:
    """Time the harness: tactile frames and physics steps per second, a whole trial, matching
    against 10 to 1,000 models, and the nightly with 1 and 2 workers (figures go here, never in
    tests).

    \b
    Example:
        harness bench --json
        harness bench --only match --only nightly
    """
    from harness import bench as benchmarks

    unknown = [name for name in only if name not in benchmarks.BENCHES]
    if unknown:
        raise HarnessError(f"unknown benchmark {unknown[0]!r}; known: {', '.join(benchmarks.BENCHES)}")
    results = benchmarks.run(only)
    emit(results, as_json, lambda r: table("harness bench (one core)", benchmarks.describe(r)))


@cli.command()
@click.argument("name")
@click.option("--shape", "kind", default=None, metavar="KIND",
              help="A built-in family: cylinder, ellipse, object-1, rounded-rect, polygon, superellipse, bean.")
@click.option("--param", "params", multiple=True, metavar="K=V", help="A shape parameter in mm (repeatable).")
@click.option("--contour", "contour_path", type=click.Path(dir_okay=False), default=None,
              help="A contour CSV: columns x_mm,y_mm, one point a row, closed.")
@click.option("--mesh", "mesh_path", type=click.Path(dir_okay=False), default=None,
              help="An STL/OBJ/PLY mesh in mm, prism axis along z; its section is the contour.")
@click.option("--section-z", type=float, default=None, metavar="MM", help="Where to section the mesh (default mid-height).")
@click.option("--from-trial", "trial_id", type=int, default=None, metavar="ID", help="What a stored trial reconstructed.")
@click.option("--method", type=click.Choice(["paper", "paper-eq8", "pose", "smooth"]), default=None, help="Reconstruction for --from-trial.")
@click.option("--height", "height_mm", type=float, default=None, metavar="MM", help="Prism height (default 100 mm).")
@db_option
@json_option
def enroll(name, kind, params, contour_path, mesh_path, section_z, trial_id, method, height_mm, db_path, as_json):
    """Enrol an object model under NAME, from exactly one source.

    \b
    Example:
        harness enroll wide-ellipse --shape ellipse --param a=40 --param b=28
        harness enroll cup --mesh cup.stl --section-z 40
        harness enroll felt --from-trial 12
    """
    from harness.catalog import add_model
    from harness.db import open_db
    from harness.recognition import enroll as make

    sources = [x is not None for x in (kind, contour_path, mesh_path, trial_id)]
    if sum(sources) != 1:
        raise click.UsageError("give exactly one of --shape, --contour, --mesh, --from-trial")
    if params and kind is None:
        raise click.UsageError("--param goes with --shape")
    db = open_db(db_path)
    if kind is not None:
        model = make.from_shape(name, kind, _params(params), height_mm)
    elif contour_path is not None:
        model = make.from_contour_file(name, contour_path, height_mm)
    elif mesh_path is not None:
        model = make.from_mesh(name, mesh_path, section_z, height_mm)
    else:
        model = _model_from_trial(db, name, trial_id, method, height_mm)
    add_model(db, model)
    row = {"name": model.name, "kind": model.kind, "params": model.params, "points": len(model.contour.points),
           "height_mm": model.height_mm, "source": model.source}
    emit(row, as_json, lambda r: click.echo(f"enrolled {r['name']} ({r['kind']}, {r['points']} points, "
                                             f"{r['height_mm']:g} mm high) from {r['source']}"))


def _params(items: tuple[str, ...]) -> dict[str, float]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            raise click.BadParameter(f"expected K=V with a number, got {item!r}", param_hint="--param") from None
        if not sep:
            raise click.BadParameter(f"expected K=V, got {item!r}", param_hint="--param")
    return out


def _model_from_trial(db, name, trial_id, method, height_mm):
    from harness.recognition import enroll as make
    from harness.recognition.reconstruct import TrialSteps, reconstruct
    from harness.recognition.signature import signature
    from harness.spec import MatchSpec
    from harness.store import load_trial

    trial = load_trial(db, trial_id)
    method = method or MatchSpec().method
    if len(trial["steps"]) < 10:
        raise HarnessError(f"trial {trial_id} has too few steps to reconstruct a shape")
    sig = signature(reconstruct(TrialSteps.from_steps(trial["steps"]), method))
    return make.from_reconstruction(name, trial_id, [sig.curve1, sig.curve2], method, height_mm)


@cli.command("objects")
@db_option
@json_option
def objects_command(db_path, as_json) -> None:
    """List the enrolled object models.

    \b
    Example:
        harness objects --json
    """
    from harness.catalog import list_models
    from harness.db import open_db

    rows = list_models(open_db(db_path))

    def human(rows):
        table("Object models", [(r["name"], f"{r['kind']} {r['params'] or ''}  {r['width_mm']:g} x {r['depth_mm']:g} mm, "
                                              f"{r['height_mm']:g} mm high  ({r['source']})") for r in rows])

    emit(rows, as_json, human)


@cli.command()
@click.argument("name")
@db_option
def forget(name, db_path) -> None:
    """Remove an enrolled object model (stored trials keep their own copy of its contour).

    \b
    Example:
        harness forget wide-ellipse
    """
    from harness.catalog import forget_model
    from harness.db import open_db

    forget_model(open_db(db_path), name)
    click.echo(f"forgot {name}")


@cli.command()
@click.argument("trial_id", type=int)
@click.option("--method", type=click.Choice(["paper", "paper-eq8", "pose", "smooth"]), default=None, help="Reconstruction method.")
@click.option("--matcher", type=click.Choice(["probabilistic", "paper"]), default=None, help="Recognition matcher.")
@click.option("--episode", "episode", is_flag=True, help="ID is an episode: re-run the fused recognition of its grasps.")
@db_option
@json_option
def recognize(trial_id, method, matcher, episode, db_path, as_json) -> None:
    """Reconstruct and recognise a stored trial again, against today's models, without the hand.

    \b
    Example:
        harness recognize 12 --method pose
    """
    from harness.db import open_db
    from harness.recognize import recognize_again

    result = recognize_again(open_db(db_path), trial_id, method, matcher, episode)

    def human(r):
        rows = [("trial", str(r["trial_id"])), ("object", r["object"]), ("recognised", r["recognized"] or "unknown"),
                ("method", r["method"]), ("matcher", r["matcher"])]
        if r.get("confidence") is not None:
            rows.append(("confidence", f"{r['confidence']:.3f} over {r['grasps']} grasp(s)"))
        rows += [(f"candidate {k + 1}", _candidate_text(c)) for k, c in enumerate(r["candidates"][:5])]
        if r.get("reconstruction_rms_mm") is not None:
            rows.append(("reconstruction error", f"{r['reconstruction_rms_mm']:.2f} mm RMS"))
        table("Recognition", rows)

    emit(result, as_json, human)


def _candidate_text(c: dict) -> str:
    return f"{c['name']} score {c['score']:.2f}" + ("" if c.get("r2") is None else f" R^2 {c['r2']:.2f}")


cli.add_command(hand)
cli.add_command(emulate)
cli.add_command(report)
cli.add_command(nightly)
cli.add_command(export)
cli.add_command(replay)


def main(argv: list[str] | None = None) -> int:
    """Run the command line in-process; returns the exit status instead of exiting."""
    try:
        # without standalone mode click returns a command's Exit status instead of raising it
        status = cli.main(args=argv, prog_name="harness", standalone_mode=False)
    except HarnessError as exc:
        click.echo(f"harness: error: {exc}", err=True)
        return 1
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.UsageError as exc:
        command = exc.ctx.command_path if exc.ctx is not None else "harness"
        click.echo(f"harness: error: {exc.format_message()} (see '{command} --help')", err=True)
        return exc.exit_code
    except click.ClickException as exc:
        click.echo(f"harness: error: {exc.format_message()}", err=True)
        return exc.exit_code
    except click.exceptions.Abort:
        click.echo("harness: aborted", err=True)
        return 130
    except KeyboardInterrupt:
        click.echo("harness: interrupted", err=True)
        return 130
    return status if isinstance(status, int) else 0


def run() -> None:
    """Console-script entry point."""
    sys.exit(main(sys.argv[1:]))
