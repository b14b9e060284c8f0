"""Watching trials: a video of a running trial, and replaying a stored one (``command.py``).

This package imports no PyBullet itself: ``recording`` loads ``harness.sim.video`` only when a
video is asked for, so the CLI starts (and ``harness enroll`` runs) without it.
"""

from __future__ import annotations

from contextlib import nullcontext


def recording(video_path, model, on_step):
    """A context manager giving the trial's ``on_step``, extended to record a video of the trial
    at ``video_path`` (mp4 or gif) when one is given; ``harness trial --video`` wraps
    ``run_and_store`` in it. A bad path is an error before the trial starts."""
    if video_path is None:
        return nullcontext(on_step)
    from harness.sim.video import trial_video

    return trial_video(video_path, model, on_step)
