"""``harness enroll``, ``objects``, ``forget`` and ``recognize``: the object models and matching
against them."""

from __future__ import annotations

import click

from harness.cli_util import columns, db_option, emit, json_option, table
from harness.commands.options import TRIAL_ID, positive_mm
from harness.errors import HarnessError
from harness.text import plural

#: ``harness.recognition.reconstruct.METHODS``, written out so that ``--help`` imports no numerics
#: (``tests/test_cli.py`` checks the two agree).
METHOD_CHOICES = ("smooth", "paper", "paper-eq8", "pose")


def _families() -> str:
    """Each built-in shape family with its parameters and defaults, for ``enroll --help``."""
    from harness.recognition.shapes import SHAPES

    lines = [f"  {kind.name}: {' '.join(f'{k}={v:g}' for k, v in kind.defaults.items())}  ({kind.summary})"
             for kind in SHAPES.values()]
    return "\n".join(lines)


class _EnrollCommand(click.Command):
    """``enroll``, whose help lists the shape families as the shapes module defines them."""

    def format_epilog(self, ctx, formatter):
        formatter.write_paragraph()
        formatter.write_text("Shape families and their parameters (mm; the defaults shown):")
        with formatter.indentation():
            for line in _families().splitlines():
                formatter.write_text(line.strip())


@click.command(cls=_EnrollCommand)
@click.argument("name")
@click.option("--shape", "kind", default=None, metavar="KIND",
              help="A built-in family: cylinder, ellipse, object-1, rounded-rect, polygon, superellipse, bean "
                   "(parameters below).")
@click.option("--param", "params", multiple=True, metavar="K=V", help="A shape parameter in mm (repeatable).")
@click.option("--contour", "contour_path", type=click.Path(dir_okay=False), default=None,
              help="A contour CSV: columns x_mm,y_mm, one point a row, closed.")
@click.option("--mesh", "mesh_path", type=click.Path(dir_okay=False), default=None,
              help="An STL/OBJ/PLY mesh in mm, prism axis along z; its section is the contour.")
@click.option("--section-z", type=float, default=None, metavar="MM", help="Where to section the mesh (default mid-height).")
@click.option("--from-trial", "trial_id", type=TRIAL_ID, default=None, metavar="ID",
              help="What a stored trial reconstructed.")
@click.option("--method", type=click.Choice(METHOD_CHOICES), default=None, help="Reconstruction for --from-trial.")
@click.option("--height", "height_mm", type=float, default=None, metavar="MM", callback=positive_mm,
              help="Prism height (default 100 mm; a mesh's own height).")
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
    from harness.recognition import enroll as make
    from harness.storage.catalog import add_model
    from harness.storage.db import open_db, require_writable

    sources = [x is not None for x in (kind, contour_path, mesh_path, trial_id)]
    if sum(sources) != 1:
        raise click.UsageError("give exactly one of --shape, --contour, --mesh, --from-trial")
    if params and kind is None:
        raise click.UsageError("--param goes with --shape")
    if section_z is not None and mesh_path is None:
        raise click.UsageError("--section-z goes with --mesh")
    if method is not None and trial_id is None:
        raise click.UsageError("--method goes with --from-trial")
    shape_params = _params(params)
    db = open_db(require_writable(db_path))
    if kind is not None:
        model = make.from_shape(name, kind, shape_params, height_mm)
    elif contour_path is not None:
        model = make.from_contour_file(name, contour_path, height_mm)
    elif mesh_path is not None:
        model = make.from_mesh(name, mesh_path, section_z, height_mm)
    else:
        model = _model_from_trial(db, name, trial_id, method, height_mm)
    add_model(db, model)
    row = {"name": model.name, "kind": model.kind, "params": model.params, "points": len(model.contour.points),
           "height_mm": model.height_mm, "source": model.source}
    emit(row, as_json, lambda r: click.echo(f"enrolled {r['name']} ({r['kind']}, {plural(r['points'], 'point')}, "
                                             f"{r['height_mm']:g} mm high) from {r['source']}"))


def _params(items: tuple[str, ...]) -> dict[str, float]:
    """``--param k=v`` items as numbers; nan and inf are not a size."""
    import math

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise click.BadParameter(f"expected K=V, got {item!r}", param_hint="--param")
        try:
            number = float(value)
        except ValueError:
            raise click.BadParameter(f"expected K=V with a number, got {item!r}", param_hint="--param") from None
        if not math.isfinite(number):
            raise click.BadParameter(f"{key.strip()} must be a finite number, got {value.strip()}", param_hint="--param")
        if key.strip() in out:  # the last one silently won, so a typo'd repeat changed the shape
            raise click.BadParameter(f"{key.strip()} is given twice", param_hint="--param")
        out[key.strip()] = number
    return out


