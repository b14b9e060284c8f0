"""Signatures and matching: invariants, the local comparison (Fig. 7c), mirrors, unknowns."""

import numpy as np
import pytest

from harness.recognition import shapes
from harness.recognition.match import ModelIndex, match
from harness.recognition.reconstruct import Reconstruction
from harness.recognition.signature import PAIRS, signature
from harness.spec import MatchSpec


def _arc_portion(contour_mm, start_deg, span_deg):
    """Boundary points of a contour between two polar angles, as a reconstruction would see them."""
    angles = np.degrees(np.arctan2(contour_mm[:, 1], contour_mm[:, 0]))
    chosen = contour_mm[((angles - start_deg) % 360) <= span_deg]
    order = np.argsort((np.degrees(np.arctan2(chosen[:, 1], chosen[:, 0])) - start_deg) % 360)
    return chosen[order]


def _reconstruction(contour_mm, spans=((160, 35), (-20, 35)), noise=0.0, seed=0, turn_deg=0.0, shift=(0.0, 0.0)):
    """Two portions of ``contour_mm`` (mm), turned and shifted, in metres, with arc coordinates."""
    rng = np.random.default_rng(seed)
    c, s = np.cos(np.radians(turn_deg)), np.sin(np.radians(turn_deg))
    out = []
    for start, span in spans:
        pts = _arc_portion(contour_mm, start, span)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        pts = pts @ np.array([[c, s], [-s, c]]) + np.array(shift) + rng.normal(0, noise, pts.shape)
        out.append((pts / 1000.0, arc / 1000.0))
    (f1, a1), (f2, a2) = out
    return Reconstruction("test", f1, f2, a1, a2)


@pytest.fixture(scope="module")
def library():
    models = {name: shapes.build_shape(kind, params)[0].points for name, kind, params in (
        ("cylinder", "cylinder", {}), ("ellipse", "ellipse", {}), ("object-1", "object-1", {}),
        ("big-circle", "cylinder", {"r": 47.0}), ("wide-ellipse", "ellipse", {"a": 40.0, "b": 28.0}),
        ("squircle", "superellipse", {"a": 36.0, "b": 30.0, "n": 4.0}))}
    return models, ModelIndex.build(models)


def test_the_six_invariants_are_the_distances_between_the_extremes():
    sig = signature(_reconstruction(shapes.cylinder()))
    for (a, b), value in zip(PAIRS, sig.invariants):
        assert value == pytest.approx(np.linalg.norm(sig.extremes[a] - sig.extremes[b]))
    assert sig.arc1 == pytest.approx(np.radians(35) * 40.0, rel=0.05)


@pytest.mark.parametrize("name", ["cylinder", "ellipse", "object-1", "wide-ellipse", "squircle"])
def test_a_noisy_portion_of_each_model_is_recognised_wherever_it_lies(library, name):
    models, index = library
    recon = _reconstruction(models[name], noise=0.15, seed=3, turn_deg=37.0, shift=(12.0, -5.0))
    result = match(signature(recon), index)
    assert result.recognized == name, [c.to_dict() for c in result.candidates]


def test_a_mirrored_object_is_recognised_as_mirrored():
    """A prism put in the hand upside down shows its contour mirrored."""
    from shapely.geometry import Polygon

    fin = np.array(Polygon([(0, 0), (70, 0), (55, 35), (12, 48)]).buffer(8, quad_segs=32).exterior.coords)[:-1]
    fin = shapes.resample_closed(shapes.make_contour(fin).points, 512)
    index = ModelIndex.build({"fin": fin, "cylinder": shapes.cylinder()})
    flipped = shapes.make_contour(fin * np.array([-1.0, 1.0])).points
    straight = match(signature(_reconstruction(fin, noise=0.1)), index)
    mirrored = match(signature(_reconstruction(flipped, noise=0.1)), index)
    assert straight.recognized == "fin" and not straight.candidates[0].mirrored
    assert mirrored.recognized == "fin" and mirrored.candidates[0].mirrored


def test_fig_7c_invariants_fit_but_the_local_comparison_rejects():
    """A model through the same four extreme points with straight sides between them (Fig. 7c's
    false positive): the distance invariants all match; R^2 rejects it."""
    recon = _reconstruction(shapes.cylinder(), noise=0.05)
    sig = signature(recon)
    impostor = shapes.make_contour(_polygon_through(sig.extremes)).points
    index = ModelIndex.build({"impostor": impostor, "cylinder": shapes.cylinder()})
    hits_both = match(sig, index)
    assert [c.name for c in hits_both.candidates] == ["cylinder"]
    # ... and against the impostor alone the object is unknown, although its invariants fit
    from harness.recognition.signature import invariants_of

    alone = ModelIndex.build({"impostor": impostor})
    nearest = np.array([impostor[np.argmin(np.linalg.norm(impostor - p, axis=1))] for p in sig.extremes])
    assert np.abs(invariants_of(nearest) - sig.invariants).max() < 0.5
    assert match(sig, alone).recognized is None


