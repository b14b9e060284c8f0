"""Replaying a stored trial: its joint angles and the simulator's true object pose, step by step,
in a visual-only ``Scene`` (never a physics world: the replay shows what was recorded, it does not
simulate it again), into the GUI, a video, or both.

In the GUI the steps are paced by the trial's own clock (``hand_s``), ``speed`` times faster; a
video plays them at a fixed frame rate, one picture a step. A trial of the real hand has no
true pose: its replay shows the hand alone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.errors import HarnessError
from harness.sim.camera import keep_open
from harness.sim.scene import Scene
from harness.sim.video import DEFAULT_FPS, VideoWriter

#: Longest wait between two steps in the GUI, whatever the trial's clock says (s).
MAX_PAUSE_S = 1.0


@dataclass(frozen=True)
class ReplaySpec:
    video: Path | None = None
    gui: bool = False
    speed: float = 1.0  # GUI pacing: times the hand's own speed
    every: int = 1  # show every n-th step
    fps: float = DEFAULT_FPS
    stay_open: bool = False  # keep the GUI window until the user closes it

    def validate(self) -> "ReplaySpec":
        if not (self.gui or self.video):
            raise HarnessError("a replay needs a window (--gui) or a video (--video FILE)")
        if not (0 < self.speed <= MAX_SPEED and MIN_FPS <= self.fps <= MAX_FPS) or self.every < 1:
            raise HarnessError(f"--speed must be within 0..{MAX_SPEED:g} (not 0), --fps within {MIN_FPS:g}..{MAX_FPS:g} "
                               "and --every at least 1")
        return self


#: The replay's pace and the video's frame rate: beyond these a GIF's frame time or the encoder's
#: rational overflowed, and NaN compares false with every bound (checked inside them).
MAX_SPEED = 1000.0
MIN_FPS, MAX_FPS = 0.1, 240.0


def true_pose(step: dict[str, Any]) -> tuple[float, float, float] | None:
    return None if step.get("true_theta") is None else (step["true_x"], step["true_z"], step["true_theta"])


def replay(trial: dict[str, Any], spec: ReplaySpec) -> int:
    """Show the trial's steps; returns the number of pictures shown (or written)."""
    spec = spec.validate()
    steps = trial["steps"][::spec.every]
    if not steps:
        raise HarnessError(f"trial {trial['id']} has no steps to replay")
    writer = VideoWriter(spec.video, spec.fps) if spec.video else None
    done = False
    try:
        with Scene(trial["object_contour"], trial["object_height_mm"] or 100.0, gui=spec.gui) as scene:
            _play(scene, steps, spec, writer)
            done = True
            if spec.gui and spec.stay_open:
                keep_open(scene.client)
    finally:
        if writer is not None:
            writer.close(keep=done)
    return len(steps)


def _play(scene: Scene, steps: list[dict[str, Any]], spec: ReplaySpec, writer: VideoWriter | None) -> None:
    previous = None
    for step in steps:
        if spec.gui and previous is not None:
            time.sleep(min(max(step["hand_s"] - previous, 0.0) / spec.speed, MAX_PAUSE_S))
        previous = step["hand_s"]
        scene.pose(step["q"], true_pose(step))
        if writer is not None:
            writer.add(scene.picture())
