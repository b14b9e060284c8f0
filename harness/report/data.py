"""The report layer's data contract: plain frozen values, built by whoever queries the trials.

The report functions never touch the database or the hand; they take these values and nothing
else, so a report can be made from stored trials, from a nightly run in memory, or from a test's
synthetic numbers alike. Each class checks what it is given once, at construction, so that a
wrong status or a badly shaped array fails where it is made, not deep inside a plot. Arrays are
copied and made read-only, which keeps the dataclasses frozen in fact and not only in name.

Importing this module costs numpy only (no matplotlib), so a query layer can build a
``ReportData`` without paying for plotting.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from harness.recognition.reconstruct import METHODS  # numpy only

STATUSES = ("ok", "dropped", "aborted", "error")
#: The reconstruction method whose numbers are the headline ones: the harness's default
#: (``MatchSpec.method``), the best one measured (README, Measured).
DEFAULT_METHOD = "smooth"
#: How a trial with no recognised model is shown; ``TrialRow.recognized`` holds None for it.
UNKNOWN = "unknown"


def _opt_float(value) -> float | None:
    """None for a missing value; NaN and infinities count as missing (they are never a measurement)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _points(value, name: str, rows: int | None = None, optional: bool = False) -> np.ndarray | None:
    if value is None:
        if optional:
            return None
        raise ValueError(f"{name} is required")
    array = np.array(value, dtype=float)
    if array.size == 0:
        array = array.reshape(0, 2)
    if array.ndim != 2 or array.shape[1] != 2 or (rows is not None and array.shape[0] != rows):
        want = f"({rows}, 2)" if rows is not None else "(n, 2)"
        raise ValueError(f"{name} must have shape {want} (x, z in mm), got {array.shape}")
    array.setflags(write=False)
    return array


def _series(value, name: str, dtype=float, optional: bool = False) -> np.ndarray | None:
    if value is None:
        if optional:
            return None
        raise ValueError(f"{name} is required")
    array = np.array(value, dtype=dtype).reshape(-1)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class TrialRow:
    """One trial's outcome under one reconstruction method (a trial may appear once per method).

    ``recognized`` is None when the matcher found no model ('unknown'; the string 'unknown' is
    taken to mean the same). Errors and scores are None when not measured."""

    id: int
    object: str
    seed: int
    status: str
    recognized: str | None
    score: float | None
    r2: float | None
    reconstruction_rms_mm: float | None
    method: str
    noise: str
    wall_s: float
    hand_s: float
    started: str
    alpha_error_rms_deg: float | None = None
    #: Whether the object is an enrolled model. One that is not (``harness trial --object-file``)
    #: is recognised correctly as 'unknown'.
    enrolled: bool = True
    #: The probabilistic matcher's posterior of its answer (of unknown when it gave none); None
    #: for the paper's matcher, whose score is not a probability.
    confidence: float | None = None
    #: How many grasps the result fused (an episode's last trial holds the fused result).
    grasps: int = 1

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"trial {self.id}: status {self.status!r} is not one of {', '.join(STATUSES)}")
        if self.method not in METHODS:
            raise ValueError(f"trial {self.id}: method {self.method!r} is not one of {', '.join(METHODS)}")
        if not self.object or self.object == UNKNOWN:
            raise ValueError(f"trial {self.id}: object name {self.object!r} is reserved or empty")
        recognized = None if self.recognized in (None, "", UNKNOWN) else str(self.recognized)
        values = {"id": int(self.id), "seed": int(self.seed), "recognized": recognized, "noise": str(self.noise),
                  "wall_s": float(self.wall_s), "hand_s": float(self.hand_s), "started": str(self.started),
                  "grasps": int(self.grasps or 1),
                  **{k: _opt_float(getattr(self, k)) for k in ("score", "r2", "reconstruction_rms_mm",
                                                                "alpha_error_rms_deg", "confidence")}}
        for key, value in values.items():
            object.__setattr__(self, key, value)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def correct(self) -> bool:
        """Recognised as itself; 'unknown' is wrong, except for an object that is not enrolled,
        for which it is the only right answer."""
        return self.recognized == self.object if self.enrolled else self.recognized is None

    @property
    def recognized_label(self) -> str:
        return self.recognized if self.recognized is not None else UNKNOWN


