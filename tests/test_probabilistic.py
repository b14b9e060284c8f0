"""The probabilistic matcher on synthetic point sets: a placed model is recovered with a high
posterior, a novel shape is unknown, near ties give low confidence, grasps fuse; the novelty
statistic, the calibration figures and the episode's grasp specs."""

import dataclasses

import numpy as np
import pytest
from test_match import _reconstruction

from harness.episode import grasp_seed, grasp_spec, presentations
from harness.recognition import probabilistic, shapes
from harness.recognition.calibration import calibration_gap, expected_calibration_error, reliability
from harness.recognition.contour_stack import ContourStack
from harness.recognition.likelihood import TIE_NATS, Placement, beats, best_of, placements_near, student_t_logpdf
from harness.recognition.match import ModelIndex
from harness.recognition.novelty import is_novel, window_statistic
from harness.recognition.posterior import UNKNOWN, fuse, grasp_evidence, missing_log_likelihood
from harness.recognition.signature import signature
from harness.recognition.uncertainty import localisation_mm, point_scales
from harness.spec import MatchSpec, SensorSpec, TrialSpec

SPEC = MatchSpec()


def _shape(kind, **params):
    return shapes.build_shape(kind, params)[0].points


def _posterior(index, contour, seed=0, noise=0.15, spans=((160, 35), (-20, 35)), turn=25.0):
    recon = _reconstruction(contour, spans=spans, noise=noise, seed=seed, turn_deg=turn, shift=(3.0, -2.0))
    grasp = probabilistic.evidence(signature(recon), point_scales(recon, SPEC), index, SPEC)
    return probabilistic.decide([grasp], index, SPEC), grasp


@pytest.fixture(scope="module")
def catalogue():
    models = {"cylinder": _shape("cylinder"), "ellipse": _shape("ellipse"), "object-1": _shape("object-1"),
              "rrect": _shape("rounded-rect", w=70, h=45, r=10), "hexagon": _shape("polygon", n=6, r=40, fillet=6),
              "bean": _shape("bean")}
    return models, ModelIndex.build(models)


@pytest.mark.parametrize("name", ["cylinder", "ellipse", "object-1", "rrect", "hexagon", "bean"])
def test_a_placed_model_with_noise_is_recovered_with_a_high_posterior(catalogue, name):
    models, index = catalogue
    posterior, _ = _posterior(index, models[name], seed=3)
    assert posterior.recognized == name
    assert posterior.confidence >= SPEC.confidence
    assert posterior.top == (name, posterior.probabilities[name])


def test_a_novel_shape_is_unknown_with_its_candidates_still_listed(catalogue):
    _, index = catalogue
    squircle = _shape("rounded-rect", w=60, h=60, r=6)  # not enrolled; a flat with corners
    posterior, grasp = _posterior(index, squircle, spans=((120, 60), (-60, 60)))
    assert posterior.recognized is None
    assert posterior.top[0] == UNKNOWN and posterior.confidence == posterior.probabilities[UNKNOWN]
    assert grasp.placements  # the index still placed some models: they are ranked, not recognised


def test_a_near_tie_gives_low_confidence_and_no_answer():
    models = {"a": _shape("ellipse", a=30.0, b=20.0), "b": _shape("ellipse", a=30.05, b=20.0)}
    index = ModelIndex.build(models)
    posterior, _ = _posterior(index, models["a"], noise=0.2)
    assert posterior.recognized is None
    assert max(posterior.probabilities["a"], posterior.probabilities["b"]) < SPEC.confidence
    assert posterior.probabilities["a"] + posterior.probabilities["b"] > 0.5  # an ellipse, which is unclear


