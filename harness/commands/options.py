"""Flags several commands share, and turning them into a trial spec and an object model.

Numbers a user types are checked here, where the flag's name is known, so a refusal names the
flag (``--cycles must be positive``), not the spec class behind it.
"""

from __future__ import annotations

import math

import click

from harness.cli_util import config_option
from harness.errors import ConfigError

#: SQLite stores integers in 64 bits: seeds and ids beyond are refused before anything runs.
INT64_MAX = 2**63 - 1


class _Int64(click.IntRange):
    """0 .. 2^63-1, said so in the help (click would print all nineteen digits)."""

    def _describe_range(self) -> str:
        return "0 .. 2^63-1"


SEED = _Int64(0, INT64_MAX)
TRIAL_ID = _Int64(0, INT64_MAX)


def backend_option(f):
    return click.option("--backend", default="sim", show_default=True, metavar="NAME",
                        help="Hand backend, from the harness.backends registry.")(f)


def seed_option(f):
    return click.option("--seed", type=SEED, default=1, show_default=True,
                        metavar="N", help="Seed of the trial's random streams.")(f)


def gui_option(f):
    return click.option("--gui", is_flag=True, help="Open the PyBullet window (needs a display).")(f)


def positive_mm(ctx, param, value):
    """A click callback: a finite, positive number (nan, inf, 0 and negatives are refused)."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise click.BadParameter(f"must be a positive number of mm, got {value:g}")
    return value


def object_options(f):
    f = click.option("--object-file", type=click.Path(dir_okay=False), default=None,
                     help="A contour CSV (x_mm,y_mm) of an object that is not enrolled.")(f)
    return click.option("--object", "object_name", default=None, metavar="NAME", help="Object model by name.")(f)


def model_for(db_path, object_name: str | None, object_file: str | None):
    """The object to use: an enrolled model by name, or a contour file that is not enrolled.

    A database that does not exist yet would be created holding the built-in models, so a name
    is looked up among those first: a misspelt object then leaves no new file behind."""
    from harness.recognition.contour_file import model_from_file
    from harness.recognition.models import builtin_models, not_found
    from harness.storage.catalog import get_model
    from harness.storage.db import open_db, resolve_path

    if (object_name is None) == (object_file is None):
        raise click.UsageError("give exactly one of --object NAME or --object-file FILE")
    if object_file is not None:
        return model_from_file(object_file)
    if not resolve_path(db_path).exists():
        builtin = builtin_models()
        if object_name not in builtin:
            raise not_found(object_name, list(builtin))
    return get_model(open_db(db_path), object_name)


#: Flags that set one trial-spec value each (``--set`` reaches every other one).
SPEC_FLAGS = {
    "cycles": "manipulation.cycles", "delta_theta": "grasp.delta_theta_deg", "delta_alpha": "manipulation.delta_alpha_deg",
    "rho": "manipulation.rho_mm", "force": "grasp.force_desired_n", "mu": "manipulation.mu",
    "estimator": "manipulation.estimator", "matcher": "match.matcher",
}


def spec_options(f):
    """The trial-spec flags. Each is one ``click.option`` in this list, so a new one is a line
    here and a line in ``SPEC_FLAGS``."""
    options = [
        click.option("--cycles", type=int, default=None, help="ccw/cw cycles (default 3, as the paper)."),
        click.option("--delta-theta", type=float, default=None, metavar="DEG", help="Closing step of the grasp."),
        click.option("--delta-alpha", type=float, default=None, metavar="DEG", help="Desired rotation per step."),
        click.option("--rho", type=float, default=None, metavar="MM", help="Force regulation step of d (mm)."),
        click.option("--force", type=float, default=None, metavar="N", help="Desired grasp force F^d (N)."),
        click.option("--mu", type=float, default=None, help="Friction coefficient of the friction check."),
        click.option("--estimator", type=click.Choice(["rolling", "paper"]), default=None,
                     help="Which alpha the trial reports (its table, JSON, stored range and error, and the "
                          "orientation track): the rolling estimator or eq. 8; both are recorded "
                          "[default: rolling]."),
        click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
                     help="Any spec value, e.g. --set manipulation.force_max_n=5 (repeatable)."),
    ]
    for option in reversed(options):
        f = option(f)
    return config_option(f)


def spec_from(config_path, settings, **flags):
    """The trial spec from defaults, the config file, ``--set`` items and the spec flags. A
    refused value is named as the user wrote it: the flag, or the ``--set`` key."""
    from harness.session import resolve_spec

    overrides, written = {}, {}
    for name, value in flags.items():
        if value is not None:
            overrides[SPEC_FLAGS[name]] = value
            written[SPEC_FLAGS[name]] = "--" + name.replace("_", "-")
    for item in settings:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise click.BadParameter(f"expected KEY=VALUE, got {item!r}", param_hint="--set")
        overrides[key.strip()] = parse_value(raw.strip())
        written[key.strip()] = f"--set {key.strip()}"
    try:
        return resolve_spec(config_path, overrides)
    except ConfigError as exc:
        raise _as_written(exc, written) from None


def _as_written(exc: ConfigError, written: dict[str, str]) -> ConfigError:
    """The spec's error with its key replaced by the flag the user typed, when one set it."""
    key = getattr(exc, "key", None)
    if key in written:
        return ConfigError(f"{written[key]} {exc.reason}", key, exc.reason)
    return exc


def parse_value(raw: str):
    """A ``--set`` value as TOML reads it (numbers, booleans, quoted strings); else the text."""
    import tomllib

    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw
