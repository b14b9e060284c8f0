"""Pad layouts of Table I and where their cells lie on the finger surfaces."""

import numpy as np
import pytest

from harness import sdh2
from harness.pads import PAD_BY_NAME, PADS, PITCH


def test_84_plus_70_live_cells_per_finger():
    for finger in (0, 1, 2):
        proximal, distal = PAD_BY_NAME[f"finger{finger}_proximal"], PAD_BY_NAME[f"finger{finger}_distal"]
        assert (proximal.rows, proximal.cols, proximal.live_cells) == (14, 6, 84)
        assert (distal.rows, distal.cols, distal.live_cells) == (13, 6, 70)
    assert sum(p.rows * p.cols for p in PADS) == 486  # texels on the DSACON32m wire


def test_distal_matrix_is_6x9_flat_plus_the_4_central_columns_of_the_tip():
    live = PAD_BY_NAME["finger0_distal"].live_mask
    assert live[:9].all()
    assert live[9:, 1:5].all() and not live[9:, 0].any() and not live[9:, 5].any()


def test_flat_cells_lie_on_the_pad_face_and_tip_cells_on_the_rounded_tip():
    distal = PAD_BY_NAME["finger0_distal"]
    rows = distal.cell_rc[:, 0]
    points, normals = distal.cell_points, distal.cell_normals
    flat = rows < 9
    assert points[flat, 0] == pytest.approx(sdh2.HALF_THICKNESS)
    assert np.all(normals[flat] == [1.0, 0.0, 0.0])
    tip_axis = np.array([0.0, sdh2.L2 - sdh2.TIP_RADIUS])
    radius = np.linalg.norm(points[~flat][:, [0, 2]] - tip_axis, axis=1)
    assert radius == pytest.approx(sdh2.TIP_RADIUS)
    # normals on the tip point away from its axis and are unit length
    radial = (points[~flat][:, [0, 2]] - tip_axis) / sdh2.TIP_RADIUS
    assert normals[~flat][:, [0, 2]] == pytest.approx(radial)


def test_neighbouring_rows_are_one_pitch_apart_along_the_surface_including_the_bend():
    distal = PAD_BY_NAME["finger2_distal"]
    u = distal.row_u(np.arange(distal.rows))
    assert np.diff(u) == pytest.approx(PITCH)
    # arc length between the last flat row and the first tip row, measured on the surface
    fine = np.linspace(u[8], u[9], 2001)
    pts, _ = distal.surface(fine)
    assert np.linalg.norm(np.diff(pts, axis=0), axis=1).sum() == pytest.approx(PITCH, rel=1e-6)


@pytest.mark.parametrize("name", ["finger0_proximal", "finger0_distal"])
def test_u_of_inverts_surface(name):
    pad = PAD_BY_NAME[name]
    u = np.linspace(*pad.u_range, 57)
    points, normals = pad.surface(u)
    assert pad.u_of(points) == pytest.approx(u, abs=1e-12)
    # a point pushed inside along the normal still maps to the same u
    assert pad.u_of(points - 0.001 * normals) == pytest.approx(u, abs=1e-12)


def test_depth_below_is_how_far_a_point_lies_inside_the_flat_part_or_the_tip():
    pad = PAD_BY_NAME["finger0_distal"]
    u = np.linspace(pad.u_range[0], pad.u_range[1], 41)  # flat part, the bend and the tip
    point, normal = pad.surface(u)
    assert np.allclose(pad.depth_below(point), 0.0, atol=1e-12)
    assert np.allclose(pad.depth_below(point - 0.002 * normal), 0.002, atol=1e-12)
    assert np.allclose(pad.depth_below(point + 0.001 * normal), -0.001, atol=1e-12)
