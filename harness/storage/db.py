"""The SQLite database: where it is, opening it safely, and its schema as migrations.

One file holds trial records and (from the recognition work) object models. Opening applies any
pending migration (sqlite-utils ``Migrations``), switches to WAL so readers never block the
writer, and sets a busy timeout so two processes that write at once wait for each other instead
of failing. Every write happens inside ``with db.conn:`` (one transaction).

Where: ``--db PATH``, else ``$HARNESS_DB``, else ``objects_db/harness.sqlite`` in the checkout.
A path whose folder does not exist, a file that is not a database, another application's SQLite
database (looked at read-only and left byte for byte as it was) or one of ours that lost a table
is a ``DatabaseError``; nothing is created or changed in such a file.
"""

from __future__ import annotations

import os
import sqlite3
import time
from pathlib import Path

import sqlite_utils
from sqlite_utils import Migrations

from harness.errors import DatabaseError

DEFAULT_PATH = Path(__file__).resolve().parents[2] / "objects_db" / "harness.sqlite"
BUSY_TIMEOUT_MS = 30_000

migrations = Migrations("harness")


@migrations()
def m001_trials(db: sqlite_utils.Database) -> None:
    db["trials"].create({
        "id": int, "object": str, "backend": str, "seed": int, "spec": str, "code_version": str,
        "started": str, "ended": str, "status": str, "message": str,
        "steps": int, "cycles_completed": int, "reversals": int, "reversal_log": str,
        "alpha_min_deg": float, "alpha_max_deg": float, "alpha_error_rms_deg": float,
        "alpha_paper_error_rms_deg": float, "true_alpha_min_deg": float, "true_alpha_max_deg": float,
        "grasp_steps": int, "grasp_force_n": float, "wall_s": float, "hand_s": float,
        "object_contour": str, "object_height_mm": float,
    }, pk="id")
    db["trials"].create_index(["object"])
    db["trials"].create_index(["started"])
    columns = {"trial_id": int, "i": int, "direction": int, "event": str, "q": str, "q_cmd": str, "target": str,
               "frame": bytes}
    for name in ("p1x", "p1z", "p2x", "p2z", "s1x", "s1z", "s2x", "s2z", "n1x", "n1z", "n2x", "n2z", "u1", "u2",
                 "d", "l1", "l2", "delta_alpha", "alpha", "delta_alpha_paper", "alpha_paper", "force", "f1", "f2",
                 "hand_s", "true_x", "true_z", "true_theta"):
        columns[name] = float
    db["steps"].create(columns, pk=("trial_id", "i"), foreign_keys=[("trial_id", "trials", "id")])


@migrations()
def m002_step_pose(db: sqlite_utils.Database) -> None:
    """The rolling estimator's object origin and the pads in contact, for reconstruction."""
    for column, kind in (("est_x", float), ("est_z", float), ("pad1", str), ("pad2", str)):
        db["steps"].add_column(column, kind)


@migrations()
def m003_models_and_results(db: sqlite_utils.Database) -> None:
    """Object models, trial signatures and recognition results."""
    db["models"].create({"name": str, "kind": str, "params": str, "contour": str, "height_mm": float,
                         "source": str, "created": str}, pk="name")
    db["signatures"].create({"trial_id": int, "method": str, "data": str, "created": str},
                            pk=("trial_id", "method"), foreign_keys=[("trial_id", "trials", "id")])
    db["results"].create({"id": int, "trial_id": int, "method": str, "recognized": str, "candidates": str,
                          "reconstruction_rms_mm": float, "models_tested": int, "match_spec": str, "created": str},
                         pk="id", foreign_keys=[("trial_id", "trials", "id")])
    db["results"].create_index(["trial_id"])


@migrations()
def m004_table_ii_models(db: sqlite_utils.Database) -> None:
    """Enrol the versioned Table II model files (objects_db/models/*.json) once, so a fresh
    database recognises them at once; forgetting one later is not undone."""
    from harness.recognition.models import builtin_models
    from harness.storage.catalog import model_row

    for model in builtin_models().values():
        db["models"].insert(model_row(model), ignore=True)


@migrations()
def m005_trial_noise_and_run(db: sqlite_utils.Database) -> None:
    """The sensor-noise level a trial ran at, and the nightly run it belongs to (if any)."""
    db["trials"].add_column("noise", str)
    db["trials"].add_column("run", str)
    db["trials"].create_index(["run"])


