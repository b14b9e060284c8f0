"""The shape zoo: a versioned set of contours to measure recognition on (issue 9).

Recognition was built around Table II and broke on shapes nobody here wrote, so its numbers are
taken on a wider set: our own families (circles, ellipses, object-1 eggs, rounded rectangles and
polygons with corner radii 2-12 mm, superellipses, concave beans) and cross-sections of the
``pybullet_data/random_urdfs`` meshes numbered 500-999 (000-499 and pybullet_data's named
objects are held out for acceptance, so they are never read here). It holds near-duplicates
(two ellipses 1.5 mm apart, a circle and a superellipse of the same width) and ``unknown``
shapes that are not enrolled but resemble enrolled ones, for the open-set test.

``python -m harness.recognition.zoo`` writes ``objects_db/zoo/zoo.json`` (the manifest: name,
where the shape comes from, enrolled or not) and one contour CSV per shape under
``objects_db/zoo/contours/``. The files are versioned; the generator is deterministic, so
running it again gives the same files.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from harness.errors import ObjectError
from harness.recognition.contour_file import read_contour_csv, write_contour_csv
from harness.recognition.models import DEFAULT_HEIGHT_MM, ObjectModel
from harness.recognition.shapes import build_shape, make_contour, resample_closed

ZOO_DIR = Path(__file__).resolve().parents[2] / "objects_db" / "zoo"
#: Meshes whose sections the zoo uses, all in 500-999, with the size across (mm) each is scaled to.
MESH_SECTIONS: tuple[tuple[int, float], ...] = (
    (503, 60.0), (517, 70.0), (528, 55.0), (541, 80.0), (569, 75.0), (583, 50.0), (597, 85.0),
    (612, 60.0), (634, 70.0), (651, 95.0), (678, 65.0), (731, 72.0), (798, 78.0),
    (823, 68.0), (857, 62.0), (889, 110.0), (944, 74.0), (976, 56.0),
)
#: Mesh sections kept out of the catalogue: unknowns among the meshes.
UNKNOWN_MESHES = (612, 857)
#: The check set: sections of meshes of the same range that none of the zoo's numbers were
#: measured or tuned on, with sizes drawn once (50-100 mm across, ``numpy`` seed 7). Whether what
#: the zoo says holds for shapes it has not seen (``python -m harness.zoo_bench build --check``).
#: Every fourth is left out of the catalogue: an unknown.
CHECK_MESHES: tuple[tuple[int, float], ...] = (
    (509, 81.0), (546, 95.0), (588, 89.0), (622, 61.0), (665, 65.0), (704, 94.0),
    (742, 50.0), (779, 91.0), (815, 90.0), (866, 73.0), (912, 65.0), (958, 64.0),
)
MESH_POINTS = 512


@dataclass(frozen=True)
class ZooShape:
    name: str
    kind: str  # a family of harness.recognition.shapes, or "mesh"
    params: dict
    enrolled: bool
    note: str = ""


def family_shapes() -> list[ZooShape]:
    """Our own families: Table II, sizes, corner radii, concave, near-duplicates and unknowns."""
    k = ZooShape
    enrolled = [
        k("cylinder", "cylinder", {"r": 40}, True, "Table II"),
        k("ellipse", "ellipse", {"a": 37, "b": 20}, True, "Table II"),
        k("object-1", "object-1", {"r1": 45, "r2": 20, "c": 40}, True, "Table II"),
        k("circle-15", "cylinder", {"r": 15}, True, "30 mm across"),
        k("circle-25", "cylinder", {"r": 25}, True),
        k("circle-30", "cylinder", {"r": 30}, True, "near-duplicate of super-30 (same width)"),
        k("super-30", "superellipse", {"a": 30, "b": 30, "n": 4}, True, "near-duplicate of circle-30"),
        k("ell-30-15", "ellipse", {"a": 30, "b": 15}, True),
        k("ell-28-20", "ellipse", {"a": 28, "b": 20}, True, "near-duplicate of ell-29.5-20"),
        k("ell-29.5-20", "ellipse", {"a": 29.5, "b": 20}, True, "near-duplicate of ell-28-20 (1.5 mm)"),
        k("ell-45-40", "ellipse", {"a": 45, "b": 40}, True),
        k("super-38-30", "superellipse", {"a": 38, "b": 30, "n": 4}, True),
        k("super-34-26-n3", "superellipse", {"a": 34, "b": 26, "n": 3}, True),
        k("egg-35-18", "object-1", {"r1": 35, "r2": 18, "c": 35}, True),
        k("rrect-70-45-r10", "rounded-rect", {"w": 70, "h": 45, "r": 10}, True),
        k("rrect-60-40-r4", "rounded-rect", {"w": 60, "h": 40, "r": 4}, True, "corner radius 4"),
        k("rrect-50-50-r12", "rounded-rect", {"w": 50, "h": 50, "r": 12}, True, "corner radius 12"),
        k("rrect-55-35-r2", "rounded-rect", {"w": 55, "h": 35, "r": 2}, True, "corner radius 2"),
        k("rrect-80-30-r8", "rounded-rect", {"w": 80, "h": 30, "r": 8}, True, "elongated"),
        k("tri-35-f8", "polygon", {"n": 3, "r": 35, "fillet": 8}, True, "triangle"),
        k("square-35-f5", "polygon", {"n": 4, "r": 35, "fillet": 5}, True),
        k("penta-38-f10", "polygon", {"n": 5, "r": 38, "fillet": 10}, True),
        k("hex-40-f6", "polygon", {"n": 6, "r": 40, "fillet": 6}, True),
        k("hex-30-f2", "polygon", {"n": 6, "r": 30, "fillet": 2}, True, "sharp corners"),
        k("octa-42-f12", "polygon", {"n": 8, "r": 42, "fillet": 12}, True),
        k("bean-38", "bean", {"r": 38, "dent": 0.18}, True, "concave"),
        k("bean-32-deep", "bean", {"r": 32, "dent": 0.3}, True, "concave"),
        k("bean-42-shallow", "bean", {"r": 42, "dent": 0.1}, True, "concave"),
    ]
    unknown = [
        k("u-circle-27", "cylinder", {"r": 27}, False, "between circle-25 and circle-30"),
        k("u-ell-33-22", "ellipse", {"a": 33, "b": 22}, False, "near ell-29.5-20"),
        k("u-rsquare-60-r6", "rounded-rect", {"w": 60, "h": 60, "r": 6}, False, "near rrect-50-50-r12"),
        k("u-hex-35-f4", "polygon", {"n": 6, "r": 35, "fillet": 4}, False, "between the hexagons"),
        k("u-bean-35", "bean", {"r": 35, "dent": 0.22}, False, "between the beans"),
        k("u-super-36-28-n3.5", "superellipse", {"a": 36, "b": 28, "n": 3.5}, False, "near super-38-30"),
        k("u-egg-40-22", "object-1", {"r1": 40, "r2": 22, "c": 38}, False, "near object-1 and egg-35-18"),
        k("u-penta-33-f6", "polygon", {"n": 5, "r": 33, "fillet": 6}, False, "near penta-38-f10"),
        k("u-rrect-64-42-r7", "rounded-rect", {"w": 64, "h": 42, "r": 7}, False, "between rrect-60-40 and 70-45"),
    ]
    return enrolled + unknown


def mesh_shapes() -> list[ZooShape]:
    return [ZooShape(f"mesh-{number}", "mesh", {"mesh": number, "across_mm": across}, number not in UNKNOWN_MESHES,
                     "random_urdfs section" + ("; unknown" if number in UNKNOWN_MESHES else ""))
            for number, across in MESH_SECTIONS]


def check_shapes() -> list[ZooShape]:
    """The check set (``CHECK_MESHES``); every fourth is an unknown, named ``u-check-NNN``."""
    return [ZooShape(f"{'' if k % 4 else 'u-'}check-{number}", "mesh", {"mesh": number, "across_mm": across},
                     k % 4 != 0, "zoo check set") for k, (number, across) in enumerate(CHECK_MESHES)]


def mesh_names(folder: Path = ZOO_DIR) -> frozenset[str]:
    """The names of the zoo's and the check set's mesh sections (for scores by source; a check
    mesh under either name, enrolled or not)."""
    manifest = json.loads((folder / "zoo.json").read_text())
    zoo = {e["name"] for e in manifest["shapes"] if e["kind"] == "mesh"}
    return frozenset(zoo | {p + s.name.removeprefix("u-") for s in check_shapes() for p in ("", "u-")})


def check_models() -> list[tuple[ObjectModel, bool]]:
    """The check set's models, each with whether it is enrolled. Generated from the meshes when
    asked for, not versioned: nothing is tuned on them, so nothing needs their exact points."""
    return [(ObjectModel(s.name, s.kind, make_contour(mesh_section(s.params["mesh"], s.params["across_mm"]), s.name),
                         DEFAULT_HEIGHT_MM, dict(s.params), s.note), s.enrolled) for s in check_shapes()]


def mesh_section(number: int, across_mm: float, folder: Path | None = None) -> np.ndarray:
    """A section through the middle of ``random_urdfs/NNN/NNN.obj`` (of the three axis-normal
    ones, the roundest), centred, scaled so its largest extent is ``across_mm``, resampled to
    ``MESH_POINTS`` points (mm)."""
    import trimesh

    if not 500 <= number <= 999:
        raise ObjectError(f"mesh {number}: the zoo uses random_urdfs 500-999 only (the rest is held out)")
    folder = folder or _random_urdfs()
    path = folder / f"{number:03d}" / f"{number:03d}.obj"
    mesh = trimesh.load(path, force="mesh")
    outline = max((_section(mesh, axis) for axis in range(3)), key=_roundness)
    if outline is None:
        raise ObjectError(f"{path}: no closed section through the middle")
    outline = outline - outline.mean(axis=0)
    extent = float(np.max(np.linalg.norm(outline[:, None] - outline[None], axis=-1)))
    return resample_closed(outline * (across_mm / extent), MESH_POINTS)


def _section(mesh, axis: int) -> np.ndarray | None:
    """The largest closed loop of the section through the mesh's middle, normal to ``axis``."""
    section = mesh.section(plane_origin=mesh.bounds.mean(axis=0), plane_normal=np.eye(3)[axis])
    if section is None:
        return None
    planar, _ = section.to_2D()
    polygons = [p for p in planar.polygons_full if p.area > 0]
    return np.array(max(polygons, key=lambda p: p.area).exterior.coords)[:-1] if polygons else None


