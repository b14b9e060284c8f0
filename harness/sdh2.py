"""Facts about the Schunk Dexterous Hand SDH2, in one place.

Everything here comes from ``shared/sdh2-facts.md`` (SCHUNK's SDHLibrary and the ROS
``schunk_description`` package). The simulator's URDF, the kinematics, the limit checks and the
real-hand client all read these numbers, so a correction is made once.

Units: lengths in metres, angles in degrees (the SDH protocol speaks degrees), masses in kg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Number of actuated axes, in SDH order.
N_AXES = 7

#: SDH axis -> meaning. Axis 0 turns fingers 0 and 2 (coupled, opposite ways).
AXIS_NAMES = (
    "knuckle",
    "finger0_proximal",
    "finger0_distal",
    "thumb_proximal",
    "thumb_distal",
    "finger2_proximal",
    "finger2_distal",
)

#: SDH axis -> ROS joint name (``sdh_finger_21_joint`` mimics the knuckle and has no axis).
URDF_JOINTS = (
    "sdh_knuckle_joint",
    "sdh_finger_22_joint",
    "sdh_finger_23_joint",
    "sdh_thumb_2_joint",
    "sdh_thumb_3_joint",
    "sdh_finger_12_joint",
    "sdh_finger_13_joint",
)
MIMIC_JOINT = "sdh_finger_21_joint"

#: Joint limits in degrees, SDH order.
MIN_DEG = np.array([0.0, -90.0, -90.0, -90.0, -90.0, -90.0, -90.0])
MAX_DEG = np.array([90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0])

#: Default velocity limits (deg/s) until the hand reports ``vlim``; default accelerations (deg/s^2).
VLIM_DEG_S = np.array([80.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0])
ALIM_DEG_S2 = np.array([5000.0, 400.0, 1500.0, 400.0, 1500.0, 400.0, 1500.0])
DEFAULT_VELOCITY_DEG_S = 40.0
MAX_CURRENT_A = 1.0

#: Smallest move the real hand performs reliably (deg).
MIN_RELIABLE_MOVE_DEG = 0.1

#: Link lengths: proximal joint to distal joint, distal joint to fingertip.
L1 = 0.0865
L2 = 0.0685

#: ROS URDF joint origins (palm frame, metres).
KNUCKLE_XYZ = (0.01905, 0.033, 0.0745)
FINGER21_XYZ = (0.01905, -0.033, 0.0745)
THUMB1_XYZ = (-0.03811, 0.0, 0.0745)
KNUCKLE_TO_PROXIMAL = 0.0165

#: Height of the proximal joints above the palm origin.
BASE_Z = KNUCKLE_XYZ[2] + KNUCKLE_TO_PROXIMAL
#: Distance between the proximal joints of fingers 0 and 2 (the two facing fingers).
BASE_SEPARATION = KNUCKLE_XYZ[1] - FINGER21_XYZ[1]

#: Masses (kg) and the palm's centre of mass height.
MASS_PALM = 1.0288
PALM_COM_Z = 0.0386
MASS_KNUCKLE = 0.047
MASS_PROXIMAL = 0.167
MASS_DISTAL = 0.0929

#: Finger cross-section used by the model: half thickness (pad surface to finger centre line)
#: and width. The SDH2's fingers are about 30 mm wide; the tip is rounded with the half thickness
#: as radius, so the fingertip frame (at L2 on the centre line) is the tip's extreme point.
HALF_THICKNESS = 0.012
FINGER_WIDTH = 0.030
TIP_RADIUS = HALF_THICKNESS

#: Joint torque limits (N m) used by the simulator's position servos; the real hand limits current.
TORQUE_PROXIMAL = 2.0
TORQUE_DISTAL = 1.4
TORQUE_KNUCKLE = 2.0


@dataclass(frozen=True)
class Finger:
    """One of the two facing fingers in the grasp plane.

    ``side`` is +1 when closing moves the finger towards +x of the grasp frame, -1 otherwise.
    """

    index: int
    proximal_axis: int
    distal_axis: int
    base_x: float
    side: float
    urdf_proximal_link: str
    urdf_distal_link: str
    urdf_tip_link: str


#: The paper's f1 is SDH finger 0; f2 is finger 2. The grasp frame has its origin at finger 0's
#: proximal joint, x towards finger 2 and z up (palm +z); see ``harness.kinematics``.
FINGER0 = Finger(0, 1, 2, 0.0, +1.0, "sdh_finger_22_link", "sdh_finger_23_link", "sdh_finger_23_tip_link")
FINGER2 = Finger(2, 5, 6, BASE_SEPARATION, -1.0, "sdh_finger_12_link", "sdh_finger_13_link", "sdh_finger_13_tip_link")
THUMB_TIP_LINK = "sdh_thumb_3_tip_link"
THUMB_PROXIMAL_LINK = "sdh_thumb_2_link"
THUMB_DISTAL_LINK = "sdh_thumb_3_link"

#: Origin of the grasp frame in the palm frame and its axes (columns: x, y, z of the grasp frame).
GRASP_ORIGIN = np.array([FINGER21_XYZ[0], FINGER21_XYZ[1], BASE_Z])
GRASP_AXES = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def palm_from_grasp(points: np.ndarray) -> np.ndarray:
    """Map (..., 3) points from the grasp frame (finger 0's base) into the palm frame."""
    return np.asarray(points) @ GRASP_AXES.T + GRASP_ORIGIN


def grasp_from_palm(points: np.ndarray) -> np.ndarray:
    """Map (..., 3) points from the palm frame into the grasp frame."""
    return (np.asarray(points) - GRASP_ORIGIN) @ GRASP_AXES
