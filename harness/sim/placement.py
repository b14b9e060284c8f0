"""Where the simulated experimenter holds the object before the fingers close (Algorithm 1, line 3).

The hand's preshape does not depend on the object (``Hand.prepare_two_finger_grasp``): fingers 0
and 2 face each other, opened as wide as the hand goes, each distal link at ``tip_angle_deg`` from vertical. Closing
turns the proximal joints by +delta-theta and the distal joints back by as much, so each distal
link *translates* along a circle of radius L1 about its proximal joint, and its rounded tip keeps
its orientation. The experimenter (this module, or the real person) holds the object where both
tips will meet it in a *cradle*, the configuration ``sim-notes.md`` found to work: each fingertip
touches the object ``cradle_deg`` below the point where the object is widest, which, for the
preshape's tip angle, is near the middle of the tip's tactile rows.

The plan: for the object at its (seeded) orientation, the contact points are its support points
in the two cradle directions; the tip centres must then lie on the two translation circles,
which fixes the object's position (two circles intersect). The hand never sees this plan: the
controller learns the contacts from the pads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

from harness import equations as eq
from harness import kinematics, sdh2
from harness.errors import ObjectError
from harness.sim.objects import PlanarPose
from harness.spec import PlacementSpec


@dataclass(frozen=True)
class Placement:
    pose: PlanarPose
    touch_deg: np.ndarray  # (7,) where the plan expects the first contact


#: When the object does not fit the cradle as first presented, the experimenter turns it by
#: these steps (deg, in order) and tries again, as a person would.
RETRY_TURNS_DEG = (5.0, -5.0, 10.0, -10.0, 15.0, -15.0, 20.0, -20.0, 30.0, -30.0)


def plan_presented(contour_m: np.ndarray, theta: float, angles_deg: np.ndarray, spec: PlacementSpec,
                   height_offset: float = 0.0) -> Placement:
    """``plan_placement`` at ``theta``, else at the first turn of ``RETRY_TURNS_DEG`` that fits.

    The first failure is what is raised when none fits: for an object wider than the hand's
    opening, that is the too-large message with its width and the range."""
    try:
        return plan_placement(contour_m, theta, angles_deg, spec, height_offset)
    except ObjectError as first:
        for turn in RETRY_TURNS_DEG:
            try:
                return plan_placement(contour_m, theta + np.radians(turn), angles_deg, spec, height_offset)
            except ObjectError:
                continue
        raise first


def plan_placement(contour_m: np.ndarray, theta: float, angles_deg: np.ndarray, spec: PlacementSpec,
                   height_offset: float = 0.0) -> Placement:
    """Object pose for the contour (object frame, m) turned by ``theta``, fingers at ``angles_deg``.

    ``angles_deg`` is the hand's current (preshape) pose; closing is assumed to keep each distal
    link's angle. Raises ``ObjectError`` when no cradle fits (object too large or too small).
    """
    pts = contour_m @ _rotation(theta).T
    gamma = np.radians(spec.cradle_deg)
    d0 = np.array([-np.cos(gamma), -np.sin(gamma)])  # outward normal where finger 0 touches
    d2 = np.array([np.cos(gamma), -np.sin(gamma)])
    s0, s2 = pts[np.argmax(pts @ d0)], pts[np.argmax(pts @ d2)]
    steepest = cradle_phi_deg(s0, s2, d0, d2)
    if steepest > MAX_CRADLE_PHI_DEG:
        raise ObjectError(f"at this orientation the fingertips would not hold the object: a contact {steepest:.0f} deg "
                          f"off the line between them (at most {MAX_CRADLE_PHI_DEG:.0f})")
    circles = []
    for finger, s, d in ((sdh2.FINGER0, s0, d0), (sdh2.FINGER2, s2, d2)):
        phi2 = np.radians(angles_deg[finger.proximal_axis] + angles_deg[finger.distal_axis])
        _, distal = kinematics.finger_links(finger, 0.0, phi2)  # the tip centre's offset from the joint
        offset = distal.rotate(np.array([0.0, sdh2.L2 - sdh2.TIP_RADIUS]))
        centre = np.array([finger.base_x, 0.0]) + offset  # of the circle the tip centre travels
        # object position X must put s + R_tip d (the tip centre at contact) on that circle
        circles.append(centre - (s + sdh2.TIP_RADIUS * d))
    x = _upper_intersection(circles[0], circles[1], sdh2.L1)
    if x is None:
        raise ObjectError("the object does not fit between the fingers for a two-finger grasp")
    x = x + np.array([0.0, height_offset])
    touch = np.array(angles_deg, dtype=float).copy()
    for finger, s, d in ((sdh2.FINGER0, s0, d0), (sdh2.FINGER2, s2, d2)):
        rel = x + s + sdh2.TIP_RADIUS * d
        phi2 = np.radians(angles_deg[finger.proximal_axis] + angles_deg[finger.distal_axis])
        theta1 = _proximal_angle_for(finger, phi2, rel)
        touch[finger.proximal_axis] = np.degrees(theta1)
        touch[finger.distal_axis] = np.degrees(phi2 - theta1)
        if np.degrees(theta1) < angles_deg[finger.proximal_axis] + 0.5:
            if np.ptp(pts[:, 0]) * 1000.0 > opening_mm(angles_deg):
                raise ObjectError(too_large_message(pts, angles_deg))
            raise ObjectError("at this orientation the cradle would put a fingertip inside the object")
        if not kinematics.within_limits(finger, theta1, phi2 - theta1, margin_deg=1.0):
            raise ObjectError(f"the object is too small for the two-finger grasp: {np.ptp(pts[:, 0]) * 1000:.0f} mm "
                              f"wide; the fingertips meet at about {MIN_WIDTH_MM:.0f} mm")
    if abs(touch[sdh2.FINGER0.proximal_axis] - touch[sdh2.FINGER2.proximal_axis]) > MAX_LOPSIDED_DEG:
        raise ObjectError("at this orientation the cradle would hold the object far off-centre")
    pose = PlanarPose(float(x[0]), float(x[1]), float(theta))
    _check_clearance(pose, contour_m, touch)
    return Placement(pose, touch)


#: The larger angle (deg) between a planned contact's normal and the line to the other contact
#: that the experimenter lets go with. A lopsided cradle (an uneven contour whose two cradle points
#: sit at different heights) leaves one contact near the edge of its friction cone: public-mesh
#: sections planned at 30.6-34.9 deg fell within 40 steps of being let go (at 6-9 deg they were
#: held), so the object is turned until both contacts are within this, as a person would.
MAX_CRADLE_PHI_DEG = 25.0


def cradle_phi_deg(s0: np.ndarray, s2: np.ndarray, d0: np.ndarray, d2: np.ndarray) -> float:
    """The larger friction angle of a planned cradle: contacts ``s0``, ``s2`` with outward
    normals ``d0``, ``d2`` (the pads push along -d)."""
    return float(np.degrees(max(eq.friction_angle(-d0, s2 - s0), eq.friction_angle(-d2, s0 - s2))))


#: The two fingers' proximal angles at first contact may differ by this much (deg). An uneven
#: contour can put both cradle points on one side, one finger closed past vertical and the
#: other wide open: the object (a mesh section at 60-78 deg) fell as soon as it was let go.
#: Rounded boxes tilted by 15 deg reach 50 deg and are held.
MAX_LOPSIDED_DEG = 55.0

#: The narrowest object the two fingertips can take between them (mm): the SDH2's ~10 mm.
MIN_WIDTH_MM = 10.0


def opening_mm(angles_deg: np.ndarray) -> float:
    """The gap between the two fingertips' surfaces (mm) with the fingers at ``angles_deg``:
    the widest object the open hand can take between fingers 0 and 2."""
    centres = []
    for finger in (sdh2.FINGER0, sdh2.FINGER2):
        _, distal = kinematics.finger_links_deg(finger, angles_deg)
        centres.append(distal.to_grasp(np.array([0.0, sdh2.L2 - sdh2.TIP_RADIUS])))
    return float(abs(centres[1][0] - centres[0][0]) - 2 * sdh2.TIP_RADIUS) * 1000.0


def too_large_message(points_m: np.ndarray, angles_deg: np.ndarray) -> str:
    """Why the object cannot be taken: its width across the fingers against the hand's range."""
    width = float(np.ptp(points_m[:, 0])) * 1000.0
    return (f"the object is too large for the two-finger grasp: {width:.0f} mm wide across the fingers "
            f"as presented; the hand takes {MIN_WIDTH_MM:.0f}-{opening_mm(angles_deg):.0f} mm between fingers 0 and 2")


