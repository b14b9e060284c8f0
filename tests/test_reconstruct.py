"""Reconstruction: the paper's closed form against a numerical solution of (9)-(12), on exact
synthetic contacts, and the pose method on a known motion."""

import numpy as np
import pytest
from scipy.optimize import fsolve

from harness.recognition.paper import paper_step
from harness.recognition.reconstruct import TrialSteps, distance_to_polygon, nearest_on_polygon, reconstruct


def _system(unknowns, c1, c2, l1, l2, d, slope):
    x1, z1, x2, z2 = unknowns
    return [
        (x1 - c1[0]) ** 2 + (z1 - c1[1]) ** 2 - l1 ** 2,  # (9) about the previous P1
        (x2 - c2[0]) ** 2 + (z2 - c2[1]) ** 2 - l2 ** 2,  # (10) about the previous P2
        np.hypot(x2 - x1, z2 - z1) - d,  # (11)
        (z2 - z1) - np.tan(slope) * (x2 - x1),  # (12)
    ]


@pytest.mark.parametrize("case", range(6))
def test_the_closed_form_satisfies_equations_9_to_12(case):
    rng = np.random.default_rng(case)
    c1 = rng.uniform(-0.01, 0.01, 2)
    slope0 = rng.uniform(-0.6, 0.6)
    d0 = rng.uniform(0.05, 0.09)
    c2 = c1 + d0 * np.array([np.cos(slope0), np.sin(slope0)])
    # a true next configuration near the previous one
    p1 = c1 + rng.uniform(-0.0008, 0.0008, 2)
    slope = slope0 + rng.uniform(-0.03, 0.03)
    d = d0 + rng.uniform(-0.0005, 0.0005)
    p2 = p1 + d * np.array([np.cos(slope), np.sin(slope)])
    l1, l2 = np.linalg.norm(p1 - c1), np.linalg.norm(p2 - c2)
    out = paper_step(c1, c2, l1, l2, d, slope, heading2=p2)
    q1, q2 = out.p1, out.p2
    assert out.case == "solved"
    assert np.abs(_system([*q1, *q2], c1, c2, l1, l2, d, slope)).max() < 1e-9
    assert q1 == pytest.approx(p1, abs=1e-8) and q2 == pytest.approx(p2, abs=1e-8)
    numeric = fsolve(_system, [*p1, *p2] + rng.normal(0, 1e-4, 4), args=(c1, c2, l1, l2, d, slope), xtol=1e-12)
    assert numeric[:2] == pytest.approx(q1, abs=1e-8) and numeric[2:] == pytest.approx(q2, abs=1e-8)


def test_the_root_is_chosen_by_continuity():
    c1, c2 = np.array([0.0, 0.0]), np.array([0.07, 0.0])
    forward = np.array([0.0701, 0.001])
    assert paper_step(c1, c2, 0.001, 0.001, 0.07, 0.0, heading2=forward).p2[1] > 0
    assert paper_step(c1, c2, 0.001, 0.001, 0.07, 0.0, heading2=np.array([0.0701, -0.001])).p2[1] < 0


def _rolling_circle_steps(n=60, radius=0.04, turn=np.radians(0.5)):
    """Contacts of a circle turning about its centre between two flat pads that slide past it."""
    steps = []
    centre = np.array([0.033, 0.13])
    for k in range(n):
        theta = k * turn
        s1, s2 = centre + [-radius, 0.0], centre + [radius, 0.0]
        arc = radius * theta
        steps.append({"s1": s1, "s2": s2, "n1": np.array([1.0, 0.0]), "n2": np.array([-1.0, 0.0]),
                      "u1": -arc, "u2": arc, "l1": -radius * turn if k else 0.0, "l2": radius * turn if k else 0.0,
                      "alpha": theta, "alpha_paper": theta, "est_origin": s1 + (centre - s1) - _rot(theta) @ (centre - s1),
                      "true_x": centre[0], "true_z": centre[1], "true_theta": theta})
    return steps