@dataclass(frozen=True, eq=False)
class ShapeFigure:
    """What the Fig. 9 picture of one trial needs, in the reconstruction's frame (mm).

    ``model_contour_mm``: the true object's contour placed in that frame (None when unknown);
    ``f1_mm``/``f2_mm``: reconstructed boundary points of fingers f1 and f2; ``extremes_mm``:
    P1, P2 (on f1), P3, P4 (on f2); ``matched_contour_mm``: the recognised model's contour
    where the matcher placed it, if any."""

    trial_id: int
    object: str
    recognized: str | None
    model_contour_mm: np.ndarray | None
    f1_mm: np.ndarray
    f2_mm: np.ndarray
    extremes_mm: np.ndarray
    matched_contour_mm: np.ndarray | None = None
    enrolled: bool = True  # as ``TrialRow.enrolled``

    @property
    def correct(self) -> bool:
        return self.recognized == self.object if self.enrolled else self.recognized is None

    def __post_init__(self):
        object.__setattr__(self, "trial_id", int(self.trial_id))
        object.__setattr__(self, "recognized", None if self.recognized in (None, "", UNKNOWN) else self.recognized)
        for name, rows, optional in (("model_contour_mm", None, True), ("f1_mm", None, False),
                                     ("f2_mm", None, False), ("extremes_mm", 4, False),
                                     ("matched_contour_mm", None, True)):
            object.__setattr__(self, name, _points(getattr(self, name), f"trial {self.trial_id}: {name}", rows,
                                                   optional))


@dataclass(frozen=True, eq=False)
class AlphaTrack:
    """The object's orientation over a trial's steps (degrees): the estimate the trial used,
    the truth (None on the real hand) and the eq. 8 estimate for comparison."""

    trial_id: int
    object: str
    step: np.ndarray
    alpha_deg: np.ndarray
    true_alpha_deg: np.ndarray | None
    alpha_paper_deg: np.ndarray
    #: The estimator the trial reported (``manipulation.estimator``): its curve is drawn solid.
    reported: str = "rolling"

    def __post_init__(self):
        object.__setattr__(self, "trial_id", int(self.trial_id))
        object.__setattr__(self, "step", _series(self.step, "step", dtype=int))
        for name, optional in (("alpha_deg", False), ("true_alpha_deg", True), ("alpha_paper_deg", False)):
            array = _series(getattr(self, name), name, optional=optional)
            if array is not None and array.shape != self.step.shape:
                raise ValueError(f"trial {self.trial_id}: {name} has {array.size} values for {self.step.size} steps")
            object.__setattr__(self, name, array)


@dataclass(frozen=True, eq=False)
class ReportData:
    """Everything one report shows. ``notes`` are free text lines (e.g. the command that made it).

    The sequences may be given as lists; they are kept as tuples. A trial id may appear once per
    method among ``trials`` and once among ``shapes`` and ``tracks`` (one figure each)."""

    title: str
    created: str
    trials: Sequence[TrialRow]
    shapes: Sequence[ShapeFigure] = field(default_factory=tuple)
    tracks: Sequence[AlphaTrack] = field(default_factory=tuple)
    notes: Sequence[str] = field(default_factory=tuple)

    def __post_init__(self):
        for name in ("trials", "shapes", "tracks", "notes"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        seen = set()
        for row in self.trials:
            key = (row.id, row.method)
            if key in seen:
                raise ValueError(f"trial {row.id} appears twice for method {row.method!r}")
            seen.add(key)
        for name in ("shapes", "tracks"):
            ids = [item.trial_id for item in getattr(self, name)]
            if len(ids) != len(set(ids)):
                raise ValueError(f"{name}: a trial id appears twice (one figure per trial)")

    @property
    def objects(self) -> list[str]:
        """Object names in order of first appearance among the trials."""
        return list(dict.fromkeys(row.object for row in self.trials))
