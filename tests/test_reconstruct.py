"""Reconstruction: the paper's closed form against a numerical solution of (9)-(12), on exact
synthetic contacts, and the pose method on a known motion."""

import numpy as np
import pytest
from scipy.optimize import fsolve

from harness.recognition.paper import paper_step
from harness.recognition.reconstruct import TrialSteps, reconstruct, distance_to_polygon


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
                      "alpha": theta, "est_origin": s1 + (centre - s1) - _rot(theta) @ (centre - s1),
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
