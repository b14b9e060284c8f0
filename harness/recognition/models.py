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
