"""The exhaustive placement search within a rotation window, and the episode's pass that uses it
(``probabilistic.search_leaders``): synthetic grasps of known shapes at known placements."""

import dataclasses

import numpy as np
from test_match import _reconstruction

from harness.recognition import probabilistic, shapes
from harness.recognition.likelihood import _wrap
from harness.recognition.match import ModelIndex
from harness.recognition.signature import signature
from harness.recognition.uncertainty import point_scales
from harness.recognition.window_search import search, search_near
from harness.spec import MatchSpec

SPEC = MatchSpec()
#: The episode's search on two grasps (by default it waits for ``search_min_grasps``).
EARLY = dataclasses.replace(SPEC, search_min_grasps=2, search_margin=0.0)


def _shape(kind, **params):
    return shapes.build_shape(kind, params)[0].points


def _grasp(contour, turn_deg, seed=1, index=None):
    """A grasp of ``contour`` presented turned by ``turn_deg`` (the points are the model's turned
    by ``turn_deg``, so its placement rotation is -``turn_deg``): its signature, scales, the
    index (``contour`` alone if none is given) and its evidence."""
    recon = _reconstruction(contour, spans=((160 - turn_deg, 35), (-20 - turn_deg, 35)), noise=0.1, seed=seed,
                            turn_deg=turn_deg, shift=(3.0, -2.0))
    index = index or ModelIndex.build({"m": contour})
    sig, scales = signature(recon), point_scales(recon, SPEC)
    return sig, scales, index, probabilistic.evidence(sig, scales, index, SPEC, turn_deg=turn_deg)


def test_the_search_finds_the_placement_in_the_window_from_a_rotation_twenty_degrees_off():
    contour = _shape("rounded-rect", w=70, h=45, r=10)
    sig, scales, index, _ = _grasp(contour, 35.0)
    found = search_near(sig, scales, index, SPEC, None, 0, np.radians(-35.0 + 20.0), np.radians(30.0))
    assert found is not None
    assert abs(np.degrees(_wrap(found.rotation + np.radians(35.0)))) < 2.0
    assert found.fit_rms_mm < 0.3


def test_every_placement_the_search_returns_lies_in_its_window():
    contour = _shape("object-1")
    sig, scales, index, _ = _grasp(contour, 10.0)
    centre, tolerance = np.radians(-10.0 + 90.0), np.radians(10.0)
    for placed in search(sig, scales, index, SPEC, None, 0, centre, tolerance, keep=3):
        assert abs(_wrap(placed.rotation - centre)) < tolerance


def test_over_the_whole_circle_a_symmetric_shape_gives_both_halves_as_hypotheses():
    """An ellipse fits a grasp turned by 180 deg as well: both ways come back, apart."""
    contour = _shape("ellipse", a=37.0, b=20.0)
    sig, scales, index, _ = _grasp(contour, 20.0)
    found = search(sig, scales, index, SPEC, None, 0, 0.0, np.pi, keep=3)
    rotations = sorted(np.degrees(p.rotation) % 360.0 for p in found[:2])
    assert len(found) >= 2
    assert abs((rotations[1] - rotations[0]) - 180.0) < 3.0
    assert max(p.fit_rms_mm for p in found[:2]) < 0.3


def test_a_leading_model_left_without_its_placement_in_one_grasp_gets_it_back():
    """Grasp 2 turned by 90 deg with the model's placement taken away (as when the index offers
    no start near it): the search places it there, turned by the 90 deg from grasp 1's, and the
    model's fit there beats unknown; with ``search_models`` = 0, with the turns unknown, and with
    fewer grasps than ``search_min_grasps`` or a gain under ``search_margin``, nothing changes."""
    contour = _shape("rounded-rect", w=70, h=45, r=10)
    models = {"rrect": contour, "circle": _shape("cylinder", r=30.0)}
    index = ModelIndex.build(models)
    grasps = [_grasp(contour, turn, seed, index)[3] for turn, seed in ((0.0, 1), (90.0, 2))]
    dropped = [grasps[0], dataclasses.replace(grasps[1], placements={
        n: p for n, p in grasps[1].placements.items() if n != "rrect"})]
    assert probabilistic.search_leaders(dropped, index, SPEC) is dropped  # two grasps: too few by default
    searched = probabilistic.search_leaders(dropped, index, EARLY)
    placed = searched[1].placements["rrect"]
    assert abs(np.degrees(_wrap(placed.rotation - (searched[0].placements["rrect"].rotation - np.pi / 2)))) < 5.0
    assert placed.log_likelihood > searched[1].unknown_log_likelihood
    off = dataclasses.replace(EARLY, search_models=0)
    assert probabilistic.search_leaders(dropped, index, off) is dropped
    demanding = dataclasses.replace(EARLY, search_margin=1e6)  # no gain is worth that much
    assert probabilistic.search_leaders(dropped, index, demanding) is dropped
    blind = [dataclasses.replace(g, turn_deg=None) for g in dropped]
    assert probabilistic.search_leaders(blind, index, EARLY) is blind


def test_the_search_never_lowers_a_models_total_and_keeps_its_turns():
    """Two grasps of an ellipse 90 deg apart: whatever the search replaces, the model's total
    log-likelihood does not fall, and its placements stay 90 deg apart (up to the ellipse's
    half-turn symmetry)."""
    contour = _shape("ellipse", a=37.0, b=20.0)
    index = ModelIndex.build({"ellipse": contour, "circle": _shape("cylinder", r=25.0)})
    grasps = [_grasp(contour, turn, seed, index)[3] for turn, seed in ((0.0, 1), (90.0, 2))]
    consistent = probabilistic.turn_consistent(grasps, index, SPEC)
    searched = probabilistic.search_leaders(consistent, index, EARLY)
    total = lambda gs: sum(g.placements["ellipse"].log_likelihood for g in gs)  # noqa: E731
    assert total(searched) >= total(consistent) - 1e-9
    first, second = (g.placements["ellipse"].rotation for g in searched)
    assert abs(np.degrees(_wrap(2 * (first - second - np.pi / 2))) / 2) < 5.0
