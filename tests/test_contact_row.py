"""Where a pad puts the contact along itself (``harness.tactile.contact_row``), and how well the
simulated pads locate it against the engine's contacts over the whole pad."""

import numpy as np
import pytest

from harness.pads import PAD_BY_NAME
from harness.tactile import contact_row

DISTAL = PAD_BY_NAME["finger0_distal"]
PROXIMAL = PAD_BY_NAME["finger0_proximal"]


def _pressed(layout, centre_row: float, half_width_rows: float, peak: float = 400.0) -> np.ndarray:
    """Cell values of a curved object pressed into the pad: a parabola along it, clipped at 0."""
    rows = np.arange(layout.rows, dtype=float)[:, None]
    profile = peak * np.clip(1.0 - ((rows - centre_row) / half_width_rows) ** 2, 0.0, None)
    return np.where(layout.live_mask, np.broadcast_to(profile, layout.live_mask.shape), 0.0)


@pytest.mark.parametrize("centre", [3.0, 3.3, 5.5, 7.75, 9.4, 10.5])
def test_a_curved_contact_is_found_between_cells(centre):
    assert contact_row(DISTAL, _pressed(DISTAL, centre, 2.6)) == pytest.approx(centre, abs=0.05)


def test_the_tip_rows_with_fewer_cells_do_not_pull_the_contact_towards_the_joint():
    values = _pressed(DISTAL, 8.6, 3.0)  # straddles the flat rows (6 cells) and the tip rows (4)
    plain_centroid = values.sum(axis=1) @ np.arange(DISTAL.rows) / values.sum()
    assert plain_centroid < 8.4  # the bias this estimator removes
    assert contact_row(DISTAL, values) == pytest.approx(8.6, abs=0.05)


def test_a_patch_cut_off_by_the_pad_end_is_still_centred_where_it_presses():
    values = _pressed(DISTAL, 12.2, 2.8)  # the centre lies beyond the last row's centre
    plain_centroid = values.sum(axis=1) @ np.arange(DISTAL.rows) / values.sum()
    assert plain_centroid < 11.5
    assert contact_row(DISTAL, values) == pytest.approx(12.2, abs=0.1)


def test_a_flat_face_pressed_evenly_is_centred_by_its_centroid():
    values = np.zeros((PROXIMAL.rows, PROXIMAL.cols))
    values[4:9] = 300.0
    assert contact_row(PROXIMAL, values) == pytest.approx(6.0, abs=1e-9)


@pytest.mark.parametrize("centre, stray_row", [(9.4, 2), (5.5, 12), (3.0, 11)])
def test_a_noise_cell_away_from_the_contact_does_not_move_it(centre, stray_row):
    """At ``--noise high`` a cell passes the threshold on noise alone about one time in nine; one
    alone in a row apart from the patch must not pull the contact (it moved it millimetres), nor
    add to the contact's force and so to the indentation the contact point is moved in by."""
    from harness.spec import SensorSpec
    from harness.tactile import summarise_pad

    clean = np.rint(_pressed(DISTAL, centre, 2.5))
    stray = clean.copy()
    assert not clean[stray_row].any()
    stray[stray_row, 2] = 25.0
    a, b = (summarise_pad(DISTAL, v, SensorSpec()) for v in (clean, stray))
    assert b.centroid_uv == pytest.approx(a.centroid_uv, abs=1e-12)
    assert b.force_n == a.force_n and b.indentation_m == a.indentation_m
    assert np.array_equal(b.values, stray)  # the reading keeps every cell


def test_the_patch_is_the_values_themselves_when_nothing_lies_outside_it():
    from harness.tactile import contact_patch

    values = _pressed(DISTAL, 7.75, 2.5)
    assert contact_patch(DISTAL, values) is values
    values[1, 2] = 20.0
    patch = contact_patch(DISTAL, values)
    assert patch[1, 2] == 0.0 and np.array_equal(patch[4:], values[4:])


def test_a_second_contact_on_the_pad_is_kept():
    """A concave object bridging the pad presses it in two places: both are the contact."""
    from harness.tactile import contact_patch

    two = _pressed(DISTAL, 2.5, 1.5) + _pressed(DISTAL, 9.5, 1.5, peak=250.0)
    assert contact_patch(DISTAL, two) is two


