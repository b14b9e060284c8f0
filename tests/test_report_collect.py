"""From stored trials to a report: what `collect` reads, the Fig. 9 geometry it places, the
picture every trial gets, and `harness report` itself."""

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from harness.recognition.models import find_builtin
from harness.recognition.reconstruct import distance_to_polygon
from harness.report.collect import alpha_track, collect, shape_figure
from harness.runner import run_and_store
from harness.spec import TrialSpec, build
from harness.storage.db import open_db

SHORT = build(TrialSpec, {"manipulation": {"cycles": 1}})


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    path = tmp_path_factory.mktemp("collect") / "harness.sqlite"
    db = open_db(path)
    ids = {name: run_and_store(db, "sim", find_builtin(name), SHORT, 1).trial_id for name in ("cylinder", "ellipse")}
    return path, db, ids


def test_collect_reads_every_trial_with_its_latest_result(stored):
    path, db, ids = stored
    data = collect(db, "t")
    assert sorted(r.id for r in data.trials) == sorted(ids.values())
    for row in data.trials:
        assert row.status == "ok" and row.recognized == row.object and row.method == "smooth"
        assert row.noise == "default"
    assert [r.object for r in collect(db, "t", objects=["ellipse"]).trials] == ["ellipse"]
    assert not collect(db, "t", since="2999-01-01").trials


def test_the_fig_9_geometry_lies_on_the_true_contour_and_the_match_on_top_of_it(stored):
    _, db, ids = stored
    for name, trial_id in ids.items():
        shape = shape_figure(db, trial_id)
        assert shape.recognized == name
        for points in (shape.f1_mm, shape.f2_mm, shape.extremes_mm):
            assert distance_to_polygon(points, shape.model_contour_mm).max() < 1.5
        # the matched model, placed back in the trial's frame, runs through the reconstructed
        # points; away from them (extrapolated from two short arcs) it stays near the true one
        for points in (shape.f1_mm, shape.f2_mm):
            assert distance_to_polygon(points, shape.matched_contour_mm).max() < 1.0
        assert distance_to_polygon(shape.matched_contour_mm, shape.model_contour_mm).max() < 3.0


def test_the_orientation_track_starts_at_zero_and_follows_the_truth(stored):
    _, db, ids = stored
    track = alpha_track(db, ids["cylinder"])
    assert track.true_alpha_deg[0] == pytest.approx(0.0) and len(track.step) > 50
    assert np.sqrt(np.mean((track.alpha_deg - track.true_alpha_deg) ** 2)) < 1.0


def test_every_trial_gets_its_picture_beside_the_record(capsys, tmp_path):
    status, out, err = run_cli(capsys, "trial", "--object", "cylinder", "--cycles", "1", "--json")
    assert status == 0, err
    picture = Path(json.loads(out)["picture"])
    assert picture.parent.parent == tmp_path / "reports" / "trials"
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_two_databases_sharing_a_reports_folder_keep_their_own_pictures(capsys, tmp_path):
    pictures = []
    for name in ("a", "b"):
        status, out, err = run_cli(capsys, "trial", "--object", "cylinder", "--cycles", "1", "--db",
                                   str(tmp_path / f"{name}.sqlite"), "--json")
        assert status == 0, err
        record = json.loads(out)
        assert record["trial_id"] == 1
        pictures.append(Path(record["picture"]))
    assert pictures[0] != pictures[1] and all(p.is_file() for p in pictures)


def test_harness_report_writes_the_folder_and_its_numbers_are_the_stored_ones(stored, capsys, tmp_path):
    path, db, ids = stored
    status, out, err = run_cli(capsys, "report", "--db", str(path), "--out", str(tmp_path / "r"), "--json")
    assert status == 0, err
    result = json.loads(out)
    summary = json.loads(Path(result["summary"]).read_text())
    status, out, _ = run_cli(capsys, "trials", "--db", str(path), "--json")
    listed = json.loads(out)
    assert summary["totals"]["n"] == len(listed) == result["trials"] == 2
    for trial in listed:
        assert summary["objects"][trial["object"]]["alpha_error_rms_deg_median"] == pytest.approx(
            trial["alpha_error_rms_deg"], abs=1e-6)
    markdown = Path(result["report_md"]).read_text()
    for trial_id in ids.values():
        assert f"figures/shape_trial_{trial_id}.png" in markdown
        assert (Path(result["folder"]) / "figures" / f"shape_trial_{trial_id}.png").is_file()


@pytest.mark.parametrize("argv, status, says", [
    (("--since", "2999-01-01"), 1, "no stored trials match"),
    (("--since", "last week"), 2, "is not a date"),
    (("--object", "teapot"), 1, "no stored trials match"),
])
def test_harness_report_refuses_bad_input_in_one_line(stored, capsys, tmp_path, argv, status, says):
    path, _, _ = stored
    code, _, err = run_cli(capsys, "report", "--db", str(path), "--out", str(tmp_path / "r"), *argv)
    assert code == status and says in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()
