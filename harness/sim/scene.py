"""A visual-only world for watching a trial: the hand put at given joint angles, the object put
at a given pose, nothing simulated.

Replays and videos are drawn here, never in a trial's physics world, for two reasons: drawing
must not be able to change a trial (same seed, same steps, bit for bit, with or without a
video), and a replay must not pretend to be physics. Here joints and the object are *placed*
(``resetJointState``, ``resetBasePositionAndOrientation``) and the simulation is never stepped;
the object is a shape to look at, with no collision and no mass, so nothing here moves it
except the pose it is given.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb
import trimesh
from scipy.spatial.transform import Rotation
from shapely.geometry import Polygon

from harness import sdh2
from harness.sim.camera import GRASP_CAMERA, CameraSpec, frame_gui, render
from harness.sim.objects import PlanarPose
from harness.sim.urdf_model import URDF_PATH
from harness.sim.world import _connect

OBJECT_RGBA = (0.85, 0.55, 0.2, 1.0)  # an orange the grey hand stands apart from
MARK_RGBA = (0.1, 0.1, 0.1, 1.0)
MARK_MM = (0.8, 3.0, 0.6)  # a radius mark on each end face: its length (share of the reach), width, depth


class Scene:
    """The hand and (optionally) an object's shape, posed from stored values."""

    def __init__(self, contour_mm: np.ndarray | None, height_mm: float = 100.0, gui: bool = False,
                 camera: CameraSpec = GRASP_CAMERA):
        self.camera = camera
        self.client = _connect(gui)
        self.gui = gui
        if gui:
            frame_gui(self.client, camera)
        self.hand = pb.loadURDF(str(URDF_PATH), useFixedBase=True, flags=pb.URDF_USE_IMPLICIT_CYLINDER,
                                physicsClientId=self.client)
        names = {pb.getJointInfo(self.hand, j, physicsClientId=self.client)[1].decode(): j
                 for j in range(pb.getNumJoints(self.hand, physicsClientId=self.client))}
        self.axis_joints = [names[name] for name in sdh2.URDF_JOINTS]
        self.mimic_joint = names[sdh2.MIMIC_JOINT]
        self.object = None if contour_mm is None or not len(contour_mm) else self._object(contour_mm, height_mm)
        self.marks = [] if self.object is None else self._marks(contour_mm, height_mm)

    def _object(self, contour_mm: np.ndarray, height_mm: float) -> int:
        mesh = trimesh.creation.extrude_polygon(Polygon(np.asarray(contour_mm) / 1000.0), height_mm / 1000.0)
        vertices = np.asarray(mesh.vertices) - [0.0, 0.0, height_mm / 2000.0]
        visual = pb.createVisualShape(pb.GEOM_MESH, vertices=vertices.tolist(), indices=mesh.faces.ravel().tolist(),
                                      normals=np.asarray(mesh.vertex_normals).tolist(), rgbaColor=list(OBJECT_RGBA),
                                      physicsClientId=self.client)
        return pb.createMultiBody(0.0, -1, visual, basePosition=[0, 0, -1], physicsClientId=self.client)

    def _marks(self, contour_mm: np.ndarray, height_mm: float) -> list[tuple[int, np.ndarray]]:
        """A dark radius on each end face, from the origin along the contour's x: a round object's
        rolling is visible only by such a mark. Returns (body, offset in the object frame)."""
        share, width, depth = MARK_MM
        length = share * float(np.max(np.asarray(contour_mm)[:, 0])) / 1000.0
        visual = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[length / 2, width / 2000.0, depth / 2000.0],
                                      rgbaColor=list(MARK_RGBA), physicsClientId=self.client)
        out = []
        for side in (-1.0, 1.0):
            body = pb.createMultiBody(0.0, -1, visual, basePosition=[0, 0, -1], physicsClientId=self.client)
            out.append((body, np.array([length / 2, 0.0, side * (height_mm / 2000.0 + depth / 2000.0)])))
        return out

    def pose(self, q_deg, true_pose: tuple[float, float, float] | None) -> None:
        """Put the joints at ``q_deg`` (SDH order) and the object at (x, z, theta) in the grasp
        frame; with no pose the object is hidden below the palm."""
        for joint, angle in zip(self.axis_joints, np.radians(np.asarray(q_deg, dtype=float))):
            pb.resetJointState(self.hand, joint, float(angle), physicsClientId=self.client)
        pb.resetJointState(self.hand, self.mimic_joint, float(np.radians(q_deg[0])), physicsClientId=self.client)
        if self.object is not None:
            self._place_object(true_pose)
        if self.gui:  # the window redraws on a physics step; ask for one frame instead of stepping
            pb.configureDebugVisualizer(pb.COV_ENABLE_SINGLE_STEP_RENDERING, 1, physicsClientId=self.client)

    def _place_object(self, true_pose) -> None:
        if true_pose is None:
            where, rotation = np.array([0.0, 0.0, -1.0]), np.eye(3)
        else:
            where, rotation = PlanarPose(*true_pose).to_world()
        quaternion = Rotation.from_matrix(rotation).as_quat().tolist()
        for body, offset in [(self.object, np.zeros(3)), *self.marks]:
            pb.resetBasePositionAndOrientation(body, (where + rotation @ offset).tolist(), quaternion,
                                               physicsClientId=self.client)

    def picture(self) -> np.ndarray:
        return render(self.client, self.camera)

    def close(self) -> None:
        if self.client is not None:
            try:
                pb.disconnect(physicsClientId=self.client)
            except pb.error:
                pass
            self.client = None

    def __enter__(self) -> "Scene":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