@migrations()
def m006_episodes(db: sqlite_utils.Database) -> None:
    """Episodes: several grasps of one object, each its own trial row, recognised together
    (``harness trial --grasps N``); a trial of no episode has ``episode`` null. Results say
    which matcher made them, its posterior and confidence, and, for an episode's fused result,
    the episode and how many grasps it used."""
    db["episodes"].create({"id": int, "object": str, "backend": str, "seed": int, "grasps_planned": int,
                           "created": str}, pk="id")
    db["trials"].add_column("episode", int)
    db["trials"].add_column("grasp", int)
    db["trials"].create_index(["episode"])
    for column, kind in (("matcher", str), ("posterior", str), ("confidence", float), ("episode", int),
                         ("grasps", int)):
        db["results"].add_column(column, kind)


#: The tables the migrations make, each with the foreign key it must keep (None: none). A table
#: that is missing afterwards was dropped by hand: sqlite-utils would recreate it on the next
#: insert without its foreign key, so it is refused instead.
TABLES = {"trials": None, "steps": "trials", "models": None, "signatures": "trials", "results": "trials", "episodes": None}


def _migrate(db: sqlite_utils.Database) -> None:
    """Apply pending migrations, all of them in one transaction (a failure leaves the file as it
    was). Two processes opening a new database at once can both see a migration pending; the
    second then fails on what the first created, and simply re-checks."""
    for attempt in range(3):
        try:
            with db.atomic():
                migrations.apply(db)
            return
        except sqlite3.OperationalError as exc:
            if "already exists" not in str(exc) or attempt == 2:
                raise


def _check_tables(db: sqlite_utils.Database, target: Path) -> None:
    """Every table of the schema is there, with its foreign key (see ``TABLES``)."""
    names = set(db.table_names())
    for table, parent in TABLES.items():
        if table not in names:
            raise DatabaseError(f"{target} has lost its {table!r} table (dropped by hand?); restore the file "
                                "from a backup or start a new database with --db")
        if parent is not None and not any(fk.other_table == parent for fk in db[table].foreign_keys):
            raise DatabaseError(f"{target}: table {table!r} has lost its foreign key to {parent!r}; "
                                "restore the file from a backup or start a new database with --db")


def _foreign(target: Path) -> list[str] | None:
    """The tables of a database that is not ours (None when it is ours, new or empty), read
    through a read-only connection so a foreign file's bytes are never touched."""
    if not target.exists() or target.stat().st_size == 0:
        return None
    conn = sqlite3.connect(f"{target.resolve().as_uri()}?mode=ro", uri=True, timeout=BUSY_TIMEOUT_MS / 1000)
    try:
        tables = [r[0] for r in conn.execute("select name from sqlite_master where type = 'table'")]
        if not tables:
            return None
        if Migrations.migrations_table in tables:
            ours = conn.execute(f"select count(*) from {Migrations.migrations_table} where migration_set = ?",
                                [migrations.name]).fetchone()[0]
            if ours:
                return None
        return tables
    finally:
        conn.close()


def resolve_path(path: str | os.PathLike | None = None) -> Path:
    """The database file a command should use."""
    if path is not None:
        return Path(path)
    env = os.environ.get("HARNESS_DB")
    return Path(env) if env else DEFAULT_PATH


def open_db(path: str | os.PathLike | None = None) -> sqlite_utils.Database:
    """Open (creating if needed) and migrate the database; raise ``DatabaseError`` if it can't be."""
    target = resolve_path(path)
    if not target.parent.is_dir():
        raise DatabaseError(f"database folder does not exist: {target.parent}")
    if target.exists() and target.is_dir():
        raise DatabaseError(f"database path is a folder: {target}")
    if not target.exists():
        _create(target)
    elif not _writable(target):
        return _open_read_only(target)
    deadline = time.monotonic() + BUSY_TIMEOUT_MS / 1000
    delay = 0.02
    while True:
        try:
            return _open(target)
        except sqlite3.OperationalError as exc:
            # another process is creating or migrating the same file: wait for it
            if "locked" not in str(exc) or time.monotonic() > deadline:
                raise DatabaseError(f"{target} is not a usable harness database ({exc})") from None
            time.sleep(delay)
            delay = min(delay * 2, 0.5)
        except sqlite3.DatabaseError as exc:
            raise DatabaseError(f"{target} is not a usable harness database ({exc})") from None


def require_writable(path: str | os.PathLike | None = None) -> Path:
    """The database file, if this process may write it and its folder (SQLite writes its
    journal beside it); else a ``DatabaseError``. Asked before a trial starts: the record of
    a trial is written at its end, and a read-only file would lose the whole run then."""
    target = resolve_path(path)
    blocked = _read_only_part(target)
    if blocked is not None:
        raise DatabaseError(f"{blocked} is read-only: a trial, enrolment or result could not be stored there")
    return target


