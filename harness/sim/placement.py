"""Where the simulated researcher holds the object before the fingers close (Algorithm 1, line 3).

The paper's experimenter holds the object between fingers 0 and 2 and the hand closes on it.
The simulator plays that experimenter: it knows the object, so it picks a pose and a finger
preshape that make the grasp a *cradle*, the configuration ``sim-notes.md`` found to work: each
rounded fingertip touches the object a few degrees below the point where the object is widest
(``cradle_deg``), near the middle of the tip's tactile rows (``tip_contact_deg``). The fingers
then start ``open_deg`` wider on every joint, and closing finds the contact by touch.

The hand itself never sees this plan: the controller learns the contacts from the pads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

from harness import kinematics, sdh2
from harness.errors import ObjectError
from harness.hand import THUMB_PARKED_DEG, TWO_FINGER_KNUCKLE_DEG
from harness.sim.objects import PlanarPose
from harness.spec import PlacementSpec


@dataclass(frozen=True)
class Placement:
    pose: PlanarPose
    preshape_deg: np.ndarray  # (7,) SDH angles the fingers start from
    touch_deg: np.ndarray  # (7,) where the plan expects first contact


def plan_placement(contour_m: np.ndarray, theta: float, spec: PlacementSpec, height_offset: float = 0.0,
                   distal_ratio: float = -1.0) -> Placement:
    """Object pose and finger preshape for the contour (object frame, m) turned by ``theta``.

    The preshape lies ``open_deg`` back along the grasp's closing direction (proximal joints
    by 1, distal joints by ``distal_ratio``), so closing retraces the planned approach.
    """
    pts = contour_m @ _rotation(theta).T
    gamma = np.radians(spec.cradle_deg)
    d0 = np.array([-np.cos(gamma), -np.sin(gamma)])  # outward normal where finger 0 touches
    d2 = np.array([np.cos(gamma), -np.sin(gamma)])
    s0, s2 = pts[np.argmax(pts @ d0)], pts[np.argmax(pts @ d2)]
    x = sdh2.BASE_SEPARATION / 2 - (s0[0] + s2[0]) / 2
    target_psi = np.radians(spec.tip_contact_deg)

    def solve(z: float):
        centre = np.array([x, z])
        out = []
        for finger, s, d in ((sdh2.FINGER0, s0, d0), (sdh2.FINGER2, s2, d2)):
            tip_centre = centre + s + sdh2.TIP_RADIUS * d
            q = kinematics.solve_point_ik(finger, np.array([0.0, sdh2.L2 - sdh2.TIP_RADIUS]), tip_centre, (-0.6, 1.2))
            if q is None:
                return None
            out.append(q)
        return out

    def mean_psi(z: float) -> float | None:
        q = solve(z)
        if q is None:
            return None
        return gamma + 0.5 * ((q[0][0] + q[0][1]) + (q[1][0] + q[1][1]))

    z_lo, z_hi = _bracket(mean_psi, target_psi)
    for _ in range(60):
        z_mid = 0.5 * (z_lo + z_hi)
        if mean_psi(z_mid) > target_psi:
            z_lo = z_mid  # contact too far round the tip: lift the object
        else:
            z_hi = z_mid
    z = 0.5 * (z_lo + z_hi) + height_offset
    solution = solve(z)
    if solution is None:
        raise ObjectError("the object cannot be placed between the fingers at that height")
    touch = _sdh_angles(solution)
    for finger in (sdh2.FINGER0, sdh2.FINGER2):
        t1, t2 = np.radians(touch[finger.proximal_axis]), np.radians(touch[finger.distal_axis])
        if not kinematics.within_limits(finger, t1, t2, margin_deg=spec.open_deg + 1.0):
            raise ObjectError("the object is too large or too small for a two-finger grasp")
    pose = PlanarPose(float(x), float(z), float(theta))
    _check_clearance(pose, contour_m, touch)
    preshape = touch.copy()
    preshape[[1, 5]] -= spec.open_deg
    preshape[[2, 6]] -= spec.open_deg * distal_ratio
    return Placement(pose, preshape, touch)


def _bracket(f, target: float) -> tuple[float, float]:
    """Heights (grasp z) between which ``f`` crosses ``target`` (f falls as z rises)."""
    zs = np.linspace(0.04, 0.24, 81)
    values = [f(z) for z in zs]
    for k in range(len(zs) - 1):
        a, b = values[k], values[k + 1]
        if a is not None and b is not None and a >= target >= b:
            return float(zs[k]), float(zs[k + 1])
    raise ObjectError("no placement puts the fingertips on the object: is it larger than the hand's opening?")


def _sdh_angles(solution) -> np.ndarray:
    (a1, a2), (b1, b2) = solution
    q = np.array([TWO_FINGER_KNUCKLE_DEG, 0.0, 0.0, *THUMB_PARKED_DEG, 0.0, 0.0])
    q[[1, 2, 5, 6]] = np.degrees([a1, a2, b1, b2])
    return q


def _check_clearance(pose: PlanarPose, contour_m: np.ndarray, touch_deg: np.ndarray) -> None:
    """The object must not overlap the proximal links or the palm where the fingers start."""
    obj = Polygon(pose.transform(contour_m))
    palm_top = -(sdh2.KNUCKLE_TO_PROXIMAL)
    if obj.bounds[1] < palm_top + 0.005:
        raise ObjectError("the object would touch the palm; it is too large for the two-finger grasp")
    for finger in (sdh2.FINGER0, sdh2.FINGER2):
        proximal, _ = kinematics.finger_links_deg(finger, touch_deg)
        t = sdh2.HALF_THICKNESS
        outline = proximal.to_grasp(np.array([[-t, 0.0], [t, 0.0], [t, sdh2.L1], [-t, sdh2.L1]]))
        if Polygon(outline).distance(obj) < 0.002:
            raise ObjectError("the object would touch a proximal link; it is too large for the two-finger grasp")


def _rotation(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])