def test_fusing_grasps_sums_the_evidence(catalogue):
    models, index = catalogue
    one, first = _posterior(index, models["ellipse"], seed=1, noise=0.3)
    _, second = _posterior(index, models["ellipse"], seed=2, noise=0.3, spans=((60, 35), (240, 35)), turn=-40.0)
    both = probabilistic.decide([first, second], index, SPEC)
    assert both.grasps == 2
    assert both.probabilities["ellipse"] >= one.probabilities["ellipse"]
    log_odds = lambda p: np.log(p["ellipse"]) - np.log(max(p[UNKNOWN], 1e-300))  # noqa: E731
    assert log_odds(both.probabilities) > log_odds(one.probabilities)


def test_a_model_that_fails_the_novelty_test_passes_its_mass_to_unknown(catalogue):
    models, index = catalogue
    strict = dataclasses.replace(SPEC, novelty_max=1e-6)
    recon = _reconstruction(models["cylinder"], noise=0.15, seed=4)
    grasp = probabilistic.evidence(signature(recon), point_scales(recon, strict), index, strict)
    posterior = probabilistic.decide([grasp], index, strict)
    assert posterior.recognized is None and "cylinder" in posterior.novel
    assert posterior.probabilities["cylinder"] == 0.0 and posterior.top == (UNKNOWN, posterior.probabilities[UNKNOWN])


def test_the_top_k_posterior_lists_at_most_k_models_and_unknown(catalogue):
    models, index = catalogue
    posterior, _ = _posterior(index, models["bean"])
    top = posterior.top_k(2)
    assert len(top) <= 3 and UNKNOWN in top
    assert abs(sum(posterior.probabilities.values()) + posterior.unplaced - 1.0) < 1e-9


def test_the_window_statistic_finds_a_local_misfit_that_a_mean_would_dilute():
    spec = dataclasses.replace(SPEC, novelty_window_mm=5.0, novelty_max=6.0)
    quiet = np.full(200, 0.8)
    bump = quiet.copy()
    bump[100:110] = 3.0  # 5 mm where the model has no such shape
    assert window_statistic(quiet, spec) == pytest.approx(0.64)
    assert window_statistic(bump, spec) == pytest.approx(9.0)
    assert np.mean(bump ** 2) < 1.2  # the global mean hardly moves
    assert is_novel(bump, quiet, spec) and not is_novel(quiet, quiet, spec)
    one_outlier = quiet.copy()
    one_outlier[50] = 40.0  # a single wild point is capped
    assert not is_novel(one_outlier, quiet, spec)


def test_the_contour_stack_measures_to_the_segments_not_the_vertices_each_set_on_its_own_contour():
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    far = square + 1000.0  # the same square elsewhere: a set placed on it must not see this one
    stack = ContourStack([far, square])
    points = np.array([[[5.0, 1.0], [12.0, 5.0]], [[1005.0, 1001.0], [1012.0, 1005.0]]])
    d, foot, along = stack.feet(points, np.array([1, 0]))
    assert d == pytest.approx(np.array([[1.0, 2.0], [1.0, 2.0]]))
    assert foot[0] == pytest.approx(np.array([[5.0, 0.0], [10.0, 5.0]]))
    assert foot[1] == pytest.approx(np.array([[1005.0, 1000.0], [1010.0, 1005.0]]))
    assert along[0] == pytest.approx(np.array([[1.0, 0.0], [0.0, 1.0]]))  # the way the contour runs
    d_only, _, none = stack.feet(points[:1], np.array([0]), tangent=False)  # placed on the far square: the lift keeps the near one out
    assert none is None and d_only[0] == pytest.approx([np.hypot(995.0, 999.0), np.hypot(988.0, 995.0)])


def test_the_sensor_noise_widens_the_localisation_scale():
    quiet = localisation_mm(SensorSpec(noise_counts=0.0, dead_cell_fraction=0.0))
    default = localisation_mm(SensorSpec())
    high = localisation_mm(SensorSpec(noise_counts=10.0, dead_cell_fraction=0.01))
    assert quiet == 0.0 < default < high


