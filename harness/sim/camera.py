"""Where to look at a grasp from: one camera for the GUI, replays and videos.

PyBullet's GUI starts 5 m from the origin with its side panels open, where the 15 cm hand is a
few pixels next to three empty camera previews. Every view of a trial looks instead at the
middle of the two facing fingers, a little above their tips' reach, nearly along the object's
axis (so the contour rolling between the pads reads as in the paper's figures), tilted enough
to show the fingers' depth. Videos and replays are rendered with PyBullet's TinyRenderer,
which needs no display and no OpenGL, so they work headless (CI, a server, a test).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from harness import sdh2

#: What the camera looks at (grasp frame, m): mid-way between fingers 0 and 2, half-way up from
#: the palm to the contacts (P1, P2 are about 0.13 m above the proximal joints), so that the palm,
#: both fingers and the object all fit the picture.
GRASP_POINT = (sdh2.BASE_SEPARATION / 2, 0.0, 0.075)
#: The panels a trial never uses: the GUI's side bar and its three buffer previews.
HIDDEN_PANELS = ("COV_ENABLE_GUI", "COV_ENABLE_RGB_BUFFER_PREVIEW", "COV_ENABLE_DEPTH_BUFFER_PREVIEW",
                 "COV_ENABLE_SEGMENTATION_MARK_PREVIEW")


@dataclass(frozen=True)
class CameraSpec:
    """A camera aimed at ``target`` (palm frame, m); PyBullet's yaw/pitch convention, z up."""

    target: tuple[float, float, float] = tuple(float(v) for v in sdh2.palm_from_grasp(np.array(GRASP_POINT)))
    distance_m: float = 0.32
    yaw_deg: float = 95.0  # nearly along the object's axis (the palm's x), from finger 2's side
    pitch_deg: float = -12.0
    fov_deg: float = 45.0
    width: int = 640
    height: int = 480
    near_m: float = 0.02
    far_m: float = 2.0
    #: The GUI's own projection is wider than ``fov_deg``: closer, the hand fills its window alike.
    gui_distance_m: float = 0.2

    def view_matrix(self) -> list[float]:
        return pb.computeViewMatrixFromYawPitchRoll(list(self.target), self.distance_m, self.yaw_deg, self.pitch_deg,
                                                    0.0, 2)

    def projection_matrix(self) -> list[float]:
        return pb.computeProjectionMatrixFOV(self.fov_deg, self.width / self.height, self.near_m, self.far_m)


GRASP_CAMERA = CameraSpec()


def frame_gui(client: int, camera: CameraSpec = GRASP_CAMERA) -> None:
    """Aim the GUI's camera at the grasp and hide the panels nothing is drawn in."""
    for flag in HIDDEN_PANELS:
        pb.configureDebugVisualizer(getattr(pb, flag), 0, physicsClientId=client)
    pb.resetDebugVisualizerCamera(camera.gui_distance_m, camera.yaw_deg, camera.pitch_deg, list(camera.target),
                                  physicsClientId=client)


def render(client: int, camera: CameraSpec = GRASP_CAMERA) -> np.ndarray:
    """One RGB picture (height, width, 3; uint8) of the client's world, by the TinyRenderer
    (software: the same picture with or without a display)."""
    _, _, rgba, _, _ = pb.getCameraImage(camera.width, camera.height, camera.view_matrix(),
                                         camera.projection_matrix(), shadow=0, lightDirection=[0.4, -0.6, 1.0],
                                         renderer=pb.ER_TINY_RENDERER, physicsClientId=client)
    return np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)[:, :, :3]


def keep_open(client: int, poll_s: float = 0.1) -> None:
    """Block until the user closes the GUI window (or presses Ctrl-C): the last pose stays on
    screen to be looked at from every side."""
    try:
        while pb.isConnected(physicsClientId=client):
            time.sleep(poll_s)
    except KeyboardInterrupt:
        pass
