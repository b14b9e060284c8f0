"""The model database and its commands: enrol from every source, list, forget, and bad input
that must leave every stored row as it was."""

import json
import subprocess
import sys

import numpy as np
import pytest
import sqlite_utils

from conftest import run_cli
from harness.recognition.contour_file import write_contour_csv
from harness.recognition import shapes


def _names(capsys, db):
    status, out, _ = run_cli(capsys, "objects", "--db", db, "--json")
    assert status == 0
    return [row["name"] for row in json.loads(out)]


def test_a_new_database_knows_the_table_ii_objects_and_forgetting_sticks(capsys, tmp_path):
    db = str(tmp_path / "h.sqlite")
    assert _names(capsys, db) == ["cylinder", "ellipse", "object-1"]
    assert run_cli(capsys, "forget", "ellipse", "--db", db)[0] == 0
    assert _names(capsys, db) == ["cylinder", "object-1"]  # reopening does not enrol it again


def test_enrol_from_a_shape_a_contour_and_a_mesh(capsys, tmp_path):
    import trimesh
    from shapely.geometry import Polygon

    db = str(tmp_path / "h.sqlite")
    assert run_cli(capsys, "enroll", "wide", "--shape", "ellipse", "--param", "a=40", "--param", "b=28", "--db", db)[0] == 0
    csv = tmp_path / "squircle.csv"
    write_contour_csv(csv, shapes.superellipse(36, 30, 4))
    assert run_cli(capsys, "enroll", "squircle", "--contour", str(csv), "--db", db)[0] == 0
    mesh = trimesh.creation.extrude_polygon(Polygon(shapes.ellipse(34, 26, 256)), 80.0)
    stl = tmp_path / "oval.stl"
    mesh.export(stl)
    status, out, err = run_cli(capsys, "enroll", "oval", "--mesh", str(stl), "--db", db, "--json")
    assert status == 0, err
    row = json.loads(out)
    assert row["kind"] == "mesh" and row["height_mm"] == pytest.approx(80.0)
    status, out, _ = run_cli(capsys, "objects", "--db", db, "--json")
    models = {m["name"]: m for m in json.loads(out)}
    assert models["wide"]["width_mm"] == pytest.approx(80.0, abs=0.01)
    assert models["oval"]["width_mm"] == pytest.approx(68.0, abs=0.2) and models["oval"]["depth_mm"] == pytest.approx(52.0, abs=0.2)
    assert models["squircle"]["kind"] == "contour"


def _one_line_error(capsys, *argv):
    status, out, err = run_cli(capsys, *argv)
    lines = err.strip().splitlines()
    assert status != 0 and len(lines) == 1 and lines[0].startswith("harness: error:"), err
    return lines[0]


def test_bad_input_is_one_line_and_loses_nothing(capsys, tmp_path):
    import trimesh

    db = str(tmp_path / "h.sqlite")
    run_cli(capsys, "enroll", "wide", "--shape", "ellipse", "--param", "a=40", "--param", "b=28", "--db", db)
    before = _names(capsys, db)
    bad_csv = tmp_path / "bad.csv"
    bad_csv.write_text("x_mm,y_mm\n0,0\n10,zero\n")
    assert "line 3" in _one_line_error(capsys, "enroll", "x", "--contour", str(bad_csv), "--db", db)
    box = tmp_path / "box.stl"
    trimesh.creation.box((40, 40, 40)).export(box)
    assert "no cross-section at z = 99" in _one_line_error(capsys, "enroll", "x", "--mesh", str(box), "--section-z", "99", "--db", db)
    junk = tmp_path / "junk.stl"
    junk.write_bytes(b"solid nothing\n endsolid\n")
    _one_line_error(capsys, "enroll", "x", "--mesh", str(junk), "--db", db)
    assert "already enrolled" in _one_line_error(capsys, "enroll", "wide", "--shape", "cylinder", "--db", db)
    assert "unknown shape" in _one_line_error(capsys, "enroll", "x", "--shape", "blob", "--db", db)
    _one_line_error(capsys, "enroll", "x", "--shape", "cylinder", "--contour", str(bad_csv), "--db", db)
    assert _names(capsys, db) == before
    status, out, _ = run_cli(capsys, "objects", "--db", db, "--json")
    assert {m["name"]: m for m in json.loads(out)}["wide"]["params"] == {"a": 40.0, "b": 28.0}


def test_a_missing_folder_or_a_corrupt_file_is_refused_and_left_alone(capsys, tmp_path):
    assert "folder does not exist" in _one_line_error(capsys, "objects", "--db", str(tmp_path / "no" / "h.sqlite"))
    corrupt = tmp_path / "corrupt.sqlite"
    corrupt.write_bytes(b"SQLite format 3\x00" + b"\xff" * 4000)
    content = corrupt.read_bytes()
    assert "not a usable harness database" in _one_line_error(capsys, "enroll", "x", "--shape", "cylinder", "--db", str(corrupt))
    assert corrupt.read_bytes() == content