def test_reliability_bins_and_the_expected_calibration_error():
    confidence = [0.95, 0.95, 0.15, 0.15]
    right = [True, True, False, True]
    bins = reliability(confidence, right, bins=10)
    assert [b.count for b in bins if b.count] == [2, 2]
    assert bins[1].share_right == 0.5 and bins[9].share_right == 1.0
    assert expected_calibration_error(confidence, right) == pytest.approx(0.5 * 0.05 + 0.5 * 0.35)
    assert calibration_gap(confidence, right) == pytest.approx(abs(0.55 - 0.75))


def test_grasp_specs_turn_the_object_a_quarter_then_the_diagonal_and_are_reproducible():
    spec = TrialSpec()
    assert grasp_spec(spec, 0) is spec and grasp_seed(5, 0) == 5 and grasp_seed(5, 1) != grasp_seed(5, 2)
    assert grasp_spec(spec, 1).placement.orientation_deg == 90.0 == grasp_spec(spec, 1).placement.orientation_deg
    assert grasp_spec(spec, 1, attempt=1).placement.orientation_deg == 60.0  # the next way, if 90 does not fit
    assert grasp_spec(spec, 2).placement.orientation_deg == 45.0
    first = [presentations(k)[0] % 180.0 for k in range(8)]
    assert len(set(first)) == 8  # each of the first eight grasps faces a new direction
    assert presentations(8) == tuple((t + 180.0) % 360.0 for t in presentations(1))


def test_correlated_grasps_count_less_than_independent_ones(catalogue):
    models, index = catalogue
    _, grasp = _posterior(index, models["ellipse"], seed=5, noise=0.3)
    log_odds = lambda p: np.log(p["ellipse"]) - np.log(p[UNKNOWN])  # noqa: E731
    one = probabilistic.decide([grasp], index, SPEC).probabilities
    independent = probabilistic.decide([grasp, grasp], index, dataclasses.replace(SPEC, grasp_correlation=0.0))
    same = probabilistic.decide([grasp, grasp], index, dataclasses.replace(SPEC, grasp_correlation=1.0))
    prior = np.log(SPEC.prior_unknown) - np.log((1 - SPEC.prior_unknown) / index.models)
    evidence = log_odds(one) + prior  # the likelihood ratio of one grasp
    assert log_odds(independent.probabilities) + prior == pytest.approx(2 * evidence, rel=1e-6)
    assert log_odds(same.probabilities) + prior == pytest.approx(evidence, rel=1e-6)


def test_a_model_the_filter_dropped_in_one_grasp_is_placed_there_by_a_second_look(catalogue):
    """Grasp 2's evidence without the ellipse (as when the fast filter drops the right model):
    the second look places it from grasp 2's own points, as well as the full search did, and the
    fused posterior is that of the two full grasps; evidence kept without its source cannot."""
    models, index = catalogue
    _, first = _posterior(index, models["ellipse"], seed=1, noise=0.3)
    _, second = _posterior(index, models["ellipse"], seed=2, noise=0.3, spans=((60, 35), (240, 35)), turn=-40.0)
    dropped = dataclasses.replace(second, placements={n: p for n, p in second.placements.items() if n != "ellipse"})
    looked = probabilistic.second_look([first, dropped], index, SPEC)
    assert looked[1].placements["ellipse"].log_likelihood == pytest.approx(second.placements["ellipse"].log_likelihood,
                                                                           abs=0.05)
    fused = probabilistic.decide([first, dropped], index, SPEC)
    assert fused.probabilities["ellipse"] == pytest.approx(probabilistic.decide([first, second], index, SPEC)
                                                           .probabilities["ellipse"], abs=0.01)
    blind = dataclasses.replace(dropped, source=None)
    assert "ellipse" not in probabilistic.second_look([first, blind], index, SPEC)[1].placements


