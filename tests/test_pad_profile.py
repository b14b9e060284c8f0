"""The profile fit that locates a contact reaching the distal pad's rounded tip (``harness.pad_profile``).

The frames here are made the way the simulator makes them (``harness.sim.tactile_rays``): an
exact circle pressed into the pad's outline, each row's penetration spread by the skin's
softplus, the pad's load shared by it, and the threshold. The object's curvature is not given to
the fit: it is one of the two things it finds.
"""

from dataclasses import replace

import numpy as np
import pytest

from harness import pad_profile
from harness.pads import PAD_BY_NAME
from harness.spec import SensorSpec
from harness.tactile import along_pad_row, contact_row, row_means

DISTAL = PAD_BY_NAME["finger0_distal"]
PROXIMAL = PAD_BY_NAME["finger0_proximal"]
SENSOR = SensorSpec()


def _pressed_circle(layout, u_contact: float, radius: float, depth: float, sensor: SensorSpec = SENSOR) -> np.ndarray:
    """Cell values of a circle of ``radius`` (m) touching the pad's surface at ``u_contact``,
    pressed in by ``depth`` (m), with the force that depth takes (no noise)."""
    point, normal = (a.ravel() for a in layout.surface(u_contact))
    centre = point + normal * (radius - depth)
    rows_xz, _ = layout.surface(layout.row_u(np.arange(layout.rows, dtype=float)))
    penetration = radius - np.linalg.norm(rows_xz - centre, axis=1)
    weight = sensor.spread_m * np.logaddexp(0.0, penetration / sensor.spread_m)
    live = layout.live_mask
    share = weight[:, None] * live / (weight[:, None] * live).sum()
    counts = np.rint(sensor.counts_per_newton * depth * sensor.stiffness_n_per_m * share)
    return np.where(counts >= sensor.threshold_counts, counts, 0.0)


def _fitted_u(layout, values, sensor=SENSOR) -> float:
    return float(layout.row_u(along_pad_row(layout, values, float(values.sum()), sensor)))


@pytest.mark.parametrize("u_contact", [-1.5e-3, 0.0, 0.6e-3])
def test_a_large_circle_at_the_end_of_the_flat_part_is_found_where_it_presses(u_contact):
    """A 40 mm circle pressed 2 mm touches the pad over 25 mm, more of it on the flat side: the
    parabola's vertex leans that way by 1.3-2 mm; the fit by at most 0.35 mm (it trades a little
    curvature for position: 0.2 mm at -1.5 mm, 0.35 at 0)."""
    values = _pressed_circle(DISTAL, u_contact, 0.040, 0.002)
    vertex = float(DISTAL.row_u(contact_row(DISTAL, values)))
    assert u_contact - vertex > 1.0e-3  # the bias the fit removes
    assert _fitted_u(DISTAL, values) == pytest.approx(u_contact, abs=0.4e-3)


@pytest.mark.parametrize("radius", [0.008, 0.015, 0.060])
def test_the_fit_holds_for_small_and_large_objects_on_the_tip(radius):
    values = _pressed_circle(DISTAL, 5.0e-3, radius, 0.0018)
    assert _fitted_u(DISTAL, values) == pytest.approx(5.0e-3, abs=0.1e-3)


def test_the_fit_is_used_only_where_the_patch_reaches_a_rounded_tip():
    on_flat = _pressed_circle(DISTAL, -15.0e-3, 0.020, 0.0015)
    at_tip = _pressed_circle(DISTAL, -1.0e-3, 0.020, 0.0015)
    assert not pad_profile.applies(DISTAL, row_means(DISTAL, on_flat))
    assert pad_profile.applies(DISTAL, row_means(DISTAL, at_tip))
    assert along_pad_row(DISTAL, on_flat, float(on_flat.sum()), SENSOR) == contact_row(DISTAL, on_flat)
    flat_pad = _pressed_circle(PROXIMAL, 0.0, 0.020, 0.0015)  # the proximal pad has no tip
    assert not pad_profile.applies(PROXIMAL, row_means(PROXIMAL, flat_pad))


def test_switched_off_the_vertex_is_used_everywhere():
    values = _pressed_circle(DISTAL, 0.0, 0.040, 0.002)
    off = replace(SENSOR, tip_profile_fit=False)
    assert along_pad_row(DISTAL, values, float(values.sum()), off) == contact_row(DISTAL, values)
    assert along_pad_row(DISTAL, values, float(values.sum()), SENSOR) != contact_row(DISTAL, values)


def test_the_fit_reads_the_depth_from_the_force_so_a_wrong_stiffness_moves_it_little():
    """The depth comes from force over stiffness; the simulated pad measures 1,510-1,590 N/m
    against the 1,600 assumed. 10 % off moves the contact by under 0.3 mm here."""
    values = _pressed_circle(DISTAL, 0.0, 0.040, 0.002)
    softer = replace(SENSOR, stiffness_n_per_m=SENSOR.stiffness_n_per_m * 0.9)
    assert _fitted_u(DISTAL, values, softer) == pytest.approx(0.0, abs=0.3e-3)


def test_a_patch_of_one_row_keeps_the_row_vertex_even_on_the_last_row():
    """One lit row says nothing of where along it the object presses: fitted, the last row's
    went 4.8 mm further, beyond the pad's end."""
    for row in (9, 12):
        values = np.zeros((DISTAL.rows, DISTAL.cols))
        values[row, 2] = values[row, 3] = 525.0
        assert not pad_profile.applies(DISTAL, row_means(DISTAL, values))
        assert along_pad_row(DISTAL, values, float(values.sum()), SENSOR) == contact_row(DISTAL, values) == row
