"""Reading a contour from a CSV file (columns ``x_mm,y_mm``, one point a row, closed).

Every problem is reported as an ``ObjectError`` naming the file and, where it helps, the line,
so a user sees one clear line instead of a parser's traceback.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from harness.errors import ObjectError
from harness.recognition.models import ObjectModel, check_not_reserved
from harness.recognition.shapes import Contour, check_extent, make_contour

COLUMNS = ("x_mm", "y_mm")


def read_contour_csv(path: str | Path) -> Contour:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ObjectError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ObjectError(f"{path}: cannot read ({exc})") from None
    rows = list(csv.reader(text.splitlines()))
    rows = [r for r in rows if any(cell.strip() for cell in r)]
    if not rows:
        raise ObjectError(f"{path}: empty file; expected a header {','.join(COLUMNS)} and one point a row")
    header = [cell.strip().lower() for cell in rows[0]]
    if header != list(COLUMNS):  # a third column (a z, a unit) would be dropped unseen
        raise ObjectError(f"{path}: line 1: expected the header {','.join(COLUMNS)}, got {','.join(rows[0])}")
    points = []
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != 2:
            raise ObjectError(f"{path}: line {number}: expected two values x_mm,y_mm, got {len(row)}")
        try:
            points.append((float(row[0]), float(row[1])))
        except ValueError:
            raise ObjectError(f"{path}: line {number}: not a number: {','.join(row)}") from None
    return make_contour(np.array(points), str(path))


def write_contour_csv(path: str | Path, points: np.ndarray, close: bool = True) -> None:
    """Write points as a contour CSV (repeating the first point at the end when ``close``)."""
    pts = np.asarray(points, dtype=float)
    if close:
        pts = np.vstack([pts, pts[:1]])
    lines = [",".join(COLUMNS)] + [f"{x:.6f},{y:.6f}" for x, y in pts]
    Path(path).write_text("\n".join(lines) + "\n")


def model_from_file(path: str | Path, height_mm: float = 100.0) -> ObjectModel:
    """An object that is not enrolled, from a contour CSV (mesh files come with enrolment)."""
    path = Path(path)
    if path.suffix.lower() != ".csv":
        raise ObjectError(f"{path}: expected a .csv contour file (columns {','.join(COLUMNS)})")
    check_not_reserved(path.stem, "a contour file's object name")  # the trial's object is named for the file
    contour = read_contour_csv(path)
    check_extent(contour.points, str(path))
    return ObjectModel(path.stem, "contour", contour, height_mm, {}, f"file {path}")
