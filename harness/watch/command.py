"""``harness replay``: a stored sim trial again, in the PyBullet window or as a video.

PyBullet is imported only when the command runs (``harness.sim``), so the CLI starts without it.
"""

from __future__ import annotations

import os
from pathlib import Path

import click

from harness.cli_util import db_option, emit, json_option


@click.command()
@click.argument("trial_id", type=int, metavar="ID")
@click.option("--video", "video_path", type=click.Path(dir_okay=False), default=None, metavar="FILE",
              help="Write the replay to FILE.mp4 or FILE.gif (no display needed).")
@click.option("--gui/--no-gui", default=None,
              help="Show the PyBullet window (default: when there is a display and no --video).")
@click.option("--speed", type=float, default=1.0, show_default=True, help="GUI pace, times the hand's own speed.")
@click.option("--every", type=int, default=1, show_default=True, help="Show every n-th step.")
@click.option("--fps", type=float, default=30.0, show_default=True, help="Frame rate of the video.")
@click.option("--stay-open", is_flag=True, help="Keep the window open at the end until you close it.")
@db_option
@json_option
def replay(trial_id, video_path, gui, speed, every, fps, stay_open, db_path, as_json) -> None:
    """Replay a stored trial from its joint angles and the simulator's true object pose.

    Nothing is simulated again: the hand and the object are put where the record says, one
    step after another, paced by the trial's own clock. With a display it plays in the
    PyBullet window; without one, or with --video, it writes a video (by default
    reports/replays/trial-<ID>.mp4).

    \b
    Example:
        harness replay 12 --speed 4 --stay-open
        harness replay 12 --video trial-12.gif
    """
    from harness.report.picture import reports_dir
    from harness.storage.db import open_db
    from harness.storage.store import load_trial

    trial = load_trial(open_db(db_path), trial_id)
    if gui is None:
        gui = video_path is None and bool(os.environ.get("DISPLAY"))
    default_video = not gui and video_path is None
    if default_video:
        video_path = reports_dir() / "replays" / f"trial-{trial_id}.mp4"

    from harness.sim.replay import ReplaySpec
    from harness.sim.replay import replay as play

    spec = ReplaySpec(Path(video_path) if video_path else None, gui, speed, every, fps, stay_open).validate()
    if default_video:
        spec.video.parent.mkdir(parents=True, exist_ok=True)
    frames = play(trial, spec)
    result = {"trial_id": trial_id, "frames": frames, "video": None if video_path is None else str(video_path),
              "gui": gui, "object_shown": trial["steps"][0].get("true_theta") is not None}
    emit(result, as_json, lambda r: click.echo(
        f"replayed trial {r['trial_id']}: {r['frames']} steps" + (f", video {r['video']}" if r["video"] else "")
        + ("" if r["object_shown"] else " (no true pose stored: the hand alone)")))