def test_pads_locate_contacts_from_the_flat_part_to_the_tip_on_shapes_they_were_not_calibrated_on():
    """The estimate against the engine's contacts, from three preshapes, on an evaluation shape."""
    from harness.sim import sensing

    samples = sensing.collect(sensing.EVALUATION_SHAPES[1:2], steps=40, tip_angles_deg=(-30.0, 22.5))
    assert {s.shape for s in samples}.isdisjoint({sensing._model(k, p).name for k, p in sensing.CALIBRATION_SHAPES})
    u = np.array([s.u_true for s in samples])
    assert u.min() < -0.009 and u.max() > 0.008  # both the flat part and the rounded tip
    error = np.array([s.error_m for s in samples])
    assert np.median(error[u > 0.0]) < 0.3e-3
    assert np.median(error[u < -0.005]) < 1.0e-3  # the flat part: see docs/how-it-works.md on Bullet's manifold
    centroid_error = []
    for s in samples:
        layout = PAD_BY_NAME[f"finger{s.finger}_{s.part}"]
        centroid = s.values.sum(axis=1) @ np.arange(layout.rows) / s.values.sum()
        centroid_error.append(abs(float(layout.row_u(centroid)) - s.u_true))
    assert np.median(np.abs([s.u - s.u_true for s in samples])) < np.median(centroid_error)


def test_on_flats_and_corners_the_bench_measures_how_far_off_the_contour_the_estimate_lies():
    """On a flat the contact's place along it is not defined, so the bench also measures the
    estimate's distance from the exact contour anywhere along it: never more than from the
    contour's deepest point, and reported apart for the shapes with corners."""
    from harness.sim import sensing

    samples = sensing.collect(sensing.CORNER_SHAPES[:1], steps=20, tip_angles_deg=(22.5,))
    paired = [s for s in samples if np.isfinite(s.exact_error_m)]
    assert len(paired) > 20
    off = np.array([s.off_contour_m for s in paired])
    assert np.all(off <= np.array([s.exact_error_m for s in paired]) + 1e-12)
    assert np.median(off) < 0.5e-3
    figures = sensing.corner_figures(samples)
    assert figures["corners_contact_off_contour_median_mm"] == round(float(np.median(off)) * 1000.0, 3)
    assert figures["corners_contact_samples"] == len(samples)


def test_the_engine_contact_follows_a_large_circle_rolling_onto_the_tip():
    """Where the flat part meets the rounded tip a 40 mm circle pressed 2 mm touches the pad over
    ~25 mm. At Bullet's own contact breaking threshold (0.02) and a 160-point hull the solver's
    force stayed on the flat part, 1.5-2.9 mm behind where the object pressed;
    ``SimSpec.contact_breaking_threshold`` lets the manifold follow the contact. (With the
    default 320-point hull it followed at 0.02 too: a median of 0.10 mm.)"""
    from dataclasses import replace

    from harness.sim import sensing
    from harness.spec import TrialSpec

    def junction_errors(threshold: float, contour_points: int | None = None) -> np.ndarray:
        base = TrialSpec()
        sim = replace(base.sim, contact_breaking_threshold=threshold,
                      contour_points=contour_points or base.sim.contour_points)
        spec = replace(base, sim=sim).validate()
        samples = sensing.collect(sensing.EVALUATION_SHAPES[:1], steps=60, tip_angles_deg=(0.0, 22.5), spec=spec)
        u = np.array([s.u for s in samples])
        return np.array([s.error_m for s in samples])[(u >= 0.0) & (u < 0.003)]

    default = junction_errors(TrialSpec().sim.contact_breaking_threshold)
    assert len(default) > 50
    assert np.median(default) < 0.3e-3 and np.percentile(default, 95) < 0.7e-3
    assert np.median(junction_errors(0.02, contour_points=160)) > 1.0e-3


def test_the_exact_contact_lies_on_the_contour_where_it_presses_deepest_into_the_pad():
    """``exact_contacts``, the reference the engine's contact is judged against too: on a held
    40 mm cylinder each finger's point is on the circle, a little inside the pad, and the engine's
    contact (its 160-point hull) is near it."""
    from harness import kinematics
    from harness.grasp import run_grasp
    from harness.recognition.models import find_builtin
    from harness.sim.contact_truth import exact_contacts, true_contacts
    from harness.sim.hand import SimHand
    from harness.spec import TrialSpec

    spec = TrialSpec()
    with SimHand(spec, seed=1) as hand:
        run_grasp(hand, find_builtin("cylinder"), spec)
        hand.let_go()
        exact, engine = exact_contacts(hand), true_contacts(hand)
        centre, _ = hand.object.world_pose()
    assert {(0, "distal"), (2, "distal")} <= set(exact)
    for key in ((0, "distal"), (2, "distal")):
        point, depth = exact[key]
        in_plane = kinematics.grasp_plane(point) - kinematics.grasp_plane(centre)  # the extrusion axis left out
        assert abs(np.linalg.norm(in_plane) - 0.040) < 5e-5
        assert 0.0 < depth < 0.004
        assert np.linalg.norm(point - engine[key][0]) < 1.5e-3


def test_every_preshape_the_sensing_bench_grasps_from_is_a_valid_grasp():
    from dataclasses import replace

    from harness.sim.sensing import TIP_ANGLES_DEG
    from harness.spec import TrialSpec

    base = TrialSpec()
    for tip in TIP_ANGLES_DEG:
        replace(base, grasp=replace(base.grasp, tip_angle_deg=tip)).validate()
