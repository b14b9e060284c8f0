"""The command line: JSON contracts, help texts with examples, one-line errors."""

import json

import pytest
from conftest import run_cli

from harness.cli import cli


def _commands(group=cli, prefix=()):
    import click
    for name, command in group.commands.items():
        if isinstance(command, click.Group):
            yield from _commands(command, prefix + (name,))
        else:
            yield prefix + (name,)


@pytest.mark.parametrize("path", list(_commands()))
def test_every_command_explains_itself_with_an_example(capsys, path):
    status, out, _ = run_cli(capsys, *path, "--help")
    assert status == 0
    assert "Example" in out and "harness " in out.split("Example", 1)[1]


def test_sensors_json(capsys):
    status, out, _ = run_cli(capsys, "sensors", "--json")
    pads = json.loads(out)
    assert status == 0 and len(pads) == 6
    assert {"name", "rows", "cols", "live_cells", "pitch_mm"} <= set(pads[0])
    assert [p["live_cells"] for p in pads] == [84, 70] * 3


def test_grasp_json(capsys):
    status, out, err = run_cli(capsys, "grasp", "--object", "cylinder", "--seed", "2", "--json")
    assert status == 0, err
    report = json.loads(out)
    assert report["force_n"] >= 3.0
    distal = {p["name"]: p for p in report["pads"]}
    assert distal["finger0_distal"]["contact_cells"] > 0 and distal["finger2_distal"]["force_n"] > 0
    assert report["contacts"]["p1"]["pad"] == "finger0_distal"
    assert len(report["contacts"]["p2"]["point_mm"]) == 2


@pytest.mark.parametrize("argv, message", [
    (("grasp", "--object", "cyllinder"), "did you mean 'cylinder'"),
    (("grasp", "--object", "cylinder", "--backend", "warp"), "installed backends"),
])
def test_bad_names_give_one_line_and_a_non_zero_exit(capsys, argv, message):
    status, out, err = run_cli(capsys, *argv)
    assert status != 0 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("harness: error:") and message in lines[0]


@pytest.mark.parametrize("argv", [
    ("trial", "--object", "cyllinder"),
    ("trial", "--object", "cylinder", "--set", "manipulation.weight_n=nan"),
    ("grasp", "--object", "cyllinder"),
])
def test_a_refused_command_leaves_no_new_database_behind(capsys, tmp_path, argv):
    target = tmp_path / "fresh.sqlite"
    status, out, err = run_cli(capsys, *argv, "--db", str(target))
    assert status != 0 and out == "" and len(err.strip().splitlines()) == 1
    assert not target.exists()


@pytest.mark.parametrize("rows, message", [
    ("0,0\n10,0\n10,10\n0,10\n0,40\n", "not closed"),
    ("0,0\n10,10\n10,0\n0,10\n0,0\n", "intersects itself"),
])
def test_bad_contours_give_one_line_and_a_non_zero_exit(capsys, tmp_path, rows, message):
    path = tmp_path / "object.csv"
    path.write_text("x_mm,y_mm\n" + rows)
    status, out, err = run_cli(capsys, "grasp", "--object-file", str(path))
    lines = err.strip().splitlines()
    assert status != 0 and len(lines) == 1 and message in lines[0]


def test_a_contour_file_object_can_be_grasped(capsys, tmp_path):
    from harness.recognition.contour_file import write_contour_csv
    from harness.recognition.shapes import superellipse

    path = tmp_path / "squircle.csv"
    write_contour_csv(path, superellipse(36.0, 30.0, 4.0))
    status, out, err = run_cli(capsys, "grasp", "--object-file", str(path), "--json")
    assert status == 0, err
    assert json.loads(out)["object"] == "squircle"


