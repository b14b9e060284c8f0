"""``harness.decision_frontier``: at the spec's own settings the sweep decides as the matcher does,
each setting moves the answers the way it should, no setting names more than the ceiling, and the
front keeps only rows nothing beats; ``zoo_bench frontier`` on stored trials agrees with
``evaluate``."""

import dataclasses

import numpy as np
import pytest
from test_match import _reconstruction

from harness import zoo_bench
from harness.decision_frontier import Episode, Grid, ceiling, pareto, placed_episodes, rescored, summary, sweep
from harness.recognition import probabilistic, shapes
from harness.recognition.likelihood import Placement
from harness.recognition.match import ModelIndex
from harness.recognition.posterior import GraspEvidence, grasp_evidence
from harness.recognition.signature import signature
from harness.recognition.uncertainty import point_scales
from harness.spec import MatchSpec

SPEC = MatchSpec()
#: The spec's own decision, and nothing else.
OWN = Grid(temper_factor=(1.0,), unknown_z=(SPEC.unknown_z,), prior_unknown=(SPEC.prior_unknown,),
           confidence=(SPEC.confidence,), novelty_max=(SPEC.novelty_max,))


def _shape(kind, **params):
    return shapes.build_shape(kind, params)[0].points


def _grasp(index, contour, seed, spans, turn):
    recon = _reconstruction(contour, spans=spans, noise=0.2, seed=seed, turn_deg=turn, shift=(3.0, -2.0))
    return probabilistic.evidence(signature(recon), point_scales(recon, SPEC), index, SPEC)


@pytest.fixture(scope="module")
def setting():
    models = {"cylinder": _shape("cylinder"), "ellipse": _shape("ellipse"),
              "rrect": _shape("rounded-rect", w=70, h=45, r=10), "hexagon": _shape("polygon", n=6, r=40, fillet=6)}
    index = ModelIndex.build(models)
    shown = {**models, "squircle": _shape("rounded-rect", w=60, h=60, r=6), "wide": _shape("ellipse", a=40, b=28)}
    grouped = {name: [[_grasp(index, contour, seed, ((160, 25), (-20, 25)), 25.0),
                       _grasp(index, contour, seed + 10, ((70, 25), (250, 25)), -40.0)] for seed in (1, 2)]
               for name, contour in shown.items()}
    return grouped, index, placed_episodes(grouped, set(models), index, SPEC)


def test_at_the_specs_own_settings_the_sweep_decides_as_the_matcher_does(setting):
    grouped, index, episodes = setting
    [row] = sweep(episodes, index.models, SPEC, OWN)
    answers = [(name, probabilistic.decide(grasps, index, SPEC).recognized)
               for name, stored in grouped.items() for grasps in stored]
    enrolled = set(index.names)
    assert row["named"] == sum(1 for n, a in answers if n in enrolled and a == n)
    assert row["rejected"] == sum(1 for n, a in answers if n not in enrolled and a is None)
    assert row["wrong"] == sum(1 for n, a in answers if n in enrolled and a not in (None, n))
    assert summary(episodes, [row], SPEC)["at_the_specs_settings"] == row


def test_a_larger_unknown_prior_or_threshold_names_no_more_and_rejects_no_fewer(setting):
    _, index, episodes = setting
    rows = sweep(episodes, index.models, SPEC, dataclasses.replace(
        OWN, prior_unknown=(0.01, 0.25, 0.99), confidence=(0.5, 0.95, 0.999999)))
    for key in ("prior_unknown", "confidence"):
        other = "confidence" if key == "prior_unknown" else "prior_unknown"
        for fixed in {r[other] for r in rows}:
            line = sorted((r for r in rows if r[other] == fixed), key=lambda r: r[key])
            assert [r["named"] for r in line] == sorted((r["named"] for r in line), reverse=True)
            assert [r["rejected"] for r in line] == sorted(r["rejected"] for r in line)
    loose = next(r for r in rows if r["prior_unknown"] == 0.01 and r["confidence"] == 0.5)
    strict = next(r for r in rows if r["prior_unknown"] == 0.99 and r["confidence"] == 0.999999)
    assert loose["named"] > strict["named"] and strict["rejected"] == 4  # both settings act


