"""Each manipulation equation on cases worked by hand."""

import numpy as np
import pytest

from harness import equations as eq

P1, P2 = np.array([0.0, 0.1]), np.array([0.06, 0.1])  # a horizontal 60 mm segment


def test_distance_and_centre():
    assert eq.distance(np.array([0.0, 0.0]), np.array([0.03, 0.04])) == pytest.approx(0.05)  # 3-4-5
    assert eq.centre(np.array([0.01, 0.02]), np.array([0.05, 0.08])) == pytest.approx([0.03, 0.05])


def test_delta_z_is_half_d_times_sine():
    assert eq.delta_z(np.radians(30), 0.06) == pytest.approx(0.015)  # sin 30 = 1/2


def test_paper_delta_alpha_takes_the_sign_of_the_direction():
    assert eq.paper_delta_alpha(0.001, -0.002, 0.06, +1) == pytest.approx(0.05)
    assert eq.paper_delta_alpha(0.001, 0.002, 0.06, -1) == pytest.approx(-0.05)


@pytest.mark.parametrize("force, expected", [(1.5, -0.001), (2.0, -0.001), (3.0, 0.0), (4.5, 0.001), (6.0, 0.001)])
def test_force_regulation_closes_a_weak_grasp_and_opens_a_strong_one(force, expected):
    assert eq.delta_d(force, 2.0, 4.5, 0.001) == pytest.approx(expected)


def test_next_contacts_turn_the_segment_about_g_on_the_new_circle():
    q1, q2 = eq.next_contacts(P1, P2, 0.06, np.radians(30), +1)
    # ccw: P1 (left) goes down by sin(30) * d/2 = 15 mm, stays on the circle of radius 30 mm
    assert q1 == pytest.approx([0.03 - np.sqrt(0.03**2 - 0.015**2), 0.085])
    assert q2 == pytest.approx(2 * eq.centre(P1, P2) - q1)
    assert eq.distance(q1, q2) == pytest.approx(0.06)
    back1, _ = eq.next_contacts(P1, P2, 0.06, np.radians(30), -1)
    assert back1[1] == pytest.approx(0.115)


def test_next_contacts_follow_the_regulated_diameter():
    q1, q2 = eq.next_contacts(P1, P2, 0.058, np.radians(1), +1)
    assert eq.distance(q1, q2) == pytest.approx(0.058)
    assert eq.centre(q1, q2) == pytest.approx(eq.centre(P1, P2))


def test_no_next_contact_off_the_circle():
    assert eq.next_contacts(P1, P2, 0.01, np.radians(30), +1) is None


def test_friction_cone():
    towards = P2 - P1
    assert eq.friction_angle(np.array([1.0, 0.0]), towards) == pytest.approx(0.0)
    tilted = np.array([np.cos(np.radians(40)), np.sin(np.radians(40))])
    assert eq.friction_angle(tilted, towards) == pytest.approx(np.radians(40))
    n2 = np.array([-1.0, 0.0])
    assert eq.within_friction_cone(tilted, n2, P1, P2, mu=1.0)  # 40 < 45 deg
    assert not eq.within_friction_cone(tilted, n2, P1, P2, mu=0.7)  # 40 > 35 deg


def test_the_weight_loads_the_lower_contact():
    """Normals facing each other, the segment 20 deg up from finger 1's contact, 3 N of squeeze
    and a 2 N object: finger 1 pushes 3 (cos 20, sin 20) + (0, 1) N, 35.7 deg off its normal;
    finger 2 -3 (cos 20, sin 20) + (0, 1) N, 0.5 deg. Weightless, both are 20 deg."""
    up20 = P1 + 0.06 * np.array([np.cos(np.radians(20)), np.sin(np.radians(20))])
    n1, n2 = np.array([1.0, 0.0]), np.array([-1.0, 0.0])
    lower, upper = np.degrees(eq.loaded_friction_angles(n1, n2, P1, up20, 3.0, 2.0))
    assert lower == pytest.approx(35.70, abs=0.01) and upper == pytest.approx(0.53, abs=0.01)
    assert np.degrees(eq.loaded_friction_angles(n1, n2, P1, up20, 3.0, 0.0)) == pytest.approx([20.0, 20.0])
    assert eq.within_friction_cone(n1, n2, P1, up20, mu=0.65)  # 20 < 33 deg: the paper's check passes
    assert not eq.within_friction_cone(n1, n2, P1, up20, mu=0.65, squeeze_n=3.0, weight_n=2.0)
    assert eq.within_friction_cone(n1, n2, P1, up20, mu=0.65, squeeze_n=9.0, weight_n=2.0)  # a firmer grip holds it
    # the upper contact's relief is not counted on: it keeps the weightless 20 deg
    assert np.degrees(eq.worst_friction_angles(n1, n2, P1, up20, 3.0, 2.0)) == pytest.approx([35.70, 20.0], abs=0.01)
