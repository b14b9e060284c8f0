"""The model catalogue in the database: add, list, get, forget, and the search index over it.

Models are stored as their contour (mm, counter-clockwise, centred) plus where they came from,
so what the simulator builds and what the matcher compares are the same points. Writes are one
transaction each; a name is unique, and adding a name that exists is an error, never an
overwrite.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
from datetime import datetime, timezone

import numpy as np
import sqlite_utils

from harness.errors import DatabaseError, ModelNotFound, ObjectError
from harness.recognition.models import ObjectModel, check_height, check_name, not_found
from harness.recognition.shapes import check_extent, make_contour


def model_row(model: ObjectModel) -> dict:
    return {"name": model.name, "kind": model.kind, "params": json.dumps(model.params),
            "contour": json.dumps(np.round(model.contour.points, 5).tolist()), "height_mm": float(model.height_mm),
            "source": model.source, "created": datetime.now(timezone.utc).isoformat(timespec="seconds")}


def _usable_height(value) -> bool:
    return isinstance(value, (int, float)) and bool(np.isfinite(value)) and value > 0


def _model(row: dict) -> ObjectModel:
    if not _usable_height(row["height_mm"]):
        raise ObjectError(f"model {row['name']!r} has no usable height ({row['height_mm']!r}, stored by an older "
                          f"harness); 'harness forget {row['name']}' and enrol it again")
    contour = make_contour(np.array(json.loads(row["contour"])), row["name"])
    return ObjectModel(row["name"], row["kind"], contour, row["height_mm"], json.loads(row["params"] or "{}"),
                       row["source"] or "")


def add_model(db: sqlite_utils.Database, model: ObjectModel) -> None:
    check_name(model.name)
    check_height(model.name, model.height_mm)
    check_extent(model.contour.points, f"model {model.name!r}")
    try:
        with db.conn:
            db["models"].insert(model_row(model))
    except sqlite3.IntegrityError:
        raise DatabaseError(f"a model named {model.name!r} is already enrolled; 'harness forget {model.name}' "
                            "removes it") from None


def get_model(db: sqlite_utils.Database, name: str) -> ObjectModel:
    rows = list(db["models"].rows_where("name = ?", [name]))
    if not rows:
        raise not_found(name, model_names(db))
    return _model(rows[0])


def model_names(db: sqlite_utils.Database) -> list[str]:
    return [row["name"] for row in db.query("select name from models order by name")]


def list_models(db: sqlite_utils.Database) -> list[dict]:
    out = []
    for row in db["models"].rows_where(order_by="name"):
        points = np.array(json.loads(row["contour"]))
        span = np.ptp(points, axis=0)
        out.append({"name": row["name"], "kind": row["kind"], "params": json.loads(row["params"] or "{}"),
                    "points": len(points), "width_mm": round(float(span[0]), 2), "depth_mm": round(float(span[1]), 2),
                    "height_mm": row["height_mm"], "source": row["source"], "created": row["created"]})
    return out


def forget_model(db: sqlite_utils.Database, name: str) -> None:
    if name not in model_names(db):
        raise not_found(name, model_names(db))
    with db.conn:
        db["models"].delete(name)


def all_contours(db: sqlite_utils.Database) -> dict[str, np.ndarray]:
    """Every model's contour, in the order the models were enrolled (the index's row order)."""
    return _contours(_contour_rows(db))


def _contour_rows(db: sqlite_utils.Database) -> list[tuple[str, str]]:
    """(name, contour as stored) of every model, in the order they were enrolled."""
    return db.execute("select name, contour from models order by rowid").fetchall()


def _contours(rows: list[tuple[str, str]]) -> dict[str, np.ndarray]:
    return {name: np.array(json.loads(text)) for name, text in rows}


#: The indexes built in this process, by what they were built from (``_catalogue_digest``),
#: the most recent last; building one for 1,000 models takes seconds, a digest milliseconds.
_INDEX_CACHE: dict = {}
#: How many catalogues' indexes a process keeps (a script may switch between a few databases).
INDEX_CACHE_SIZE = 4


def model_index(db: sqlite_utils.Database, spacing_mm: float):
    """The matcher's index over every enrolled model, rebuilt only when the catalogue changed.
    The digest and the index come from the same rows read once: another process enrolling
    between two reads cannot file one catalogue's index under another's digest."""
    from harness.recognition.match import ModelIndex

    rows = _contour_rows(db)
    key = (_catalogue_digest(rows), spacing_mm)
    index = _INDEX_CACHE.pop(key, None)
    if index is None:
        if not rows:
            raise ModelNotFound("no models are enrolled in this database, so there is nothing to recognise "
                                "against; 'harness enroll NAME --shape KIND' adds one")
        contours = _contours(rows)
        for name, points in contours.items():
            try:
                check_extent(points, f"model {name!r}")
            except ObjectError as exc:  # stored by an older harness, which did not check it
                raise ObjectError(f"{exc}; 'harness forget {name}' removes it") from None
        index = ModelIndex.build(contours, spacing_mm)
    _INDEX_CACHE[key] = index  # most recent last
    while len(_INDEX_CACHE) > INDEX_CACHE_SIZE:
        del _INDEX_CACHE[next(iter(_INDEX_CACHE))]
    return index


def _catalogue_digest(rows: list[tuple[str, str]]) -> str:
    """What the index is built from: every model's name and contour as stored, in
    ``all_contours``' order (the order the index's rows, and so its ties, follow). A stamp of the
    model count, the latest ``created`` and the names kept an index whose model had been
    forgotten and enrolled again with another contour within the same second."""
    digest = hashlib.sha256()
    for name, contour in rows:
        digest.update(f"{len(name)}:{name}{len(contour)}:{contour}".encode())
    return digest.hexdigest()