def _turned_grasp(index, contour, turn_deg, seed, turn_known=True):
    """One grasp of ``contour`` presented turned by ``turn_deg``: the fingers touch the same two
    places of the hand, so they see the object's boundary ``turn_deg`` further round, turned."""
    recon = _reconstruction(contour, spans=((160 - turn_deg, 35), (-20 - turn_deg, 35)), noise=0.1, seed=seed,
                            turn_deg=turn_deg, shift=(3.0, -2.0))
    return probabilistic.evidence(signature(recon), point_scales(recon, SPEC), index, SPEC,
                                  turn_deg=turn_deg if turn_known else None)


def test_an_ellipse_that_fits_each_grasp_of_a_circle_alone_does_not_fit_them_turned():
    """A 40 mm circle grasped twice, turned 90 deg between: a 45 x 40 ellipse fits each grasp on
    its own (its 40 mm width across the fingers each time), but not both with the turn between
    them, which the circle does. With the turns unknown the two stay confused; with them the
    circle gains and the ellipse loses. The ellipse itself, grasped the same way, keeps its fit."""
    models = {"circle": _shape("cylinder", r=20.0), "ellipse": _shape("ellipse", a=22.5, b=20.0)}
    index = ModelIndex.build(models)
    for truth, other in (("circle", "ellipse"), ("ellipse", "circle")):
        blind = [_turned_grasp(index, models[truth], t, seed, turn_known=False) for t, seed in ((0.0, 1), (90.0, 2))]
        known = [_turned_grasp(index, models[truth], t, seed) for t, seed in ((0.0, 1), (90.0, 2))]
        independent = probabilistic.decide(blind, index, SPEC).probabilities
        coupled = probabilistic.decide(known, index, SPEC).probabilities
        if truth == "circle":
            assert all(other in g.placements for g in blind)  # the ellipse fits each grasp alone
            assert coupled[other] < 0.5 * independent[other] and coupled[truth] > independent[truth]
        assert coupled[truth] >= independent[truth] - 0.02
    off = dataclasses.replace(SPEC, turn_tolerance_deg=0.0)
    assert probabilistic.turn_consistent(known, index, off) is known


def _normals_of_passes(wander_deg, bins=8):
    """A straight stretch read in three passes over ``bins`` 0.5 mm bins, the passes' pad normals
    turned by -``wander_deg``, 0 and +``wander_deg`` (the object's outward normal is +y)."""
    from harness.recognition.reconstruct import Reconstruction, TrialSteps

    arc = np.tile((np.arange(bins) + 0.5) * 0.5e-3, 3)
    turn = np.radians(np.repeat([-wander_deg, 0.0, wander_deg], bins))
    pad = np.stack([np.sin(turn), -np.cos(turn)], -1)  # the pad faces the object: -(its normal)
    points = np.stack([arc, np.zeros_like(arc)], -1)
    zeros = np.zeros(len(arc))
    steps = TrialSteps(points, points, pad, pad, zeros, zeros, zeros, points, zeros, zeros, None)
    return Reconstruction("test", points, points, arc, arc), steps


def test_normals_that_disagree_between_passes_get_a_wider_scale():
    from harness.recognition.normals import object_normals

    steady = object_normals(*_normals_of_passes(0.0), SPEC)
    wandering = object_normals(*_normals_of_passes(12.0), SPEC)
    assert steady.curve1 == pytest.approx(np.tile([0.0, 1.0], (8, 1)), abs=1e-9)
    assert steady.scale1_deg == pytest.approx(np.full(8, SPEC.sigma_normal_deg))
    # samples at -12, 0 and +12 deg: an RMS spread of 12 sqrt(2/3) deg, times spread_weight
    spread = 12.0 * np.sqrt(2.0 / 3.0)
    assert wandering.curve1 == pytest.approx(np.tile([0.0, 1.0], (8, 1)), abs=1e-9)
    assert wandering.scale1_deg == pytest.approx(np.full(8, np.hypot(SPEC.sigma_normal_deg, SPEC.spread_weight * spread)))


