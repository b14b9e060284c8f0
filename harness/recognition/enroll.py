"""Making a model to enrol: from a built-in shape family, a contour CSV, a mesh's cross-section,
or what a stored trial reconstructed.

Meshes (STL/OBJ/PLY, through trimesh) are taken to be in millimetres with the prism's axis
along z; the contour is their section at mid-height (or ``section_z_mm``), its one closed loop
(stray slivers aside). A reconstruction covers two stretches of the boundary only; the model made from it
is the convex hull of both (our choice: it is closed, and exactly what the fingers felt where
they felt it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from harness.errors import ObjectError
from harness.recognition.contour_file import read_contour_csv
from harness.recognition.models import DEFAULT_HEIGHT_MM, ObjectModel
from harness.recognition.shapes import build_shape, make_contour


def _height(height_mm: float | None, default: float = DEFAULT_HEIGHT_MM) -> float:
    """The prism height: the default when none is given; nan, inf, zero and negatives are refused
    (a height of 0 used to become 100 mm silently)."""
    if height_mm is None:
        return default
    if not (np.isfinite(height_mm) and height_mm > 0):
        raise ObjectError(f"height must be a positive number of mm, got {height_mm:g}")
    return float(height_mm)


def from_shape(name: str, kind: str, params: dict[str, float], height_mm: float | None = None) -> ObjectModel:
    contour, resolved = build_shape(kind, params)
    return ObjectModel(name, kind, contour, _height(height_mm), resolved, f"shape {kind}")


def from_contour_file(name: str, path: str | Path, height_mm: float | None = None) -> ObjectModel:
    return ObjectModel(name, "contour", read_contour_csv(path), _height(height_mm), {}, f"contour {path}")


def from_mesh(name: str, path: str | Path, section_z_mm: float | None = None, height_mm: float | None = None) -> ObjectModel:
    import trimesh

    path = Path(path)
    if not path.exists():
        raise ObjectError(f"{path}: no such file")
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as exc:  # trimesh raises many kinds for unreadable files
        raise ObjectError(f"{path}: not a readable mesh ({exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ObjectError(f"{path}: no triangles in the mesh")
    lo, hi = mesh.bounds[:, 2]
    z = (lo + hi) / 2 if section_z_mm is None else float(section_z_mm)
    section = mesh.section(plane_origin=[0, 0, z], plane_normal=[0, 0, 1])
    if section is None:
        raise ObjectError(f"{path}: the mesh has no cross-section at z = {z:g} mm (it spans {lo:g}..{hi:g} mm)")
    planar, _ = section.to_2D()
    polygons = [p for p in planar.polygons_full if p.area > 0]
    if not polygons:
        raise ObjectError(f"{path}: the section at z = {z:g} mm is not a closed outline")
    outline = _one_outline(polygons, f"{path}: the section at z = {z:g} mm")
    contour = make_contour(np.array(outline.exterior.coords), str(path))
    return ObjectModel(name, "mesh", contour, _height(height_mm, float(hi - lo)), {"section_z_mm": round(z, 4)},
                       f"mesh {path}")


#: A loop of a section smaller than this share of the largest one's area is a mesh's stray
#: sliver, not a second body.
STRAY_AREA_SHARE = 0.02


def _one_outline(polygons: list, where: str):
    """The section's one outline: its largest loop, when every other is a stray sliver. Two
    bodies (a mug's wall and handle, two parts side by side) are refused: the model would be one
    of them, and the fingers would hold both."""
    polygons = sorted(polygons, key=lambda p: p.area, reverse=True)
    bodies = [p for p in polygons if p.area >= STRAY_AREA_SHARE * polygons[0].area]
    if len(bodies) > 1:
        areas = ", ".join(f"{p.area:.0f}" for p in bodies[:4])
        raise ObjectError(f"{where} has {len(bodies)} separate outlines (areas {areas} mm^2); a grasped "
                          "prism has one: choose another --section-z or enrol one part's mesh")
    return polygons[0]


def from_reconstruction(name: str, trial_id: int, curves_mm: list[np.ndarray], method: str,
                        height_mm: float | None = None) -> ObjectModel:
    from scipy.spatial import ConvexHull

    points = np.vstack(curves_mm)
    if len(points) < 3:
        raise ObjectError(f"trial {trial_id} reconstructed too few points to make a model")
    hull = points[ConvexHull(points).vertices]
    contour = make_contour(hull, f"trial {trial_id}")
    return ObjectModel(name, "reconstructed", contour, _height(height_mm),
                       {"trial": trial_id, "method": method}, f"trial {trial_id} ({method})")