def _upper_intersection(c0: np.ndarray, c1: np.ndarray, radius: float) -> np.ndarray | None:
    """The higher of the two points at ``radius`` from both c0 and c1 (object above the hand)."""
    mid = 0.5 * (c0 + c1)
    half = 0.5 * np.linalg.norm(c1 - c0)
    if half > radius or half == 0.0:
        return None
    along = (c1 - c0) / (2 * half)
    normal = np.array([-along[1], along[0]])
    h = np.sqrt(radius * radius - half * half)
    a, b = mid + h * normal, mid - h * normal
    return a if a[1] >= b[1] else b


def _proximal_angle_for(finger, phi2: float, tip_centre: np.ndarray) -> float:
    """Proximal angle that puts the tip centre (distal link angle ``phi2``) at ``tip_centre``."""
    _, distal = kinematics.finger_links(finger, 0.0, phi2)
    offset = distal.rotate(np.array([0.0, sdh2.L2 - sdh2.TIP_RADIUS]))
    joint = tip_centre - offset - np.array([finger.base_x, 0.0])  # = L1 * (side sin t1, cos t1)
    return float(np.arctan2(finger.side * joint[0], joint[1]))


def _check_clearance(pose: PlanarPose, contour_m: np.ndarray, touch_deg: np.ndarray) -> None:
    """At first contact the object must clear the proximal links and the palm."""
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