def test_a_placement_standardises_each_normal_by_its_own_scale(catalogue):
    from harness.recognition.likelihood import best_placements
    from harness.recognition.normals import MeasuredNormals

    _, index = catalogue
    recon = _reconstruction(_shape("ellipse"), noise=0.05, turn_deg=25.0)
    sig = signature(recon)
    scales = point_scales(recon, SPEC)
    k1, k2 = len(sig.curve1), len(sig.curve2)
    up = (np.tile([0.0, 1.0], (k1, 1)), np.tile([0.0, 1.0], (k2, 1)))  # wrong on purpose: far off
    narrow = MeasuredNormals(*up, np.full(k1, 5.0), np.full(k2, 5.0))
    wide = MeasuredNormals(*up, np.full(k1, 10.0), np.full(k2, 10.0))
    a = best_placements(sig, scales, index, SPEC, narrow)["ellipse"]
    b = best_placements(sig, scales, index, SPEC, wide)["ellipse"]
    assert b.rotation == a.rotation  # ICP places by the positions alone
    assert b.a1 == pytest.approx(a.a1 / 2.0) and b.a2 == pytest.approx(a.a2 / 2.0)
    assert b.log_likelihood > a.log_likelihood


def _egg_grasps():
    """Two grasps of an unenrolled egg 100 mm long (object-1, r1 40, r2 22, c 38), against an
    80 mm circle and the Table II ellipse: the first across its round end, which the circle
    fits; the second, turned 90 deg, across its length, which no 80 mm circle does."""
    egg = _shape("object-1", r1=40, r2=22, c=38)
    models = {"circle": _shape("cylinder", r=40.0), "ellipse": _shape("ellipse")}
    index = ModelIndex.build(models)
    grasps = []
    for spans, turn, seed in ((((70, 40), (250, 40)), 0.0, 1), (((-20, 30), (160, 30)), 90.0, 2)):
        recon = _reconstruction(egg, spans=spans, noise=0.1, seed=seed, turn_deg=turn, shift=(3.0, -2.0))
        grasps.append(probabilistic.evidence(signature(recon), point_scales(recon, SPEC), index, SPEC, turn_deg=turn))
    return index, grasps


def test_a_model_no_grasp_filter_places_is_placed_anyway_and_charged_its_fit():
    """The circle fits the first grasp and passes no filter in the second (its extremes are 95 mm
    apart). The second look places it there from the best starts of all, far off, and the fused
    posterior charges that fit instead of the penalty for a model the filter missed."""
    index, (first, second) = _egg_grasps()
    assert "circle" in first.placements and "circle" not in second.placements
    looked = probabilistic.second_look([first, second], index, SPEC)
    forced = looked[1].placements["circle"]
    assert forced.log_likelihood < second.unknown_log_likelihood - SPEC.missing_penalty - 10
    posterior = probabilistic.decide([first, second], index, SPEC)
    assert posterior.recognized is None and posterior.probabilities["circle"] < 0.01


def test_a_grasp_without_a_turn_consistent_placement_charges_the_worse_of_its_fit_and_the_penalty(monkeypatch):
    """Where no placement agrees with the turn, a model is charged its own placement when that
    fits worse than the penalty for a missing one; otherwise it counts as missing."""
    index, grasps = _egg_grasps()
    looked = probabilistic.second_look(grasps, index, SPEC)
    monkeypatch.setattr(probabilistic, "placements_near", lambda *args, **kwargs: [None] * len(args[5]))
    consistent = probabilistic.turn_consistent(looked, index, SPEC)
    # the circle, referenced on the first grasp, keeps its far-off placement in the second
    assert consistent[1].placements["circle"] is looked[1].placements["circle"]
    harsh = [dataclasses.replace(e, missing=-1e9) for e in looked]  # a charge worse than any fit
    assert "circle" not in probabilistic.turn_consistent(harsh, index, SPEC)[1].placements


def _placement(name: str, log_likelihood: float) -> Placement:
    return Placement(name, 0, 0.0, np.zeros(2), np.zeros(2), np.zeros(2), log_likelihood, 0.1)