def _read_only_part(target: Path) -> Path | None:
    """The first of the database, its journal and (where SQLite must make a file in it) its
    folder that this process may not write; None when all may be."""
    journal = [Path(f"{target}{suffix}") for suffix in ("-wal", "-shm")]
    needs_folder = not target.exists() or not all(j.exists() for j in journal)
    for where in [target, *journal] + ([target.parent] if needs_folder else []):
        if where.exists() and not os.access(where, os.W_OK):
            return where
    return None


def _writable(target: Path) -> bool:
    return _read_only_part(target) is None


def _open_read_only(target: Path) -> sqlite_utils.Database:
    """A database this process may not write (an archive on a read-only mount, a file of
    another user's): opened for reading as it is, if it is ours and fully migrated.

    With its write-ahead journal beside it (rows not yet in the file), a plain read-only
    connection, which reads the journal; SQLite needs to make its shared memory for that, so on
    a read-only file system this is refused rather than shown without those rows. Without one,
    ``immutable``: the file is all there is, and SQLite then needs nothing beside it."""
    wal = Path(f"{target}-wal")
    journal = wal.exists() and wal.stat().st_size > 0
    uri = f"{target.resolve().as_uri()}?mode=ro" + ("" if journal else "&immutable=1")
    try:
        conn = sqlite3.connect(uri, uri=True, timeout=BUSY_TIMEOUT_MS / 1000)
        tables = [r[0] for r in conn.execute("select name from sqlite_master where type = 'table'")]
    except sqlite3.DatabaseError as exc:
        if journal:
            raise DatabaseError(f"{target} is read-only with its journal {wal.name} beside it, which SQLite cannot "
                                f"read there ({exc}); copy the database and its -wal file somewhere writable") from None
        raise DatabaseError(f"{target} is not a usable harness database ({exc})") from None
    db = sqlite_utils.Database(conn)
    try:
        ours = Migrations.migrations_table in tables and conn.execute(
            f"select count(*) from {Migrations.migrations_table} where migration_set = ?", [migrations.name]).fetchone()[0]
        if not ours:
            raise DatabaseError(f"{target} is read-only and not a harness database: it was left as it was")
        if migrations.pending(db):
            raise DatabaseError(f"{target} is read-only and was made by an older harness: its schema cannot be "
                                "brought up to date there; copy it somewhere writable")
        _check_tables(db, target)
    except BaseException:
        conn.close()
        raise
    return db


def _create(target: Path) -> None:
    """Make a new, fully migrated database at ``target``, or none at all: it is built under a
    temporary name beside it and linked into place only when complete, so a Ctrl-C or an error
    while the schema is made leaves no half-made file (which the next command would have to
    tell from another application's). If another process got there first, its file stays."""
    building = target.with_name(f".{target.name}.{os.getpid()}.new")
    try:
        _open(building).conn.close()  # closing the last connection checkpoints the WAL into the file
        try:
            os.link(building, target)
        except FileExistsError:
            pass
        except OSError:  # a file system without hard links: a plain rename, if still free
            if not target.exists():
                os.replace(building, target)
    except sqlite3.DatabaseError as exc:
        raise DatabaseError(f"{target} could not be created ({exc})") from None
    except OSError as exc:
        raise DatabaseError(f"{target} could not be created ({exc.strerror or exc})") from None
    finally:
        for suffix in ("", "-wal", "-shm"):
            try:
                Path(f"{building}{suffix}").unlink(missing_ok=True)
            except OSError:  # a read-only file system, where nothing was made to remove
                pass


def _open(target: Path) -> sqlite_utils.Database:
    foreign = _foreign(target)
    if foreign is not None:
        shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
        raise DatabaseError(f"{target} is another application's database (tables {shown}), not a harness one; "
                            "it was left as it was: give a new file with --db")
    conn = sqlite3.connect(str(target), timeout=BUSY_TIMEOUT_MS / 1000)
    try:
        conn.execute(f"PRAGMA busy_timeout = {BUSY_TIMEOUT_MS}")
        if conn.execute("PRAGMA journal_mode").fetchone()[0].lower() != "wal":
            conn.execute("PRAGMA journal_mode = WAL")  # persistent: only the first opener sets it
        conn.execute("PRAGMA foreign_keys = ON")
        db = sqlite_utils.Database(conn)
        _migrate(db)
        _check_tables(db, target)
        return db
    except BaseException:
        conn.close()
        raise