def _rot(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


@pytest.mark.parametrize("method", ["paper", "pose"])
def test_a_rolling_circle_is_reconstructed_on_its_circle(method):
    radius = 0.04
    steps = TrialSteps.from_steps(_rolling_circle_steps(radius=radius))
    recon = reconstruct(steps, method)
    # the object frame has its origin at P1_0: the circle's centre is then (r, 0)
    circle = np.array([radius, 0.0]) + radius * np.stack([np.cos(t := np.linspace(0, 2 * np.pi, 721)), np.sin(t)], -1)
    # the paper's method takes the arc L for the chord (0.05 mm over these 60 steps)
    tolerance = 1e-4 if method == "paper" else 2e-5
    for points in (recon.f1, recon.f2):
        assert distance_to_polygon(points, circle).max() < tolerance
    # the points spread along the boundary as the object turned (30 deg), not in one spot
    assert np.ptp(recon.f1[:, 1]) > 0.015


def _tangent_configuration(scale):
    """Previous contacts level, 70 mm apart; then P1 moves 0.4 mm down and P2 0.3 mm up, the way
    contacts on opposite sides move as the object turns. The segment changes by (0, L1 + L2), so
    circle (9) moved by the segment and circle (10) touch at one point, the true P2. The radii are
    the true L1, L2 times ``scale``: below 1 the circles just miss (noise in L or d)."""
    d, l1, l2 = 0.07, 0.0004, 0.0003
    c1, c2 = np.zeros(2), np.array([d, 0.0])
    p1, p2 = np.array([0.0, -l1]), np.array([d, l2])
    seg = p2 - p1
    return c1, c2, l1 * scale, l2 * scale, float(np.hypot(*seg)), float(np.arctan2(seg[1], seg[0])), p1, p2


def test_exactly_tangent_circles_give_the_tangent_point():
    c1, c2, l1, l2, d, slope, p1, p2 = _tangent_configuration(1.0)
    out = paper_step(c1, c2, l1, l2, d, slope, heading2=c2 + np.array([0.0, l2]))
    assert out.case in ("solved", "tangent")
    assert out.p2 == pytest.approx(p2, abs=1e-7) and out.p1 == pytest.approx(p1, abs=1e-7)


def test_circles_that_just_miss_are_taken_at_the_tangent_point_within_the_tolerance():
    c1, c2, l1, l2, d, slope, p1, p2 = _tangent_configuration(0.99)  # apart by 1 % of L1 + L2
    heading = c2 + np.array([0.0005, 0.0005])  # a heading off the true direction, to tell the cases apart
    out = paper_step(c1, c2, l1, l2, d, slope, heading2=heading, tolerance=0.05)
    assert out.case == "tangent"
    # on the line of centres, between both circles, each missed by its share of the gap
    assert out.p2 == pytest.approx(p2, abs=0.01 * (l1 + l2)) and out.p2[0] == pytest.approx(c2[0], abs=1e-12)
    assert np.linalg.norm(out.p2 - c2) == pytest.approx(np.linalg.norm(p2 - c2), rel=1e-9)
    # without a tolerance the same step falls back: P2 dead-reckoned L2 towards the heading
    fallback = paper_step(c1, c2, l1, l2, d, slope, heading2=heading, tolerance=0.0)
    assert fallback.case == "fallback"
    assert fallback.p2 == pytest.approx(c2 + (heading - c2) / np.linalg.norm(heading - c2) * l2, abs=1e-12)
    assert fallback.p2 - fallback.p1 == pytest.approx([d * np.cos(slope), d * np.sin(slope)], abs=1e-12)


def test_circles_far_apart_fall_back_whatever_the_tolerance():
    c1, c2, l1, l2, d, slope, _, _ = _tangent_configuration(0.8)  # apart by 25 %
    assert paper_step(c1, c2, l1, l2, d, slope, heading2=c2 + [0.0, 1e-3], tolerance=0.05).case == "fallback"


def test_the_fallback_path_over_a_trial_is_counted_and_dead_reckons_along_finger_2s_pad():
    """The rolling circle with every L halved: circles (9) + v and (10) never meet (the points
    cannot move so little and still turn the segment that much), so every step falls back and
    P2 moves by L2 along finger 2's pad tangent in the object frame."""
    raw = _rolling_circle_steps()
    for step in raw:
        step["l1"], step["l2"] = 0.5 * step["l1"], 0.5 * step["l2"]
    steps = TrialSteps.from_steps(raw)
    recon = reconstruct(steps, "paper")
    assert recon.fallback_fraction == 1.0 and list(recon.cases[:2]) == ["solved", "fallback"]
    moved = np.linalg.norm(np.diff(recon.f2, axis=0), axis=1)
    assert moved == pytest.approx(np.abs(steps.l2[1:]), rel=1e-9)
    # the true, unhalved arcs solve (9)-(12) at every step
    assert reconstruct(TrialSteps.from_steps(_rolling_circle_steps()), "paper").fallback_fraction == 0.0


def test_only_the_eqs_9_to_16_methods_report_a_fallback_fraction():
    steps = TrialSteps.from_steps(_rolling_circle_steps())
    for method in ("paper", "paper-eq8"):
        assert reconstruct(steps, method).fallback_fraction is not None
    for method in ("pose", "smooth"):
        assert reconstruct(steps, method).fallback_fraction is None


def test_the_nearest_point_of_a_polygon_lies_on_the_nearest_side_or_corner():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    points = np.array([[2.0, 0.5], [-1.0, -1.0], [0.5, 0.6], [0.5, -0.2]])
    feet = nearest_on_polygon(points, square)
    assert np.allclose(feet, [[1.0, 0.5], [0.0, 0.0], [0.5, 1.0], [0.5, 0.0]])
    assert np.allclose(distance_to_polygon(points, square), [1.0, np.sqrt(2.0), 0.4, 0.2])
