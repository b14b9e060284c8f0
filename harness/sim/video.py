"""Videos of trials (``harness trial --video``, ``harness replay --video``), headless.

``VideoWriter`` streams RGB pictures into an MP4 (imageio's ffmpeg plugin; ``pip install -e
".[video]"``) or a GIF (Pillow), writing to a temporary name that becomes the file only when it
is complete. ``TrialVideo`` is the hook a running trial feeds: called with each step's record
(the trial's ``on_step``), it poses a visual-only ``Scene`` at the step's measured joint angles
and the simulator's true object pose, and adds one picture. It never touches the trial's own
physics client, so a trial records the same steps with or without a video; and since it reads
only the step record, it records the real hand too (without the object, which has no true pose).
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from harness.errors import HarnessError
from harness.sim.camera import GRASP_CAMERA, CameraSpec
from harness.sim.scene import Scene

SUFFIXES = (".mp4", ".gif")
DEFAULT_FPS = 30


def check_video_path(path: str | os.PathLike) -> Path:
    """A path a video can be written to, or a ``HarnessError`` saying why not (before a trial
    runs, so a bad name costs nothing)."""
    target = Path(path)
    if target.suffix.lower() not in SUFFIXES:
        raise HarnessError(f"a video is written as .mp4 or .gif, not {target.name!r}")
    if target.suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise HarnessError("an .mp4 video needs ffmpeg: pip install -e '.[video]' (or write a .gif)") from None
    folder = target.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise HarnessError(f"cannot write a video in {folder}: not a writable folder")
    return target


class VideoWriter:
    """RGB pictures into a video file, one call a picture."""

    def __init__(self, path: str | os.PathLike, fps: float = DEFAULT_FPS):
        import imageio.v2 as imageio

        self.path = check_video_path(path)
        self.partial = self.path.with_name(f".{self.path.stem}.{os.getpid()}.partial{self.path.suffix}")
        self.frames = 0
        if self.path.suffix.lower() == ".gif":
            self._writer = imageio.get_writer(self.partial, mode="I", duration=1000.0 / fps, loop=0)
        else:
            self._writer = imageio.get_writer(self.partial, mode="I", fps=fps, codec="libx264", quality=7,
                                              macro_block_size=16, ffmpeg_log_level="error")

    def add(self, picture: np.ndarray) -> None:
        self._writer.append_data(picture)
        self.frames += 1

    def close(self, keep: bool = True) -> None:
        """Finish the file; with ``keep`` False (or no picture) nothing is left behind."""
        self._writer.close()
        if keep and self.frames:
            os.replace(self.partial, self.path)
        elif self.partial.exists():
            self.partial.unlink()


class TrialVideo:
    """A trial's ``on_step`` hook: one picture of each step, every ``every``-th step."""

    def __init__(self, path, contour_mm: np.ndarray | None, height_mm: float, fps: float = DEFAULT_FPS,
                 every: int = 1, camera: CameraSpec = GRASP_CAMERA):
        if every < 1:
            raise HarnessError("a video takes every 1st step or fewer (every >= 1)")
        self.every = every
        self.calls = 0
        self.writer = VideoWriter(path, fps)
        self.scene = Scene(contour_mm, height_mm, camera=camera)

    def __call__(self, step) -> None:
        if self.calls % self.every == 0:
            self.add(step.q, step.true_pose)
        self.calls += 1

    def add(self, q_deg, true_pose) -> None:
        self.scene.pose(q_deg, true_pose)
        self.writer.add(self.scene.picture())

    def close(self, keep: bool = True) -> None:
        self.scene.close()
        self.writer.close(keep)


@contextmanager
def trial_video(path, model, on_step: Callable | None = None, **options) -> Iterator[Callable | None]:
    """``on_step`` extended with a video of the trial at ``path`` (``on_step`` itself when
    ``path`` is None). Used as ``with trial_video(path, model, on_step) as on_step:`` around
    ``run_and_store``; the video is kept whatever the trial's end, including Ctrl-C."""
    if path is None:
        yield on_step
        return
    video = TrialVideo(path, model.contour.points, model.height_mm, **options)

    def both(step) -> None:
        if on_step is not None:
            on_step(step)
        video(step)

    try:
        yield both
    finally:
        video.close()