def test_estimator_paper_reports_eq_8s_alpha_and_rolling_the_rolling_one(capsys):
    reports = {}
    for estimator in ("rolling", "paper"):
        status, out, err = run_cli(capsys, "trial", "--object", "cylinder", "--cycles", "1", "--estimator", estimator,
                                   "--json")
        assert status == 0, err
        reports[estimator] = json.loads(out)
    rolling, paper = reports["rolling"], reports["paper"]
    assert rolling["steps"] == paper["steps"]  # the same trial, reported by another estimator
    assert (rolling["estimator"], paper["estimator"]) == ("rolling", "paper")
    assert paper["alpha_min_deg"] != rolling["alpha_min_deg"]
    assert paper["alpha_error_rms_deg"] == paper["alpha_paper_error_rms_deg"] == rolling["alpha_paper_error_rms_deg"]
    assert rolling["alpha_error_rms_deg"] == rolling["alpha_rolling_error_rms_deg"] != paper["alpha_error_rms_deg"]
    status, out, _ = run_cli(capsys, "show", str(paper["trial_id"]))
    assert "rotation (eq. 8)" in out and f"{paper['alpha_min_deg']:+.1f} deg" in out
    from harness.report.collect import alpha_track
    from harness.storage.db import open_db
    assert alpha_track(open_db(), paper["trial_id"]).reported == "paper"
    assert alpha_track(open_db(), rolling["trial_id"]).reported == "rolling"


def test_trials_lists_what_each_was_recognised_as_and_is_not_cut_when_piped(capsys):
    status, _, err = run_cli(capsys, "trial", "--object", "cylinder", "--cycles", "1", "--json")
    assert status == 0, err
    status, out, _ = run_cli(capsys, "trials", "--json")
    assert json.loads(out)[0]["recognized"] == "cylinder"
    status, out, _ = run_cli(capsys, "trials")
    assert "recognised as" in out and "…" not in out and "alpha error (deg)" in out
    assert max(len(line) for line in out.splitlines()) > 80


def test_show_steps_is_a_table_of_the_main_columns_and_csv_has_units(capsys):
    status, trial, err = run_cli(capsys, "trial", "--object", "cylinder", "--cycles", "1", "--json")
    assert status == 0, err
    trial = json.loads(trial)
    status, out, _ = run_cli(capsys, "show", "1", "--json")  # the stored answer, as the trial gave it
    shown = json.loads(out)
    assert {k: shown[k] for k in ("recognized", "confidence", "posterior", "grasps")} == \
        {k: trial[k] for k in ("recognized", "confidence", "posterior", "grasps")}
    assert trial["confidence"] is not None and shown["matcher"] == "probabilistic"
    status, out, _ = run_cli(capsys, "show", "1")
    assert f"confidence {trial['confidence']:.2f}" in out
    status, out, _ = run_cli(capsys, "show", "1", "--steps")
    assert status == 0 and "alpha (deg)" in out and "{" not in out
    status, out, _ = run_cli(capsys, "show", "1", "--steps", "--csv")
    header, first = out.splitlines()[:2]
    assert "alpha_rad" in header.split(",") and "p1_x_m" in header.split(",")
    assert len(first.split(",")) == len(header.split(","))


def test_objects_have_a_header_and_params_as_k_equals_v(capsys):
    status, out, _ = run_cli(capsys, "objects")
    assert status == 0 and "parameters (mm)" in out and "r1=45 r2=20 c=40" in out and "{" not in out


@pytest.mark.parametrize("argv, expected", [
    (("enroll", "--help"), ["cylinder: r=40", "polygon: n=6 r=40 fillet=6", "bean: r=38 dent=0.18"]),
    (("bench", "--help"), ["tactile", "tactile_values_per_s", "trial", "match", "nightly"]),
    (("trial", "--help"), ["[grasp]", "[manipulation]", "[sensor]", "[sim]", "[placement]", "[match]"]),
])
def test_help_lists_shape_parameters_bench_names_and_config_sections(capsys, argv, expected):
    status, out, _ = run_cli(capsys, *argv)
    flat = " ".join(out.split())
    assert status == 0 and all(text in flat for text in expected), out


@pytest.mark.parametrize("argv", [(), ("hand",)])
def test_a_group_without_a_command_prints_its_help(capsys, argv):
    status, out, err = run_cli(capsys, *argv)
    assert status == 0 and err == "" and "Commands:" in out


def test_the_method_choices_are_the_reconstruction_methods():
    from harness.commands.models import METHOD_CHOICES
    from harness.recognition.reconstruct import METHODS

    assert sorted(METHOD_CHOICES) == sorted(METHODS)


def test_stay_open_needs_the_gui_of_the_sim(capsys, tmp_path):
    status, _, err = run_cli(capsys, "trial", "--object", "cylinder", "--stay-open", "--db", str(tmp_path / "h.sqlite"))
    assert status == 2 and "--stay-open goes with --gui" in err
    assert not (tmp_path / "h.sqlite").exists()  # refused before the database was opened
