"""The rolling-contact rotation estimator against motions whose answer is known."""

import numpy as np
import pytest

from harness.rolling import ContactSample, PoseTracker, rotation_step

UP = np.array([0.0, 1.0])


def _rot(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def test_a_cylinder_between_flat_plates_moving_opposite_ways():
    """Plates at x = -r and x = +r; the left one rises by h, the right one sinks by h: the
    cylinder turns by -h/r while its contacts stay put in the world and move on the plates."""
    r, h = 0.04, 0.002
    left = ContactSample(np.array([-r, 0.0]), UP, 0.0, "a")
    right = ContactSample(np.array([r, 0.0]), UP, 0.0, "b")
    left_after = ContactSample(np.array([-r, 0.0]), UP, -h, "a")  # the plate moved up under the contact
    right_after = ContactSample(np.array([r, 0.0]), UP, +h, "b")
    assert rotation_step(left, right, left_after, right_after) == pytest.approx(-h / r)


def test_an_object_turned_rigidly_with_the_fingers():
    """No rolling (the contacts stay on the same pad cells): the rotation is the segment's, to the
    midpoint rule's 2 tan(theta/2)."""
    c1, c2 = np.array([0.0, 0.1]), np.array([0.07, 0.11])
    t1, t2 = np.array([0.1, 1.0]) / np.hypot(0.1, 1.0), np.array([-0.2, 1.0]) / np.hypot(0.2, 1.0)
    pivot, angle = np.array([0.03, 0.12]), np.radians(0.8)
    turn = _rot(angle)
    a1, a2 = ContactSample(c1, t1, 0.004, "a"), ContactSample(c2, t2, 0.005, "b")
    b1 = ContactSample(pivot + turn @ (c1 - pivot), turn @ t1, 0.004, "a")
    b2 = ContactSample(pivot + turn @ (c2 - pivot), turn @ t2, 0.005, "b")
    assert rotation_step(a1, a2, b1, b2) == pytest.approx(2 * np.tan(angle / 2), rel=1e-9)


def test_a_pure_translation_is_no_rotation():
    a1, a2 = ContactSample(np.array([0.0, 0.1]), UP, 0.0, "a"), ContactSample(np.array([0.08, 0.1]), UP, 0.0, "b")
    shift = np.array([0.001, -0.002])
    b1 = ContactSample(a1.point + shift, UP, 0.0, "a")
    b2 = ContactSample(a2.point + shift, UP, 0.0, "b")
    assert rotation_step(a1, a2, b1, b2) == pytest.approx(0.0, abs=1e-12)


def test_the_pose_tracker_maps_the_first_contact_to_the_object_origin():
    first = ContactSample(np.array([0.01, 0.12]), UP, 0.0, "a")
    tracker = PoseTracker.start(first)
    assert tracker.to_object(first.point) == pytest.approx([0.0, 0.0])
    tracker.theta = np.pi / 2
    assert tracker.to_object(first.point + np.array([0.0, 0.01])) == pytest.approx([0.01, 0.0])


def test_the_tracked_origin_follows_a_long_rigid_turn_about_a_distant_pivot():
    """30 one-degree steps about a pivot 40 mm from the origin (the contacts keep their cells, so
    no rolling): the origin must come out where the turn took it. A lever arm taken at the start
    of each step instead of mid-step drifts by delta-theta^2 r / 2 a step (0.18 mm here)."""
    c1, c2 = np.array([0.0, 0.1]), np.array([0.07, 0.1])
    pivot, step = np.array([0.035, 0.12]), np.radians(1.0)
    tangent = np.array([0.0, 1.0])

    def samples(angle):
        turn = _rot(angle)
        return (ContactSample(pivot + turn @ (c1 - pivot), turn @ tangent, 0.004, "a"),
                ContactSample(pivot + turn @ (c2 - pivot), turn @ tangent, 0.005, "b"))

    tracker = PoseTracker.start(samples(0.0)[0])
    for k in range(30):
        tracker.advance(*samples(k * step), *samples((k + 1) * step))
    angle = 30 * step
    expected_origin = pivot + _rot(angle) @ (c1 - pivot)
    assert np.abs(tracker.origin - expected_origin).max() < 1e-5
    assert tracker.theta == pytest.approx(30 * 2 * np.tan(step / 2), rel=1e-9)
