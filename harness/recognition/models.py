"""Object models: a named contour with its height and where it came from.

The paper's Table II objects ship as versioned files in ``objects_db/models/*.json`` (shape
kind and parameters, not points), so a fresh clone can run a trial at once and the files say
exactly what was built. The SQLite model database (``harness.storage.db``) holds enrolled models.
"""

from __future__ import annotations

import difflib
import json
from dataclasses import dataclass, field
from pathlib import Path

from harness.errors import ModelNotFound, ObjectError
from harness.recognition.shapes import Contour, build_shape

BUILTIN_DIR = Path(__file__).resolve().parents[2] / "objects_db" / "models"
DEFAULT_HEIGHT_MM = 100.0


@dataclass(frozen=True)
class ObjectModel:
    name: str
    kind: str
    contour: Contour
    height_mm: float = DEFAULT_HEIGHT_MM
    params: dict[str, float] = field(default_factory=dict)
    source: str = ""


#: Names a model may not have: ``unknown`` is the matcher's answer for no model, ``all`` the
#: nightly's every-object keyword.
RESERVED_NAMES = ("unknown", "all")
#: The longest model name (characters): a name is typed on command lines and shown in tables.
MAX_NAME_CHARS = 64
#: An object's height (mm): the simulator builds no prism of 4 mm or less (four times its hull
#: margin, ``sim.objects``), and no model may be taller than a built-in shape may be wide
#: (``shapes.MAX_SIZE_MM``).
HEIGHT_RANGE_MM = (5.0, 1000.0)


def check_name(name: str) -> str:
    """``name`` if a model may carry it, else an ``ObjectError`` saying why: one word, not a
    reserved answer or keyword, no comma (lists of names are comma-separated)."""
    if not name or any(c.isspace() for c in name):
        raise ObjectError(f"model name {name!r} must be a non-empty word without spaces")
    check_not_reserved(name)
    if "," in name:
        raise ObjectError(f"model name {name!r} may not contain a comma (lists of names are comma-separated)")
    if len(name) > MAX_NAME_CHARS:
        raise ObjectError(f"model name of {len(name)} characters; at most {MAX_NAME_CHARS}")
    return name


def check_not_reserved(name: str, what: str = "model name") -> str:
    """``name`` unless it is reserved (``RESERVED_NAMES``, any case): a trial's object named
    ``unknown`` could not be told from the matcher's answer, and broke ``harness report``."""
    if name.lower() in RESERVED_NAMES:
        raise ObjectError(f"{what} {name!r} is reserved (the matcher's answer or the nightly's keyword); "
                          "choose another")
    return name


def check_height(name: str, height_mm) -> float:
    """``height_mm`` as a float if it is a height an object can have, else an ``ObjectError``."""
    low, high = HEIGHT_RANGE_MM
    if not isinstance(height_mm, (int, float)) or isinstance(height_mm, bool) or not low <= height_mm <= high:
        raise ObjectError(f"model {name!r}: height must be {low:g}..{high:g} mm, got {height_mm!r}")
    return float(height_mm)


def model_from_spec(spec: dict, where: str = "model") -> ObjectModel:
    """Build a model from its file form: ``name``, ``kind``, ``params``, ``height_mm``, ``source``."""
    try:
        name, kind = str(spec["name"]), str(spec["kind"])
    except KeyError as missing:
        raise ObjectError(f"{where}: missing field {missing}") from None
    contour, params = build_shape(kind, spec.get("params", {}))
    height = float(spec.get("height_mm", DEFAULT_HEIGHT_MM))
    if not height > 0:
        raise ObjectError(f"{where}: height_mm must be positive")
    return ObjectModel(name, kind, contour, height, params, str(spec.get("source", "")))


def builtin_models(folder: Path = BUILTIN_DIR) -> dict[str, ObjectModel]:
    """The models shipped in ``objects_db/models`` (the Table II objects), by name."""
    models = {}
    for path in sorted(folder.glob("*.json")):
        try:
            spec = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise ObjectError(f"{path}: not valid JSON ({exc})") from None
        model = model_from_spec(spec, str(path))
        models[model.name] = model
    return models


def not_found(name: str, known: list[str]) -> ModelNotFound:
    """A ``ModelNotFound`` that lists the known names and suggests the nearest one."""
    close = difflib.get_close_matches(name, known, n=1, cutoff=0.5)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    listing = ", ".join(sorted(known)) or "none"
    return ModelNotFound(f"unknown object {name!r}{hint} (known: {listing})")


def find_builtin(name: str) -> ObjectModel:
    models = builtin_models()
    if name not in models:
        raise not_found(name, list(models))
    return models[name]