def test_without_a_novelty_test_no_setting_names_more_than_the_ceiling(setting):
    _, index, episodes = setting
    rows = sweep(episodes, index.models, SPEC, dataclasses.replace(
        OWN, temper_factor=(0.5, 1.0, 3.0), prior_unknown=(0.01, 0.25), confidence=(0.5, 0.95)))
    top = ceiling(episodes)
    assert 0 < top <= sum(e.enrolled for e in episodes)
    assert max(r["named"] for r in rows) <= top  # the novelty cap equals its threshold: no model is ever novel


def _placement(name, log_likelihood):
    return Placement(name, 0, 0.0, np.zeros(2), np.zeros(3), np.zeros(3), log_likelihood, 0.0)


def test_the_ceiling_counts_the_episodes_whose_own_model_leads_over_all_their_grasps():
    def grasp(**fits):
        return GraspEvidence({n: _placement(n, v) for n, v in fits.items()}, -5.0, 10, -6.0)

    led = Episode("a", True, (grasp(a=-1.0, b=-2.0), grasp(a=-3.0, b=-1.5)))  # a: -4, b: -3.5
    own = Episode("a", True, (grasp(a=-1.0, b=-2.0), grasp(a=-1.0)))  # b is charged -6 where missing
    unknown = Episode("z", False, (grasp(a=-1.0),))
    assert ceiling([led, own, unknown]) == 1


def test_rescoring_scales_every_log_likelihood_as_the_tempering_would():
    grasp = grasp_evidence({"a": _placement("a", -2.0)}, 20, SPEC)
    same = rescored(grasp, 1.0, SPEC)
    assert same.placements["a"].log_likelihood == -2.0 and same.unknown_log_likelihood == grasp.unknown_log_likelihood
    doubled = rescored(grasp, 2.0, dataclasses.replace(SPEC, points_per_dof=SPEC.points_per_dof / 2))
    assert doubled.placements["a"].log_likelihood == -4.0
    assert doubled.unknown_log_likelihood == pytest.approx(2 * grasp.unknown_log_likelihood)
    assert doubled.missing == pytest.approx(doubled.unknown_log_likelihood - SPEC.missing_penalty)


def test_the_front_keeps_the_rows_nothing_beats_on_both_counts():
    rows = [{"named": 5, "rejected": 9}, {"named": 7, "rejected": 9}, {"named": 6, "rejected": 8},
            {"named": 9, "rejected": 7}, {"named": 8, "rejected": 6}, {"named": 9, "rejected": 7}]
    assert [(r["named"], r["rejected"]) for r in pareto(rows)] == [(7, 9), (9, 7)]


def test_the_frontier_of_stored_trials_agrees_with_evaluate(tmp_path):
    path = str(tmp_path / "zoo.sqlite")
    zoo_bench.build(path, seeds=1, grasps=1, workers=1, only=["cylinder", "ellipse"])
    out = zoo_bench.frontier_db(path, SPEC, grasps=1, grid=OWN)
    evaluated = zoo_bench.evaluate_db(path, SPEC, (1,))
    scored = evaluated["probabilistic_grasps_1"]
    assert out["episodes_known"] == scored["ok_known"] == 2 and out["models"] == evaluated["models"]
    assert out["at_the_specs_settings"]["named"] == scored["top1"] and out["settings"] == 1
    assert out["ceiling"] >= scored["top1"]


def test_frontier_refuses_a_database_that_is_not_there_in_one_line(tmp_path, capsys):
    missing = tmp_path / "none.sqlite"
    with pytest.raises(SystemExit) as exit_info:
        zoo_bench.main(["frontier", "--db", str(missing)])
    assert exit_info.value.code == 2 and not missing.exists()
    assert f"no database at {missing}" in capsys.readouterr().err.strip().splitlines()[-1]