def _roundness(outline: np.ndarray | None) -> float:
    """Narrowest caliper width over the largest extent: the blobs are cut the way they are
    roundest, since a prism of a 60 x 12 mm section is a plate the two fingers cannot roll."""
    from scipy.spatial import ConvexHull

    if outline is None:
        return -1.0
    hull = outline[ConvexHull(outline).vertices]
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.stack([-edges[:, 1], edges[:, 0]], -1) / np.linalg.norm(edges, axis=1)[:, None]
    spans = hull @ normals.T
    extent = np.max(np.linalg.norm(hull[:, None] - hull[None], axis=-1))
    return float((spans.max(axis=0) - spans.min(axis=0)).min() / extent)


def _random_urdfs() -> Path:
    import pybullet_data

    return Path(pybullet_data.getDataPath()) / "random_urdfs"


def contour_of(shape: ZooShape) -> np.ndarray:
    if shape.kind == "mesh":
        points = mesh_section(int(shape.params["mesh"]), float(shape.params["across_mm"]))
        return make_contour(points, shape.name).points
    return build_shape(shape.kind, shape.params)[0].points


def write_zoo(folder: Path = ZOO_DIR) -> list[dict]:
    """Generate every shape's contour and the manifest; returns the manifest's entries."""
    (folder / "contours").mkdir(parents=True, exist_ok=True)
    entries = []
    for shape in family_shapes() + mesh_shapes():
        points = contour_of(shape)
        write_contour_csv(folder / "contours" / f"{shape.name}.csv", np.round(points, 4))
        span = np.ptp(points, axis=0)
        entries.append({"name": shape.name, "kind": shape.kind, "params": shape.params, "enrolled": shape.enrolled,
                        "note": shape.note, "extent_mm": [round(float(v), 1) for v in span],
                        "contour": f"contours/{shape.name}.csv"})
    (folder / "zoo.json").write_text(json.dumps({"version": 1, "shapes": entries}, indent=1) + "\n")
    return entries


def load_zoo(folder: Path = ZOO_DIR) -> list[tuple[ObjectModel, bool]]:
    """The zoo's models from the versioned files, each with whether it is enrolled."""
    manifest = json.loads((folder / "zoo.json").read_text())
    out = []
    for entry in manifest["shapes"]:
        contour = read_contour_csv(folder / entry["contour"])
        model = ObjectModel(entry["name"], entry["kind"], contour, DEFAULT_HEIGHT_MM, dict(entry["params"]),
                            f"zoo {entry['contour']}")
        out.append((model, bool(entry["enrolled"])))
    return out


if __name__ == "__main__":
    for e in write_zoo():
        print(f"{e['name']:24s} {'enrolled' if e['enrolled'] else 'UNKNOWN ':9s} {e['extent_mm']}")
