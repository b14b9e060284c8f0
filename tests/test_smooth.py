"""The ``smooth`` batch estimate against the ``pose`` method on synthetic trials with known truth:
an ellipse rocked back and forth between two flat pads, its contacts measured with noise, and the
pose method fed by the real rolling estimator integrating those same noisy contacts."""

import numpy as np
import pytest

from harness.recognition.arc_curve import ArcCurve
from harness.recognition.reconstruct import (TrialSteps, distance_to_polygon, reconstruct, reconstruction_rms,
                                             true_contour_in_start_frame)
from harness.recognition.shapes import ellipse
from harness.rolling import ContactSample, PoseTracker


def _rotate(theta, points):
    c, s = np.cos(theta), np.sin(theta)
    return points @ np.array([[c, s], [-s, c]])


def _arc_positions(contour_m):
    closed = np.vstack([contour_m, contour_m[:1]])
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])[:-1]


def _rocked_ellipse(seed, n=240, amplitude_deg=20.0, along_mm=0.2, across_mm=0.05, normal_deg=0.5):
    """Steps of an ellipse (37 x 25 mm) turned +-amplitude three times between a pad on its left
    (normal +x) and one on its right (normal -x), drifting up and sideways by a millimetre.

    Each contact is the ellipse's extreme point in x; its arc on the object is the pad's u (both
    pads' tangents point +z: finger 0's normal turned +90 deg, finger 2's -90 deg). The tactile
    error along the pad moves the measured point and its u together, as a centroid error does."""
    rng = np.random.default_rng(seed)
    contour_mm = ellipse(37.0, 25.0, points=2048)
    model = contour_mm / 1000.0
    arcs = _arc_positions(model)
    perimeter = arcs[-1] + np.linalg.norm(model[0] - model[-1])
    k = np.arange(n)
    theta = np.radians(amplitude_deg) * np.sin(2 * np.pi * 3 * k / n)
    centre = np.column_stack([0.03 + 0.001 * np.sin(2 * np.pi * k / n), 0.13 + 0.001 * (k / n)])
    steps, tracker, previous = [], None, None
    last_u = [None, None]
    normals = [None, None]
    for i in range(n):
        world = _rotate(theta[i], model) + centre[i]
        sample = []
        for finger, (pick, normal, sign) in enumerate(((np.argmin, (1.0, 0.0), -1.0), (np.argmax, (-1.0, 0.0), 1.0))):
            j = int(pick(world[:, 0]))
            arc = arcs[j]
            if last_u[finger] is not None:  # unwrap across the contour's seam
                arc += perimeter * np.round((sign * last_u[finger] - arc) / perimeter)
            u_true = sign * arc  # finger 0 (left) sees the ccw arc run downwards: u = -arc
            last_u[finger] = u_true
            along = rng.normal(0.0, along_mm / 1000.0)
            point = world[j] + np.array([0.0, along]) + np.array([rng.normal(0.0, across_mm / 1000.0), 0.0])
            turn = np.radians(rng.normal(0.0, normal_deg))
            measured_normal = np.array([np.cos(turn) * normal[0], np.sin(turn)])
            normals[finger] = measured_normal
            sample.append(ContactSample(point, finger_tangent(measured_normal, 1 if finger == 0 else -1),
                                        u_true + along, "distal"))
        l1 = l2 = 0.0
        if previous is None:
            tracker = PoseTracker.start(sample[0])
        else:
            tracker.advance(*previous, *sample)
            l1, l2 = sample[0].u - previous[0].u, sample[1].u - previous[1].u
        previous = sample
        steps.append({"s1": sample[0].point, "s2": sample[1].point,
                      "n1": normals[0], "n2": normals[1],
                      "u1": sample[0].u, "u2": sample[1].u, "l1": l1, "l2": l2, "alpha": tracker.theta,
                      "alpha_paper": tracker.theta, "est_origin": tracker.origin.copy(),
                      "true_x": centre[i, 0], "true_z": centre[i, 1], "true_theta": theta[i]})
    return TrialSteps.from_steps(steps), contour_mm


