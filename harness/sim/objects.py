"""A contour extruded to a free prism in the PyBullet world, and its ray-only twin.

Two bodies stand for one object:

* the **dynamic body**, a compound of convex prisms (exact convex pieces of the contour, see
  ``decompose``), resampled to ``SimSpec.contour_points`` (the facets deviate from a 40 mm
  circle by under 0.1 mm, and narrow-phase cost grows with the vertex count). Bullet inflates
  convex hulls by their collision margin, so the contour is shrunk by that margin before it is
  cut: the surface that collides is the contour itself, with convex corners rounded by 1 mm (a
  piece shrunk on its own would lose its cut faces too, and a sliver of a piece would vanish).
  Contour files hold 0.1 um, so a convex contour read from one has dents of that depth that
  would cut it into dozens of slivers; ``SIMPLIFY_M`` smooths them away first. PyBullet's
  ``createCollisionShapeArray`` takes at most 16 shapes, so a contour of more pieces is loaded
  as a one-link URDF listing them all: the URDF importer builds the same compound without that
  limit, and the object stays one rigid link (its contacts, filter and pose read as before).
* the **ray proxy**, an exact triangle mesh of the prism (trimesh) in the world's separate ray
  client. Before a tactile frame it is put at the body's pose, and the rays hit it alone: ray
  casts against a mesh cost under 1 us, against a 256-vertex hull 20 us (``sim-notes.md``
  asks for 1,000 frames per second).

Object frame: the contour's x, y (mm in the contour, m here), extrusion along z. In the world
the object's x, y span the grasp plane (grasp x, grasp z) and its z lies along the palm's x.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pybullet as pb
import trimesh
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from harness import sdh2
from harness.errors import ObjectError
from harness.recognition.shapes import Contour, resample_closed
from harness.sim.decompose import convex_pieces, is_convex
from harness.sim.world import OBJECT_GROUP, World

HULL_MARGIN = 0.001
#: Deviation allowed (m) to drop a contour's dents before cutting it: ten times what a contour
#: file holds, 1/90 of the facets' depth, so the surface moves by at most 1 um.
SIMPLIFY_M = 1e-6
ARRAY_PIECES = 16  # PyBullet's limit on shapes in one createCollisionShapeArray


@dataclass(frozen=True)
class PlanarPose:
    """An object pose in the grasp plane: contour point p maps to (x, z) + R(theta) p."""

    x: float
    z: float
    theta: float
    tilt: float = 0.0  # out-of-plane angle of the extrusion axis (rad), 0 when in plane

    def to_world(self) -> tuple[np.ndarray, np.ndarray]:
        """Palm-frame position and rotation matrix of the object frame."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        in_grasp = np.array([[c, -s, 0.0], [0.0, 0.0, -1.0], [s, c, 0.0]])  # columns: object x, y, z
        rotation = sdh2.GRASP_AXES @ in_grasp
        position = sdh2.palm_from_grasp(np.array([self.x, 0.0, self.z]))
        return position, rotation

    @staticmethod
    def from_world(position: np.ndarray, rotation: np.ndarray) -> "PlanarPose":
        in_grasp = sdh2.GRASP_AXES.T @ rotation
        g = sdh2.grasp_from_palm(position)
        theta = float(np.arctan2(in_grasp[2, 0], in_grasp[0, 0]))
        tilt = float(np.arccos(np.clip(-in_grasp[1, 2], -1.0, 1.0)))
        return PlanarPose(float(g[0]), float(g[2]), theta, tilt)

    def transform(self, points_m: np.ndarray) -> np.ndarray:
        """Grasp-plane positions of object-frame points (m)."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        return np.asarray(points_m) @ np.array([[c, s], [-s, c]]) + np.array([self.x, self.z])


@dataclass(frozen=True)
class PrismGeometry:
    """What the simulator builds from a contour: convex pieces, the exact mesh, inertia."""

    contour_m: np.ndarray
    height_m: float
    pieces: tuple[np.ndarray, ...]
    mesh_vertices: np.ndarray
    mesh_faces: np.ndarray
    inertia_diagonal: np.ndarray
    principal_angle: float


def prism_geometry(contour: Contour, height_mm: float, mass_kg: float, hull_points: int) -> PrismGeometry:
    """Convex pieces, exact mesh and inertia of a contour extruded to ``height_mm``."""
    return _prism_geometry(contour.points.tobytes(), len(contour.points), float(height_mm), float(mass_kg), int(hull_points))


@lru_cache(maxsize=64)
def _prism_geometry(buf: bytes, n: int, height_mm: float, mass_kg: float, hull_points: int) -> PrismGeometry:
    contour_m = np.frombuffer(buf, dtype=float).reshape(n, 2) / 1000.0
    height = height_mm / 1000.0
    if height <= 4 * HULL_MARGIN:
        raise ObjectError(f"object height {height_mm:g} mm is too small to simulate")
    coarse = resample_closed(contour_m, min(hull_points, n))
    pieces = _shrunk_pieces(coarse)
    if not pieces:
        raise ObjectError("object is too thin to simulate (thinner than 2 mm)")
    mesh = trimesh.creation.extrude_polygon(Polygon(contour_m), height)
    vertices = np.asarray(mesh.vertices) - [0.0, 0.0, height / 2]
    inertia, angle = _prism_inertia(contour_m, height, mass_kg)
    return PrismGeometry(contour_m, height, tuple(pieces), vertices, np.asarray(mesh.faces), inertia, angle)


def _shrunk_pieces(coarse: np.ndarray) -> list[np.ndarray]:
    """Convex pieces of the contour shrunk by ``HULL_MARGIN``: inflated by Bullet's margin
    their union is the contour with convex corners rounded (a part thinner than twice the
    margin is lost, as a neck thinner than that splits the shrunk contour in two)."""
    shrunk = Polygon(coarse).buffer(-HULL_MARGIN, join_style="mitre")
    pieces = []
    for part in getattr(shrunk, "geoms", [shrunk]):
        if part.is_empty or part.area <= 0:
            continue
        ring = np.array(part.exterior.coords)[:-1]
        if is_convex(ring if part.exterior.is_ccw else ring[::-1]):
            pieces.append(ring)  # as shapely gives it: a convex object keeps the hull it always had
            continue
        simple = orient(part.simplify(SIMPLIFY_M, preserve_topology=True), sign=1.0)
        pieces.extend(convex_pieces(np.array(simple.exterior.coords)[:-1]))
    return pieces


def _prism_inertia(points: np.ndarray, height: float, mass: float) -> tuple[np.ndarray, float]:
    """Principal moments of a uniform prism about its centroid and the in-plane principal angle."""
    x, y = points[:, 0], points[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2
    ixx = (cross * (y * y + y * yn + yn * yn)).sum() / 12  # integral of y^2
    iyy = (cross * (x * x + x * xn + xn * xn)).sum() / 12  # integral of x^2
    ixy = (cross * (x * yn + 2 * x * y + 2 * xn * yn + xn * y)).sum() / 24
    density = mass / area
    angle = 0.5 * np.arctan2(-2 * ixy, iyy - ixx)
    c, s = np.cos(angle), np.sin(angle)
    # second moments along the principal in-plane axes u (angle) and v (angle + 90 deg)
    uu = c * c * iyy + s * s * ixx + 2 * s * c * ixy
    vv = s * s * iyy + c * c * ixx - 2 * s * c * ixy
    h2 = height * height / 12
    diagonal = np.array([density * vv + mass * h2, density * uu + mass * h2, density * (uu + vv)])
    return diagonal, float(angle)


class SimObject:
    """The dynamic prism and its ray proxy in a ``World``."""

    def __init__(self, world: World, geometry: PrismGeometry, pose: PlanarPose, mass_kg: float, friction: float):
        self.world = world
        self.geometry = geometry
        c = world.client
        position, rotation = pose.to_world()
        # The body frame is the principal frame (object frame turned by principal_angle about its
        # z), so the inertia is diagonal in it; the collision vertices are given in that frame.
        self._principal = _rot_z(geometry.principal_angle)
        self.body = _dynamic_body(c, [self._piece_vertices(p) for p in geometry.pieces], mass_kg,
                                  position, _quaternion(rotation @ self._principal))
        pb.changeDynamics(self.body, -1, lateralFriction=friction, localInertiaDiagonal=geometry.inertia_diagonal.tolist(),
                          linearDamping=0.0, angularDamping=0.0, physicsClientId=c)
        pb.setCollisionFilterGroupMask(self.body, -1, OBJECT_GROUP, 0xFF, physicsClientId=c)
        r = world.ray_client
        proxy_shape = pb.createCollisionShape(
            pb.GEOM_MESH, vertices=geometry.mesh_vertices.tolist(), indices=geometry.mesh_faces.ravel().tolist(),
            flags=pb.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=r)
        # Static: it only has to be where the rays look; a reset moves its broad-phase bounds too.
        self.proxy = pb.createMultiBody(0.0, proxy_shape, basePosition=position.tolist(),
                                        baseOrientation=_quaternion(rotation), physicsClientId=r)

    def _piece_vertices(self, piece: np.ndarray) -> np.ndarray:
        """The two end rings of a convex piece (object frame turned into the principal frame)."""
        h = self.geometry.height_m / 2 - HULL_MARGIN
        rings = [np.column_stack([piece, np.full(len(piece), -h)]), np.column_stack([piece, np.full(len(piece), h)])]
        return np.vstack(rings) @ _rot_z(self.geometry.principal_angle)

    def hold(self, max_force_n: float) -> int:
        """The experimenter's hand: a fixed constraint keeping the object where it is, up to
        ``max_force_n`` (so the fingers meet a held object, as in the paper's experiments)."""
        c = self.world.client
        position, q = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
        constraint = pb.createConstraint(self.body, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], position,
                                         childFrameOrientation=q, physicsClientId=c)
        pb.changeConstraint(constraint, maxForce=max_force_n, physicsClientId=c)
        return constraint

    def release(self, constraint: int) -> None:
        pb.removeConstraint(constraint, physicsClientId=self.world.client)

    def world_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Palm-frame position and rotation of the object frame (not the inertial frame)."""
        position, q = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.world.client)
        rotation = np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3) @ self._principal.T
        return np.array(position), rotation

    def pose(self) -> PlanarPose:
        return PlanarPose.from_world(*self.world_pose())

    def sync_proxy(self) -> None:
        """Put the ray proxy where the body is (called before every tactile frame)."""
        position, rotation = self.world_pose()
        pb.resetBasePositionAndOrientation(self.proxy, position.tolist(), _quaternion(rotation),
                                           physicsClientId=self.world.ray_client)

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = pb.getAABB(self.body, physicsClientId=self.world.client)
        return np.array(lo), np.array(hi)

    def remove(self) -> None:
        pb.removeBody(self.body, physicsClientId=self.world.client)
        pb.removeBody(self.proxy, physicsClientId=self.world.ray_client)


def _dynamic_body(client: int, pieces: list[np.ndarray], mass_kg: float, position: np.ndarray,
                  orientation: list[float]) -> int:
    """A one-link multibody of the convex pieces, at rest at ``position``, ``orientation``.
    Up to ``ARRAY_PIECES`` pieces it is built in memory; beyond, from a URDF (the only way to
    more shapes in one link). Either way the caller sets its inertia, friction and filter."""
    if len(pieces) <= ARRAY_PIECES:
        collision = _collision_shape(client, pieces)
        return pb.createMultiBody(mass_kg, collision, basePosition=position.tolist(), baseOrientation=orientation,
                                  physicsClientId=client)
    body = pb.loadURDF(str(_compound_urdf(pieces)), basePosition=position.tolist(), baseOrientation=orientation,
                       useFixedBase=mass_kg == 0.0, physicsClientId=client)
    if mass_kg > 0.0:  # the file's mass is a placeholder: the cache does not depend on the mass
        pb.changeDynamics(body, -1, mass=mass_kg, physicsClientId=client)
    return body


def _collision_shape(client: int, pieces: list[np.ndarray]) -> int:
    """One convex hull, or a compound of up to ``ARRAY_PIECES`` hulls. PyBullet builds a
    compound of meshes only from files, so the pieces are written once as OBJ files."""
    if len(pieces) == 1:
        return pb.createCollisionShape(pb.GEOM_MESH, vertices=pieces[0].tolist(), physicsClientId=client)
    names = _piece_files(pieces)
    return pb.createCollisionShapeArray([pb.GEOM_MESH] * len(pieces), fileNames=[str(n) for n in names],
                                        meshScales=[[1, 1, 1]] * len(pieces), physicsClientId=client)


def _compound_urdf(pieces: list[np.ndarray]) -> Path:
    """A URDF of one link whose collision shapes are the pieces' OBJ files (PyBullet reads
    the URDF's mesh of each as its convex hull, as ``createCollisionShapeArray`` does). Its
    link frame is its inertial frame, so the base pose is the body frame as for the array."""
    names = _piece_files(pieces)
    urdf = names[0].parent / "compound.urdf"
    if not urdf.exists():
        shapes = "".join(f'<collision><geometry><mesh filename="{n.name}"/></geometry></collision>' for n in names)
        text = (f'<robot name="object"><link name="object"><inertial><mass value="1"/>'
                f'<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>{shapes}</link></robot>\n')
        _write_atomic(urdf, lambda partial: partial.write_text(text))
    return urdf


def _piece_files(pieces: list[np.ndarray]) -> list[Path]:
    """The pieces' convex hulls as OBJ files in a cache folder named by their vertices."""
    digest = hashlib.sha256(b"".join(np.round(p, 9).tobytes() for p in pieces)).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / "harness-meshes" / digest
    names = [folder / f"piece{k}.obj" for k in range(len(pieces))]
    if not all(name.exists() for name in names):
        folder.mkdir(parents=True, exist_ok=True)
        for name, piece in zip(names, pieces):
            _write_atomic(name, lambda partial, piece=piece: trimesh.Trimesh(vertices=piece).convex_hull.export(
                partial, file_type="obj"))
    return names


def _write_atomic(path: Path, write) -> None:
    """``write(partial)`` then rename: parallel workers never read half a file."""
    partial = path.with_suffix(f".{os.getpid()}.tmp")
    write(partial)
    os.replace(partial, path)


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _quaternion(rotation: np.ndarray) -> list[float]:
    """(x, y, z, w) of a rotation matrix (Shepperd's method, robust near 180 deg)."""
    m = rotation
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    return [float(v) for v in q]
