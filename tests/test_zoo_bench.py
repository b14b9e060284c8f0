"""``harness.zoo_bench``: the check set's build, scores by source, the perfect-points oracle, and
bad arguments refused in one line."""

import numpy as np
import pytest

from harness import zoo_bench
from harness.errors import HarnessError
from harness.recognition.reconstruct import Reconstruction, TrialSteps, distance_to_polygon, true_contour_in_start_frame
from harness.recognition import zoo
from harness.storage.catalog import model_names
from harness.storage.db import open_db


def test_a_check_build_runs_check_shapes_against_the_zoo_and_check_catalogue(tmp_path):
    path = str(tmp_path / "check.sqlite")
    out = zoo_bench.build(path, seeds=1, grasps=1, workers=1, only=["u-check-509"], check=True)
    db = open_db(path)
    assert [r["object"] for r in db.query("select object from episodes")] == ["u-check-509"]
    assert out["trials"] == 1 and sum(out["statuses"].values()) == 1
    enrolled = set(model_names(db))
    assert {m.name for m, e in zoo.load_zoo() if e} <= enrolled
    assert {m.name for m, e in zoo.check_models() if e} <= enrolled
    assert not {m.name for m, e in zoo.load_zoo() + zoo.check_models() if not e} & enrolled


def test_scores_by_source_split_the_mesh_sections_from_the_rest():
    """Two groups whose calibration errors cancel over all: the split shows each."""
    rows = [("mesh-503", True, None, 0.9, "unknown", 0.9, 3), ("mesh-503", True, None, 0.9, "unknown", 0.9, 3),
            ("circle-15", True, "circle-15", 0.1, "circle-15", 0.1, 3), ("circle-15", True, "circle-15", 0.1, "circle-15", 0.1, 3)]
    split = zoo_bench.by_source(rows, zoo.mesh_names())
    assert zoo_bench.score_rows(rows)["calibration"]["gap"] < 1e-9
    assert split["mesh"]["ok_known"] == 2 and split["mesh"]["calibration"]["gap"] > 0.8
    assert split["family"]["top1"] == 2 and split["family"]["calibration"]["gap"] > 0.8
    assert "mistakes" not in split["mesh"]
    assert {"mesh-503", "check-509", "u-check-509"} <= zoo.mesh_names() and "circle-15" not in zoo.mesh_names()


@pytest.mark.parametrize("args, says", [
    (["--set", "nosuch=1"], "no 'nosuch'"), (["--set", "confidence=abc"], "must be a float"),
    (["--grasps", "x"], "whole numbers"), (["--set", "confidence=2"], "match.confidence"),
])
def test_evaluate_refuses_bad_arguments_in_one_line(tmp_path, capsys, args, says):
    path = tmp_path / "z.sqlite"
    open_db(str(path))
    with pytest.raises(SystemExit) as stop:
        zoo_bench.main(["evaluate", "--db", str(path), *args])
    err = capsys.readouterr().err.strip()
    assert stop.value.code == 2 and says in err and "Traceback" not in err and len(err.splitlines()) <= 3


def test_evaluate_refuses_a_database_that_is_not_there_and_does_not_create_it(tmp_path, capsys):
    path = tmp_path / "missing.sqlite"
    with pytest.raises(SystemExit) as stop:
        zoo_bench.main(["evaluate", "--db", str(path)])
    assert stop.value.code == 2 and "no database at" in capsys.readouterr().err and not path.exists()


def _steps_with_truth(n: int, truth) -> TrialSteps:
    zeros, flat = np.zeros((n, 2)), np.zeros(n)
    s1 = np.tile([0.004, 0.118], (n, 1))
    return TrialSteps(s1, zeros, zeros, zeros, flat, flat, flat, s1, flat, flat, truth)


def test_the_oracle_puts_every_point_on_the_true_contour_where_it_was_nearest_and_keeps_the_arcs():
    contour = np.array([[-20.0, -10.0], [20.0, -10.0], [20.0, 10.0], [-20.0, 10.0]])  # mm, a 40 x 20 box
    n = 40
    steps = _steps_with_truth(n, np.tile([0.002, 0.12, 0.3], (n, 1)))
    placed = true_contour_in_start_frame(contour, steps)
    rng = np.random.default_rng(3)
    f1 = placed[rng.integers(0, 4, n)] + rng.normal(0.0, 5e-4, (n, 2))  # half a millimetre off
    f2 = placed[rng.integers(0, 4, n)] + rng.normal(0.0, 5e-4, (n, 2))
    arc = np.linspace(0.0, 0.01, n)
    recon = Reconstruction("pose", f1, f2, arc, -arc)
    moved = zoo_bench.on_true_contour(recon, steps, contour.tolist())
    for before, after in ((f1, moved.f1), (f2, moved.f2)):
        assert distance_to_polygon(before, placed).min() > 1e-6  # they were off it
        assert distance_to_polygon(after, placed).max() < 1e-12
        assert np.allclose(np.linalg.norm(after - before, axis=1), distance_to_polygon(before, placed))
    assert moved.arc1 is arc and np.array_equal(moved.arc2, -arc) and moved.method == "pose"


def test_the_oracle_refuses_a_trial_without_the_simulators_truth():
    recon = Reconstruction("pose", np.zeros((3, 2)), np.zeros((3, 2)), np.zeros(3), np.zeros(3))
    with pytest.raises(HarnessError, match="true pose"):
        zoo_bench.on_true_contour(recon, _steps_with_truth(3, None), [[0, 0], [1, 0], [0, 1]])
    steps = _steps_with_truth(3, np.zeros((3, 3)))
    with pytest.raises(HarnessError, match="contour"):
        zoo_bench.on_true_contour(recon, steps, None)


def test_the_coverage_figures_count_each_grasp_of_the_enrolled_shapes_and_bound_what_it_tells():
    from harness.recognition.likelihood import tempered_log_likelihood
    from harness.recognition.posterior import GraspEvidence, best_margin, grasp_evidence
    from harness.spec import MatchSpec

    spec = MatchSpec()

    def grasp(points, placed_name=None):
        return GraspEvidence({placed_name: object()} if placed_name else {}, 0.0, points, 0.0)

    evidence = {1: [(0, grasp(20, "mesh-503"), None), (1, grasp(10), None)], 2: [(0, grasp(40, "circle-15"), None)],
                3: [(0, grasp(30, "u-bean-35"), None)]}
    objects = {1: "mesh-503", 2: "circle-15", 3: "u-bean-35"}
    out = zoo_bench.coverage_by_grasp(evidence, objects, {"mesh-503": None, "circle-15": None}, zoo.mesh_names(), spec)
    assert set(out) == {"mesh", "family"}  # the unknown shape's grasp is not counted
    assert out["mesh"]["0"] == {"grasps": 1, "median_points": 20.0, "own_model_placed": 1,
                                "median_best_margin_nats": round(best_margin(20, spec), 2)}
    assert out["mesh"]["1"]["own_model_placed"] == 0 and out["family"]["0"]["median_points"] == 40.0
    # the bound is what a perfect fit's likelihood has over unknown's, the way a grasp is scored
    unknown = grasp_evidence({}, 20, spec).unknown_log_likelihood
    assert best_margin(20, spec) == pytest.approx(tempered_log_likelihood(np.zeros(20), spec) - unknown)
    assert best_margin(40, spec) == pytest.approx(2 * best_margin(20, spec)) and best_margin(20, spec) > 0
