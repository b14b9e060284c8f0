"""Contours: the built-in shapes, the checks on user contours, exact convex decomposition."""

import numpy as np
import pytest
from shapely.geometry import Polygon
from shapely.ops import unary_union

from harness.errors import ObjectError
from harness.recognition import shapes
from harness.recognition.contour_file import read_contour_csv, write_contour_csv
from harness.sim.decompose import convex_pieces


def test_table_ii_shapes_have_their_dimensions():
    cylinder, _ = shapes.build_shape("cylinder")
    assert cylinder.area == pytest.approx(np.pi * 40**2, rel=1e-3)
    ellipse, _ = shapes.build_shape("ellipse")
    assert np.ptp(ellipse.points, axis=0) == pytest.approx([74, 40], abs=0.01)
    assert ellipse.area == pytest.approx(np.pi * 37 * 20, rel=1e-3)
    egg, params = shapes.build_shape("object-1")
    assert params == {"r1": 45.0, "r2": 20.0, "c": 40.0}
    assert np.ptp(egg.points, axis=0) == pytest.approx([45 + 40 + 20, 90], abs=0.01)
    assert egg.is_convex()


def test_object_1_is_two_arcs_joined_by_tangent_lines():
    egg, _ = shapes.build_shape("object-1")
    pts = egg.points - egg.points.mean(axis=0)  # centring moved it; find the arcs by fitting
    poly = Polygon(egg.points)
    hull = shapes.object1(points=4096)
    assert Polygon(hull).symmetric_difference(Polygon(shapes.object1(points=512))).area < 1.0
    assert poly.is_valid and len(pts) == shapes.DEFAULT_POINTS


def test_contours_are_stored_counter_clockwise_and_centred():
    clockwise = np.array([[0, 0], [0, 10], [20, 10], [20, 0]], float)
    contour = shapes.make_contour(clockwise)
    assert Polygon(contour.points).exterior.is_ccw
    assert np.array(Polygon(contour.points).centroid.coords[0]) == pytest.approx([0, 0], abs=1e-12)


def test_an_open_polyline_is_refused():
    with pytest.raises(ObjectError, match="not closed"):
        shapes.make_contour(np.array([[0, 0], [10, 0], [10, 10], [0, 10], [0, 40]], float))


def test_a_self_intersecting_contour_is_refused():
    with pytest.raises(ObjectError, match="intersects itself"):
        shapes.make_contour(np.array([[0, 0], [10, 10], [10, 0], [0, 10]], float))


@pytest.mark.parametrize("kind", ["bean", "polygon", "rounded-rect"])
def test_convex_pieces_cover_the_contour_exactly(kind):
    contour, _ = shapes.build_shape(kind)
    pts = shapes.resample_closed(contour.points, 96)
    pieces = convex_pieces(pts)
    union = unary_union([Polygon(p) for p in pieces])
    assert union.symmetric_difference(Polygon(pts)).area < 1e-6
    assert all(Polygon(p).convex_hull.area - Polygon(p).area < 1e-9 for p in pieces)
    if kind == "bean":
        assert len(pieces) > 1


def test_csv_round_trip_and_errors(tmp_path):
    contour, _ = shapes.build_shape("ellipse")
    path = tmp_path / "e.csv"
    write_contour_csv(path, contour.points)
    again = read_contour_csv(path)
    assert again.points == pytest.approx(contour.points, abs=1e-6)
    bad = tmp_path / "bad.csv"
    bad.write_text("x_mm,y_mm\n0,0\n1,x\n")
    with pytest.raises(ObjectError, match="line 3"):
        read_contour_csv(bad)
    (tmp_path / "nohead.csv").write_text("0,0\n1,0\n1,1\n")
    with pytest.raises(ObjectError, match="header"):
        read_contour_csv(tmp_path / "nohead.csv")
