"""Watching, headless: ``trial --video`` writes one picture a step and leaves the trial as it
was; ``replay`` renders a stored trial's steps; the camera frames the grasp."""

import json
from dataclasses import replace

import imageio.v3 as iio
import numpy as np
import pytest
from conftest import run_cli
from stored_trial import store_short_trial

from harness.sim.camera import GRASP_CAMERA
from harness.sim.replay import ReplaySpec, replay, true_pose
from harness.sim.scene import Scene
from harness.storage.db import open_db

SMALL = replace(GRASP_CAMERA, width=160, height=128)


def _orange(picture: np.ndarray) -> np.ndarray:
    """Where the object (orange) is in a picture."""
    r, g, b = (picture[..., k].astype(int) for k in range(3))
    return (r > 120) & (r - b > 60) & (g > 40) & (g < r - 20)


def _steps(db_path, trial_id):
    """The stored steps, with everything that identifies the trial dropped."""
    rows = open_db(db_path)["steps"].rows_where("trial_id = ?", [trial_id], order_by="i")
    return [{k: v for k, v in row.items() if k != "trial_id"} for row in rows]


def test_a_trial_with_video_stores_the_same_steps_and_one_picture_a_step(capsys, tmp_path):
    db = tmp_path / "t.sqlite"
    common = ["trial", "--object", "cylinder", "--cycles", "1", "--seed", "2", "--db", str(db), "--json"]
    status, out, err = run_cli(capsys, *common)
    assert status == 0, err
    plain = json.loads(out)["trial_id"]
    video = tmp_path / "trial.mp4"
    status, out, err = run_cli(capsys, *common, "--video", str(video))
    assert status == 0, err
    recorded = json.loads(out)["trial_id"]
    assert _steps(db, recorded) == _steps(db, plain)
    frames = iio.imread(video, index=None)
    assert frames.shape == (len(_steps(db, recorded)), GRASP_CAMERA.height, GRASP_CAMERA.width, 3)
    assert _orange(frames[len(frames) // 2]).mean() > 0.05  # the object is in the picture


@pytest.mark.parametrize("name", ["clip.avi", "missing-folder/clip.gif"])
def test_a_bad_video_path_is_one_line_and_no_trial_runs(capsys, tmp_path, name):
    db = tmp_path / "t.sqlite"
    status, _, err = run_cli(capsys, "trial", "--object", "cylinder", "--cycles", "1", "--db", str(db),
                             "--video", str(tmp_path / name))
    assert status == 1
    assert err.startswith("harness: error: ") and err.count("\n") == 1
    assert open_db(db)["trials"].count == 0


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "trials.sqlite"
    return path, store_short_trial(path, "ellipse", 1)


def test_replay_renders_every_nth_step_headless(stored, tmp_path):
    _, trial = stored
    video = tmp_path / "replay.mp4"
    shown = replay(trial, ReplaySpec(video=video, every=3))
    assert shown == len(trial["steps"][::3])
    frames = iio.imread(video, index=None)
    assert frames.shape == (shown, GRASP_CAMERA.height, GRASP_CAMERA.width, 3)
    assert not np.array_equal(frames[0], frames[-1])  # the fingers and the object moved


def test_replay_command_writes_a_gif_and_bad_input_is_one_line(stored, tmp_path, capsys):
    db, trial = stored
    gif = tmp_path / "r.gif"
    status, out, err = run_cli(capsys, "replay", str(trial["id"]), "--video", str(gif), "--every", "10", "--db",
                               str(db), "--json")
    assert status == 0, err
    result = json.loads(out)
    assert result["frames"] == len(trial["steps"][::10]) and result["object_shown"]
    pictures = iio.imread(gif, index=None)
    assert 2 <= len(pictures) <= result["frames"]  # a GIF merges a repeated picture (a reversal) into one
    assert pictures.shape[1:3] == (GRASP_CAMERA.height, GRASP_CAMERA.width)
    for argv in (["99999", "--video", str(tmp_path / "x.gif")], [str(trial["id"]), "--video", str(tmp_path / "x.avi")],
                 [str(trial["id"]), "--every", "0", "--video", str(tmp_path / "y.gif")]):
        status, _, err = run_cli(capsys, "replay", *argv, "--db", str(db))
        assert status == 1 and err.startswith("harness: error: ") and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.gif"]


def test_the_camera_frames_the_grasp(stored):
    """The object between the fingers is whole in the picture and large, not a few pixels."""
    _, trial = stored
    step = trial["steps"][len(trial["steps"]) // 2]
    with Scene(trial["object_contour"], trial["object_height_mm"], camera=SMALL) as scene:
        scene.pose(step["q"], true_pose(step))
        picture = scene.picture()
        scene.pose(step["q"], None)
        hand_only = scene.picture()
    rows, cols = np.nonzero(_orange(picture))
    assert rows.size > 0.02 * picture.shape[0] * picture.shape[1]  # PyBullet's own camera: a few pixels
    assert rows.min() > 0 and cols.min() > 0 and rows.max() < SMALL.height - 1 and cols.max() < SMALL.width - 1
    assert not _orange(hand_only).any()  # no pose: no object
    assert (hand_only.min(axis=2) < 200).mean() > 0.05  # the hand itself fills part of the picture
