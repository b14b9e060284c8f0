"""The simulated prism: every zoo contour builds, its collision surface is the contour (corners
rounded by the hull margin), and its mass and inertia are the prism's, whatever its pieces."""

import numpy as np
import pybullet as pb
import pytest
import trimesh
from shapely.geometry import Point, Polygon

from harness.recognition.shapes import make_contour, resample_closed
from harness.recognition.zoo import load_zoo
from harness.sim import objects
from harness.sim.objects import ARRAY_PIECES, HULL_MARGIN, PlanarPose, SimObject, prism_geometry
from harness.sim.world import World
from harness.spec import TrialSpec

SPEC = TrialSpec()
ZOO = {model.name: model for model, _ in load_zoo()}
PROBE_M = 0.001  # radius of the sphere that feels the surface
POSE = PlanarPose(0.0, 0.3, 0.4)  # far from the hand


def _star(lobes: int = 12):
    """A contour of ``lobes`` smooth concave valleys: 40 convex pieces, more than one array takes."""
    t = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    r = 36 + 6 * np.cos(lobes * t)
    return make_contour(np.column_stack([r * np.cos(t), r * np.sin(t)]), "star")


def _geometry(contour, mass_kg: float = 0.2):
    return prism_geometry(contour, 100.0, mass_kg, SPEC.sim.contour_points)


@pytest.fixture
def world():
    w = World(SPEC.sim, SPEC.sensor)
    yield w
    w.close()


def test_every_zoo_contour_builds_and_only_the_concave_ones_are_cut():
    """Contour files hold 0.1 um: a convex shape read from one (all of the zoo's but the
    beans) is one hull, not dozens of slivers of its rounding dents."""
    pieces = {name: len(_geometry(model.contour).pieces) for name, model in ZOO.items()}
    assert {name for name, n in pieces.items() if n > 1} == {"bean-38", "bean-32-deep", "u-bean-35"}


def test_a_convex_contour_keeps_the_hull_it_had():
    """The shrunk ring is used as shapely gives it, so convex objects collide bit for bit as before."""
    contour = ZOO["cylinder"].contour
    coarse = resample_closed(contour.points / 1000.0, SPEC.sim.contour_points)
    ring = np.array(Polygon(coarse).buffer(-HULL_MARGIN, join_style="mitre").exterior.coords)[:-1]
    (piece,) = _geometry(contour).pieces
    assert np.array_equal(piece, ring)


def _surface_errors(world, geometry, obj) -> np.ndarray:
    """Measured minus expected distance (m) from probes 0.5 and 3 mm outside the middle of
    every facet to the body, the expected surface being the contour opened by the margin."""
    c = world.client
    coarse = resample_closed(geometry.contour_m, min(SPEC.sim.contour_points, len(geometry.contour_m)))
    opened = Polygon(coarse).buffer(-HULL_MARGIN, join_style="mitre").buffer(HULL_MARGIN, quad_segs=64)
    edge = np.roll(coarse, -1, axis=0) - coarse
    outward = np.column_stack([edge[:, 1], -edge[:, 0]]) / np.linalg.norm(edge, axis=1)[:, None]
    middle = coarse + edge / 2
    sphere = pb.createCollisionShape(pb.GEOM_SPHERE, radius=PROBE_M, physicsClientId=c)
    probe = pb.createMultiBody(0.0, sphere, basePosition=[1, 1, 1], physicsClientId=c)
    position, rotation = obj.world_pose()
    errors = []
    for p in np.vstack([middle + 0.0005 * outward, middle + 0.003 * outward]):
        expected = opened.exterior.distance(Point(p)) * (-1 if opened.contains(Point(p)) else 1) - PROBE_M
        at = position + rotation @ np.array([p[0], p[1], 0.0])
        pb.resetBasePositionAndOrientation(probe, at.tolist(), [0, 0, 0, 1], physicsClientId=c)
        found = pb.getClosestPoints(obj.body, probe, 0.02, physicsClientId=c)
        errors.append(min(f[8] for f in found) - expected if found else np.inf)
    pb.removeBody(probe, physicsClientId=c)
    return np.array(errors)


@pytest.mark.parametrize("name", ["mesh-503", "mesh-889", "octa-42-f12", "object-1", "bean-32-deep"])
def test_the_collision_surface_is_the_contour(world, name):
    """mesh-503 lost up to 17 mm when each piece was shrunk on its own; mesh-889 and
    octa-42-f12 were refused; bean-32-deep is truly concave."""
    geometry = _geometry(ZOO[name].contour)
    obj = SimObject(world, geometry, POSE, 0.0, 1.0)
    # GJK's own error, as on the cylinder: up to 51 um on octa-42-f12 at 320 hull points
    assert np.abs(_surface_errors(world, geometry, obj)).max() < 6e-5


def test_a_contour_of_more_pieces_than_one_array_takes_is_one_rigid_link(world):
    geometry = _geometry(_star())
    assert len(geometry.pieces) > ARRAY_PIECES
    obj = SimObject(world, geometry, POSE, 0.2, 0.8)
    c = world.client
    assert pb.getNumJoints(obj.body, physicsClientId=c) == 0  # contacts with the hand all name link -1
    assert len(pb.getCollisionShapeData(obj.body, -1, physicsClientId=c)) == len(geometry.pieces)
    mass, friction, inertia = pb.getDynamicsInfo(obj.body, -1, physicsClientId=c)[:3]
    assert (mass, friction) == (0.2, 0.8)
    assert np.array_equal(inertia, geometry.inertia_diagonal)
    pose = obj.pose()
    assert (pose.x, pose.z, pose.theta) == pytest.approx((POSE.x, POSE.z, POSE.theta), abs=1e-9)
    assert np.abs(_surface_errors(world, geometry, obj)).max() < 5e-5


def test_the_inertia_is_the_exact_prisms_about_its_centroid():
    """Checked against trimesh's integration of the exact mesh, in the body (principal) frame."""
    geometry = _geometry(_star(), mass_kg=0.2)
    mesh = trimesh.Trimesh(geometry.mesh_vertices, geometry.mesh_faces)
    mesh.density = 0.2 / mesh.volume
    turn = objects._rot_z(geometry.principal_angle)
    tensor = turn.T @ mesh.moment_inertia @ turn  # moment_inertia is about the centre of mass
    assert mesh.center_mass == pytest.approx([0, 0, 0], abs=1e-9)
    assert np.diag(tensor) == pytest.approx(geometry.inertia_diagonal, rel=1e-9)
    assert np.abs(tensor - np.diag(np.diag(tensor))).max() < 1e-12


def test_the_urdf_body_falls_the_same_way_twice_and_stays_put_at_mass_0():
    """Two worlds, the same steps: the URDF-built body moves bit for bit alike, and mass 0 stays put."""
    ends = []
    for mass in (0.2, 0.2, 0.0):
        w = World(SPEC.sim, SPEC.sensor)
        w.set_gravity(True)
        obj = SimObject(w, _geometry(_star()), POSE, mass, 1.0)
        w.step(60)
        ends.append(pb.getBasePositionAndOrientation(obj.body, physicsClientId=w.client))
        w.close()
    assert ends[0] == ends[1]
    assert ends[0][0] != ends[2][0]
    assert ends[2][0] == pytest.approx(PlanarPose.to_world(POSE)[0], abs=1e-12)