def finger_tangent(normal, sign):
    """A pad's tangent from its normal (``harness.recognition.paper.turn`` for one vector)."""
    return sign * np.array([-normal[1], normal[0]])


def test_the_synthetic_trial_is_what_the_pads_would_report():
    steps, _ = _rocked_ellipse(0, along_mm=0.0, across_mm=0.0, normal_deg=0.0)
    # noise-free, the rolling estimator follows the true rotation (the pose method's input is sound)
    assert np.abs(steps.alpha - steps.truth[:, 2]).max() < np.radians(0.5)
    assert np.ptp(steps.u1) > 0.01 and np.ptp(steps.u2) > 0.01


def _shape_error_mm(recon, steps, contour_mm):
    """RMS distance of the points to the true contour after the best translation of the points
    (point-to-line ICP, a few rounds).

    Where the object sat at step 0 is known only from step 0's contacts (every later step is
    chained to it), so all methods share that placement error, and matching ignores placement;
    the shape is what a method can improve."""
    truth = true_contour_in_start_frame(contour_mm, steps)
    normals = np.roll(truth, -1, axis=0) - np.roll(truth, 1, axis=0)
    normals = np.stack([normals[:, 1], -normals[:, 0]], -1) / np.linalg.norm(normals, axis=1)[:, None]
    points = np.vstack([recon.f1, recon.f2])
    shift = np.zeros(2)
    for _ in range(5):
        nearest = np.argmin((((points + shift)[:, None, :] - truth[None]) ** 2).sum(-1), axis=1)
        n, q = normals[nearest], truth[nearest]
        gap = ((points + shift - q) * n).sum(-1)
        shift = shift - np.linalg.lstsq(n, gap, rcond=None)[0]
    return float(np.sqrt(np.mean(distance_to_polygon(points + shift, truth) ** 2)) * 1000.0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_smooth_reconstructs_the_shape_better_than_the_pose_method(seed):
    steps, contour_mm = _rocked_ellipse(seed, across_mm=0.1)
    pose = reconstruct(steps, "pose")
    smooth = reconstruct(steps, "smooth")
    pose_error, smooth_error = (_shape_error_mm(r, steps, contour_mm) for r in (pose, smooth))
    assert smooth_error < 0.5 * pose_error, (smooth_error, pose_error)
    # its rotation track is at least as good as the rolling estimator's that it starts from
    true_theta = steps.truth[:, 2] - steps.truth[0, 2]
    assert np.sqrt(np.mean((smooth.pose[:, 2] - true_theta) ** 2)) < np.sqrt(np.mean((pose.pose[:, 2] - true_theta) ** 2))
    # and the raw error (placement included) is no worse than the pose method's by more than noise
    assert reconstruction_rms(smooth, steps, contour_mm) < reconstruction_rms(pose, steps, contour_mm) + 0.02


def test_smooth_is_deterministic_and_does_not_read_the_truth():
    steps, _ = _rocked_ellipse(3)
    blind = TrialSteps(**{**steps.__dict__, "truth": None})
    a, b = reconstruct(steps, "smooth"), reconstruct(blind, "smooth")
    assert np.array_equal(a.f1, b.f1) and np.array_equal(a.f2, b.f2) and np.array_equal(a.pose, b.pose)
    assert np.isfinite(a.f1).all() and a.fallback_fraction is None


def test_the_arc_curve_passes_through_its_knots_and_its_tangent_is_the_derivative():
    curve = ArcCurve.covering(np.array([0.0, 10.0]), 1.0)
    knots = np.column_stack([np.sin(curve.knot_arcs() / 5), np.cos(curve.knot_arcs() / 7)])
    b, d = curve.basis(curve.knot_arcs()[1:-1])
    assert b @ knots == pytest.approx(knots[1:-1], abs=1e-12)
    arcs = np.linspace(0.0, 10.0, 41)
    eps = 1e-6
    numeric = (curve.basis(arcs + eps)[0] - curve.basis(arcs - eps)[0]) @ knots / (2 * eps)
    assert curve.basis(arcs)[1][1:-1] @ knots == pytest.approx(numeric[1:-1], abs=1e-6)