def _model_from_trial(db, name, trial_id, method, height_mm):
    from harness.recognition import enroll as make
    from harness.recognition.reconstruct import TrialSteps, reconstruct
    from harness.recognition.signature import signature
    from harness.spec import MatchSpec
    from harness.storage.store import load_trial

    trial = load_trial(db, trial_id)
    method = method or MatchSpec().method
    if len(trial["steps"]) < 10:
        raise HarnessError(f"trial {trial_id} has too few steps to reconstruct a shape")
    sig = signature(reconstruct(TrialSteps.from_steps(trial["steps"]), method))
    return make.from_reconstruction(name, trial_id, [sig.curve1, sig.curve2], method, height_mm)


@click.command("objects")
@db_option
@json_option
def objects_command(db_path, as_json) -> None:
    """List the enrolled object models (--json: an array of rows).

    \b
    Example:
        harness objects --json
    """
    from harness.storage.catalog import list_models
    from harness.storage.db import open_db

    rows = list_models(open_db(db_path))
    header = ("name", "kind", "parameters (mm)", "size (mm)", "height (mm)", "source")
    emit(rows, as_json, lambda rows: columns("Object models", header, [_model_row(r) for r in rows]))


def _model_row(r: dict) -> tuple[str, ...]:
    params = " ".join(f"{k}={_g(v)}" for k, v in (r["params"] or {}).items())
    return (r["name"], r["kind"], params, f"{_g(r['width_mm'])} x {_g(r['depth_mm'])}", _g(r["height_mm"]), r["source"])


def _g(value) -> str:
    """A number as ``%g``; anything else (a NULL an older harness stored) as it is."""
    return f"{value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)


@click.command()
@click.argument("name")
@db_option
def forget(name, db_path) -> None:
    """Remove an enrolled object model (stored trials keep their own copy of its contour).

    \b
    Example:
        harness forget wide-ellipse
    """
    from harness.storage.catalog import forget_model
    from harness.storage.db import open_db, require_writable

    forget_model(open_db(require_writable(db_path)), name)
    click.echo(f"forgot {name}")


@click.command()
@click.argument("trial_id", type=TRIAL_ID)
@click.option("--method", type=click.Choice(METHOD_CHOICES), default=None,
              help="Reconstruction method (default smooth; paper = eqs. 9-16, paper-eq8 = the paper as printed).")
@click.option("--matcher", type=click.Choice(["probabilistic", "paper"]), default=None, help="Recognition matcher.")
@click.option("--episode", "episode", is_flag=True, help="ID is an episode: re-run the fused recognition of its grasps.")
@db_option
@json_option
def recognize(trial_id, method, matcher, episode, db_path, as_json) -> None:
    """Reconstruct and recognise a stored trial (or an episode's grasps) again, against today's
    models, without the hand ("recognized" is null in --json when the answer is unknown).

    \b
    Example:
        harness recognize 12 --method pose
        harness recognize 3 --episode --json
    """
    from harness.recognize import recognize_again
    from harness.storage.db import open_db, require_writable

    result = recognize_again(open_db(require_writable(db_path)), trial_id, method, matcher, episode)

    def human(r):
        rows = [("trial", str(r["trial_id"])), ("object", r["object"]), ("recognised", r["recognized"] or "unknown"),
                ("method", r["method"]), ("matcher", r["matcher"])]
        if r.get("confidence") is not None:
            rows.append(("confidence", f"{r['confidence']:.3f} over {r['grasps']} grasp(s)"))
        rows += [(f"candidate {k + 1}", _candidate_text(c)) for k, c in enumerate(r["candidates"][:5])]
        if r.get("reconstruction_rms_mm") is not None:  # an episode's fused result has none
            rows.append(("reconstruction error", f"{r['reconstruction_rms_mm']:.2f} mm RMS"))
        table("Recognition", rows)

    emit(result, as_json, human)


def _candidate_text(c: dict) -> str:
    return f"{c['name']} score {c['score']:.2f}" + ("" if c.get("r2") is None else f" R^2 {c['r2']:.2f}")