def _polygon_through(extremes):
    """A convex polygon whose corners are the four extremes (ordered round their centre)."""
    centre = extremes.mean(axis=0)
    order = np.argsort(np.arctan2(*(extremes - centre).T[::-1]))
    return extremes[order]


def test_an_object_that_is_not_enrolled_is_unknown(library):
    _, index = library
    triangle = shapes.build_shape("polygon", {"n": 3, "r": 45.0, "fillet": 8.0})[0].points
    assert match(signature(_reconstruction(triangle, noise=0.1)), index).recognized is None


def test_contacts_on_rounded_corners_closer_than_the_narrowest_width_still_find_the_model():
    """Two portions on a block's right-hand corners (as fingers holding it near its end touch
    it) lie closer than its narrowest caliper width, which the filter once took as a bound."""
    from harness.recognition.match import _invariant_hits, _min_width

    block = shapes.build_shape("rounded-rect", {"w": 70, "h": 52, "r": 14})[0].points
    index = ModelIndex.build({"block": block})
    sig = signature(_reconstruction(block, spans=((24, 18), (-42, 18))))
    spec = MatchSpec()
    assert sig.invariants[1:5].max() < _min_width(block) - spec.invariant_tol_mm  # below the old bound
    assert len(_invariant_hits(sig, index, spec)) > 0
    assert match(sig, index, spec).recognized == "block"


def test_a_reconstruction_wider_than_the_models_diameter_still_finds_it():
    """At high tactile noise the reconstruction's ends are its least sure points: the 80 mm
    cylinder read 82.6 mm between them. The size gate must not skip the model for that."""
    from harness.recognition.match import _invariant_hits

    circle = shapes.build_shape("cylinder", {"r": 40.0})[0].points
    index = ModelIndex.build({"cylinder-80": circle})
    sig = signature(_reconstruction(circle * 1.035, spans=((150, 40), (-30, 40))))
    spec = MatchSpec()
    assert sig.invariants.max() > 80.0 + spec.invariant_tol_mm  # beyond the diameter and its tolerance
    assert len(_invariant_hits(sig, index, spec)) > 0


def test_candidates_are_ranked_by_score(library):
    models, index = library
    result = match(signature(_reconstruction(models["cylinder"], noise=0.1)), index)
    scores = [c.score for c in result.candidates]
    assert scores == sorted(scores, reverse=True) and all(0 < s <= 1 for s in scores)


@pytest.mark.parametrize("mirrored", [False, True])
def test_a_placement_survives_storage_and_unplace_inverts_place(mirrored, rng):
    from harness.recognition.match import Candidate

    placed = Candidate("c", 0.9, 0.8, 0.1, 0.2, mirrored, 0.7, np.array([3.0, -4.0]))
    back = Candidate.from_dict(placed.to_dict())
    points = rng.normal(size=(20, 2)) * 30
    assert np.allclose(back.place(points), placed.place(points))
    assert np.allclose(back.unplace(back.place(points)), points)


def test_the_turn_slack_grows_as_the_chord_between_p1_and_p2_shrinks():
    """P1 sits on every other model sample, so the two-point placement may be turned by one
    sample over the P1-P2 chord; P3 and P4 far away may miss by that much times their lever."""
    from types import SimpleNamespace

    from harness.recognition.match import START_STRIDE, _turn_slack

    far = np.array([[70.0, -12.0], [72.0, 4.0]])
    short = SimpleNamespace(extremes=np.vstack([[0.0, -4.5], [0.0, 4.5], far]))
    long = SimpleNamespace(extremes=np.vstack([[0.0, -20.0], [0.0, 20.0], far]))
    lever = np.hypot(72.0, 8.5)
    assert _turn_slack(short, 1.0) == pytest.approx(START_STRIDE / 2 * lever / 9.0)
    assert _turn_slack(long, 1.0) < _turn_slack(short, 1.0) / 4


def test_a_finger_that_pivoted_on_a_corner_gives_no_two_point_placement_and_no_nan(library):
    """A sharp corner pressed into a pad does not roll: that finger's boundary is one point, so
    P1 = P2 and the two-point placement has no direction. The invariant filter then places
    nothing on it (the models are charged as unplaced) instead of computing NaN turns."""
    import warnings

    from harness.recognition import probabilistic
    from harness.recognition.likelihood import forced_hits
    from harness.recognition.uncertainty import uniform_scales

    models, index = library
    recon = _reconstruction(models["squircle"])
    corner = np.repeat(recon.f1[:1], 6, axis=0)
    pivoted = Reconstruction("test", corner, recon.f2, np.zeros(6), recon.arc2)
    sig = signature(pivoted)
    assert np.allclose(sig.extremes[0], sig.extremes[1])
    spec = MatchSpec()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a NaN turn warns in numpy's divide and cast
        assert match(sig, index, spec).recognized is None
        scales = uniform_scales(sig, 0.4)
        assert len(forced_hits(sig, scales, index, spec, frozenset(models))) == 0
        posterior = probabilistic.decide([probabilistic.evidence(sig, scales, index, spec)], index, spec)
    assert posterior.recognized is None and np.isfinite(list(posterior.probabilities.values())).all()
