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
