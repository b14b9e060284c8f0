"""The export's frames of reference, as Foxglove's 3D panel links them.

``sdh_palm_link`` (the URDF's base) -> ``grasp`` (finger 0's proximal joint, x towards finger 2,
z up: the plane every stored point lies in, as (x, z)) -> ``object_true`` (the simulator's pose
of the contour's frame), ``object_estimate`` (the rolling estimator's: origin and rotation alpha)
and ``object_start`` (the object frame of the paper's Fig. 3: f1's first contact, the grasp
frame's axes; the reconstruction's frame). An object frame's x, y span the grasp plane and its z
is the prism's axis, as in ``harness.sim.objects.PlanarPose``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from harness import sdh2

PALM, GRASP = "sdh_palm_link", "grasp"
OBJECT_TRUE, OBJECT_ESTIMATE, OBJECT_START = "object_true", "object_estimate", "object_start"


def planar_rotation(theta: float) -> np.ndarray:
    """Grasp-frame rotation of an object frame turned by ``theta`` in the grasp plane."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [0.0, 0.0, -1.0], [s, c, 0.0]])  # columns: object x, y, z


def in_grasp(xz) -> np.ndarray:
    """A grasp-plane point (x, z) as a 3D grasp-frame point."""
    return np.array([float(xz[0]), 0.0, float(xz[1])])


def pose(translation: np.ndarray, rotation: np.ndarray) -> dict:
    """Foxglove's Pose (position, orientation quaternion) of a frame."""
    qx, qy, qz, qw = Rotation.from_matrix(rotation).as_quat()
    x, y, z = (float(v) for v in translation)
    return {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": float(qx), "y": float(qy), "z": float(qz),
                                                                  "w": float(qw)}}


def planar_pose(xz, theta: float) -> dict:
    return pose(in_grasp(xz), planar_rotation(theta))


def palm_to_grasp() -> dict:
    return pose(sdh2.GRASP_ORIGIN, sdh2.GRASP_AXES)
