"""Planar finger kinematics in finger 0's base frame, and their inverse."""

import numpy as np
import pytest

from harness import kinematics, sdh2


def test_straight_fingers_point_up_from_their_bases():
    for finger in (sdh2.FINGER0, sdh2.FINGER2):
        tip = kinematics.fingertip(finger, 0.0, 0.0)
        assert tip == pytest.approx([finger.base_x, sdh2.L1 + sdh2.L2])


def test_closing_moves_the_fingers_towards_each_other():
    left = kinematics.fingertip(sdh2.FINGER0, np.radians(20), 0.0)
    right = kinematics.fingertip(sdh2.FINGER2, np.radians(20), 0.0)
    assert left[0] > 0 and right[0] < sdh2.BASE_SEPARATION
    assert left[0] - 0.0 == pytest.approx(sdh2.BASE_SEPARATION - right[0])


def test_planar_model_agrees_with_the_full_chain_at_axis_0_equal_90():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(sdh2.MIN_DEG, sdh2.MAX_DEG)
        q[0] = 90.0
        poses = kinematics.pad_link_poses(q)
        local = np.array([0.012, 0.0, 0.05, 1.0])
        for finger, index in ((sdh2.FINGER0, 1), (sdh2.FINGER2, 5)):
            _, distal = kinematics.finger_links_deg(finger, q)
            full = kinematics.grasp_plane((poses[index] @ local)[:3])
            assert full == pytest.approx(distal.to_grasp(local[[0, 2]]), abs=1e-12)


@pytest.mark.parametrize("finger", [sdh2.FINGER0, sdh2.FINGER2])
def test_point_ik_round_trips(finger):
    rng = np.random.default_rng(1)
    for _ in range(50):
        t1, t2 = rng.uniform(-1.2, 1.2, 2)
        local = np.array([rng.uniform(-0.012, 0.012), rng.uniform(0.01, sdh2.L2)])
        _, distal = kinematics.finger_links(finger, t1, t2)
        target = distal.to_grasp(local)
        solution = kinematics.solve_point_ik(finger, local, target, (t1, t2))
        assert solution is not None
        _, again = kinematics.finger_links(finger, *solution)
        assert again.to_grasp(local) == pytest.approx(target, abs=1e-10)
        assert solution == pytest.approx((t1, t2), abs=1e-8)


def test_point_ik_reports_an_unreachable_target():
    assert kinematics.solve_point_ik(sdh2.FINGER0, np.array([0.0, sdh2.L2]), np.array([0.0, 0.5]), (0, 0)) is None