def test_a_missing_model_is_charged_no_more_than_the_grasp_can_tell():
    """The charge is ``missing_penalty`` below unknown, or, on a grasp of a few points, the
    margin a perfect fit of them would have over unknown, whichever is less."""
    per_point = (student_t_logpdf(np.array(0.0), SPEC.t_dof) - student_t_logpdf(np.array(SPEC.unknown_z), SPEC.t_dof))
    few = grasp_evidence({}, 4, SPEC)
    assert few.missing == pytest.approx(few.unknown_log_likelihood - 4 * per_point / SPEC.points_per_dof)
    assert few.unknown_log_likelihood - few.missing < SPEC.missing_penalty / 4
    many = grasp_evidence({}, 200, SPEC)
    assert many.missing == pytest.approx(many.unknown_log_likelihood - SPEC.missing_penalty)
    assert missing_log_likelihood(200, many.unknown_log_likelihood, SPEC) == many.missing


def test_a_grasp_that_tells_nothing_leaves_unknown_at_its_prior():
    """Four points that two of 40 models fit as well as unknown: the 38 the filter left out keep
    their prior mass (``unplaced``, less the small charge the grasp allows) instead of handing it
    to unknown, which stays near its prior (it was at 0.83 when they were left out of the
    normalisation); every model and unknown together sum to 1."""
    u = grasp_evidence({}, 4, SPEC).unknown_log_likelihood
    grasp = grasp_evidence({"a": _placement("a", u + 0.1), "b": _placement("b", u - 0.1)}, 4, SPEC)
    posterior = fuse([grasp], 40, SPEC)
    assert posterior.recognized is None
    odds = lambda p: p / (1.0 - p)  # noqa: E731
    assert 1.0 <= odds(posterior.probabilities[UNKNOWN]) / odds(SPEC.prior_unknown) < 2.0  # 0.83 was x 20 at 0.2
    assert posterior.unplaced > 0.5
    assert sum(posterior.probabilities.values()) + posterior.unplaced == pytest.approx(1.0)


def test_of_placements_that_tie_within_float_noise_the_first_found_is_kept():
    """A symmetric model fits a grasp as well turned by pi or mirrored, to 1e-13: which of those
    is kept must not hang on the order of the arithmetic, so the first stays unless another is
    better by more than ``TIE_NATS``."""
    first, noise, clearly = _placement("ellipse", -6.0), _placement("ellipse", -6.0 + 1e-12), _placement("ellipse", -5.9)
    assert best_of([first, noise]) is first and best_of([noise, first]) is noise
    assert best_of([first, noise, clearly]) is clearly and best_of([]) is None
    assert beats(first, None) and not beats(noise, first) and beats(clearly, first)
    assert TIE_NATS < 1e-6  # far below any difference the posterior could tell


def test_placements_near_one_grasp_together_are_each_as_placed_alone():
    """An episode asks every model's placement near each reference at once; refined together,
    each must be the one it finds for that request alone."""
    index, (first, second) = _egg_grasps()
    looked = probabilistic.second_look([first, second], index, SPEC)[1]
    tolerance = np.radians(SPEC.turn_tolerance_deg)
    requests = [(p.row, p.rotation + offset, p if offset == 0.0 else None)
                for p in looked.placements.values() for offset in (0.0, 0.3, np.pi / 2)]
    together = placements_near(*looked.source[:2], index, SPEC, looked.source[2], requests, tolerance)
    alone = [placements_near(*looked.source[:2], index, SPEC, looked.source[2], [request], tolerance)[0]
             for request in requests]
    assert sum(p is not None for p in alone) >= len(looked.placements)  # most requests are placed
    for a, b in zip(together, alone):
        assert (a is None) == (b is None)
        if a is not None:
            assert (a.row, a.log_likelihood, a.rotation) == pytest.approx((b.row, b.log_likelihood, b.rotation), abs=1e-9)