def test_two_enrol_processes_at_once_both_succeed(tmp_path):
    db = str(tmp_path / "h.sqlite")
    runs = [subprocess.Popen([sys.executable, "-m", "harness.cli_entry", "enroll", f"m{k}", "--shape", "cylinder",
                              "--param", f"r={30 + k}", "--db", db], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            for k in range(4)]
    results = [r.communicate(timeout=120) + (r.returncode,) for r in runs]
    assert all(code == 0 for _, _, code in results), results
    out = subprocess.run([sys.executable, "-m", "harness.cli_entry", "objects", "--db", db, "--json"],
                         capture_output=True, text=True, check=True).stdout
    assert {f"m{k}" for k in range(4)} <= {m["name"] for m in json.loads(out)}


def test_a_trial_recognises_and_reports_it(capsys, tmp_path):
    db = str(tmp_path / "h.sqlite")
    status, out, err = run_cli(capsys, "trial", "--object", "ellipse", "--seed", "3", "--db", db, "--json")
    assert status == 0, err
    report = json.loads(out)
    assert report["recognized"] == "ellipse" and report["method"] == "smooth" and report["matcher"] == "probabilistic"
    assert report["candidates"][0]["name"] == "ellipse" and report["grasps"] == 1
    assert report["confidence"] >= 0.95 and set(report["posterior"]) >= {"ellipse", "unknown"}
    assert report["reconstruction_rms_mm"] < 1.0
    # the paper's matcher on the same trial: its R^2 and score, no posterior
    status, out, _ = run_cli(capsys, "recognize", str(report["trial_id"]), "--matcher", "paper", "--db", db, "--json")
    paper = json.loads(out)
    assert paper["recognized"] == "ellipse" and 0 < paper["candidates"][0]["r2"] <= 1 and paper["posterior"] is None
    # re-recognised later by each of the four methods, stored again; the eqs. 9-16 ones say how
    # often they fell back, the others have no fallback
    for method in ("paper", "paper-eq8", "pose", "smooth"):
        status, out, _ = run_cli(capsys, "recognize", str(report["trial_id"]), "--method", method, "--db", db, "--json")
        again = json.loads(out)
        assert status == 0 and again["method"] == method and np.isfinite(again["reconstruction_rms_mm"])
        fallback = again["fallback_fraction"]
        assert (0.0 <= fallback <= 1.0) if method.startswith("paper") else fallback is None
    stored = {r["method"] for r in sqlite_utils.Database(db)["results"].rows_where("trial_id = ?", [report["trial_id"]])}
    assert stored == {"paper", "paper-eq8", "pose", "smooth"}
    # and a model enrolled from what the fingers felt is recognised on the same trial
    assert run_cli(capsys, "enroll", "felt", "--from-trial", str(report["trial_id"]), "--db", db)[0] == 0
    assert run_cli(capsys, "forget", "ellipse", "--db", db)[0] == 0
    status, out, _ = run_cli(capsys, "recognize", str(report["trial_id"]), "--db", db, "--json")
    felt = json.loads(out)  # the hull's chords across the gaps are not the object: likely, not sure
    assert next(iter(felt["posterior"])) == "felt" and felt["posterior"]["felt"] > 0.5
    status, out, _ = run_cli(capsys, "recognize", str(report["trial_id"]), "--matcher", "paper", "--db", db, "--json")
    assert json.loads(out)["recognized"] == "felt"


def test_an_object_that_is_not_enrolled_comes_out_unknown(capsys, tmp_path):
    squircle = tmp_path / "squircle.csv"
    write_contour_csv(squircle, shapes.superellipse(35.0, 31.0, 4.0))
    status, out, err = run_cli(capsys, "trial", "--object-file", str(squircle), "--seed", "2", "--cycles", "1",
                               "--db", str(tmp_path / "h.sqlite"), "--json")
    assert status == 0, err
    report = json.loads(out)
    assert report["status"] == "ok" and report["recognized"] is None
    # the candidates are still listed, each far from an answer; unknown holds most of the mass
    # (the models the index left out keep their prior share less the missing charge)
    assert all(c["score"] < 0.05 for c in report["candidates"])
    assert all(p < 0.05 for name, p in report["posterior"].items() if name != "unknown")
    assert report["posterior"]["unknown"] > 0.8 and report["confidence"] == report["posterior"]["unknown"]


def test_the_index_follows_a_model_enrolled_again_with_another_contour_in_the_same_second(tmp_path):
    """The index is rebuilt from what is stored, not from a stamp of names and times: a model
    forgotten and enrolled again with another contour, with the same ``created`` second, must
    not be matched against its old contour."""
    from harness.recognition.models import ObjectModel
    from harness.recognition.shapes import build_shape
    from harness.storage.catalog import add_model, forget_model, model_index
    from harness.storage.db import open_db

    db = open_db(tmp_path / "h.sqlite")
    add_model(db, ObjectModel("thing", "cylinder", build_shape("cylinder", {"r": 20})[0]))
    created = db["models"].get("thing")["created"]
    before = model_index(db, 1.0)
    forget_model(db, "thing")
    add_model(db, ObjectModel("thing", "cylinder", build_shape("cylinder", {"r": 35})[0]))
    with db.conn:
        db.execute("update models set created = ? where name = 'thing'", [created])
    after = model_index(db, 1.0)
    width = np.ptp(after.contours[after.names.index("thing")], axis=0)
    assert np.allclose(width, 70.0, atol=0.1) and after is not before
    assert model_index(db, 1.0) is after  # unchanged catalogue: the same index, not a rebuild


def test_recognising_against_an_empty_catalogue_is_one_line_and_stores_nothing(capsys, tmp_path):
    from stored_trial import store_short_trial

    db = str(tmp_path / "h.sqlite")
    trial = store_short_trial(db, "cylinder", seed=1)
    for name in ("cylinder", "ellipse", "object-1"):
        assert run_cli(capsys, "forget", name, "--db", db)[0] == 0
    results = sqlite_utils.Database(db)["results"].count
    for matcher in ("probabilistic", "paper"):
        status, out, err = run_cli(capsys, "recognize", str(trial["id"]), "--db", db, "--matcher", matcher)
        assert status != 0 and out == ""
        assert len(err.strip().splitlines()) == 1 and "no models are enrolled" in err
    assert sqlite_utils.Database(db)["results"].count == results
