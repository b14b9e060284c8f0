"""A stored trial's steps as named columns with units: what every export format is written from.

The database keeps steps the way the controller needed them (``p1x`` in m, ``alpha`` in rad, a
zlib blob for the frame); a reader of an export should not need ``store.py`` to know that. So
each column carries its unit in its name (``alpha_rad``, ``q_deg``, ``force_n``) and a sentence
saying what it is, and the npz and CSV writers share this one table, so they cannot disagree.

Frames of reference: points and normals are in the *grasp frame* (origin at finger 0's proximal
joint, x towards finger 2, z up from the palm; ``harness.sdh2``), as (x, z) pairs; the true pose
(sim only) maps contour point p to (x, z) + R(theta) p.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from harness import sdh2
from harness.pads import PADS

XZ = ("x", "z")


@dataclass(frozen=True)
class Column:
    """One per-step quantity: where it is in a stored step, its unit and its components."""

    name: str
    unit: str  # "" for a pure number or a label
    meaning: str
    source: str  # key of the step dict ``harness.storage.store.load_trial`` returns
    parts: tuple[str, ...] = ()  # component names of a vector, () for a scalar
    kind: str = "float"  # float, int or str

    @property
    def key(self) -> str:
        """The name with its unit, as npz keys and CSV headers spell it (``alpha_rad``)."""
        return f"{self.name}_{self.unit}" if self.unit else self.name

    def part_keys(self) -> list[str]:
        """One CSV header per component (``q_knuckle_deg``), or the key of a scalar."""
        if not self.parts:
            return [self.key]
        suffix = f"_{self.unit}" if self.unit else ""
        return [f"{self.name}_{part}{suffix}" for part in self.parts]


COLUMNS: tuple[Column, ...] = (
    Column("step", "", "index of the step in the trial", "i", kind="int"),
    Column("direction", "", "+1 rolling counter-clockwise, -1 clockwise", "direction", kind="int"),
    Column("event", "", "'move', 'reverse:<reason>' when the step reversed instead, 'hold:edge' when a reversal at a pad edge was taken back", "event", kind="str"),
    Column("hand", "s", "time on the hand's own clock when the step's frame was read", "hand_s"),
    Column("q", "deg", "measured joint angles, SDH axis order", "q", sdh2.AXIS_NAMES),
    Column("q_cmd", "deg", "commanded joint angles before the step", "q_cmd", sdh2.AXIS_NAMES),
    Column("target", "deg", "joint angles commanded after the step (NaN when it reversed)", "target", sdh2.AXIS_NAMES),
    Column("p1", "m", "finger f1's contact on its undeformed pad surface, grasp frame", "p1", XZ),
    Column("p2", "m", "finger f2's contact on its undeformed pad surface, grasp frame", "p2", XZ),
    Column("s1", "m", "f1's contact on the object surface (pad indentation removed), grasp frame", "s1", XZ),
    Column("s2", "m", "f2's contact on the object surface, grasp frame", "s2", XZ),
    Column("n1", "", "outward unit normal of f1's pad at the contact, grasp frame", "n1", XZ),
    Column("n2", "", "outward unit normal of f2's pad at the contact, grasp frame", "n2", XZ),
    Column("u1", "m", "arc coordinate of f1's contact along its pad", "u1"),
    Column("u2", "m", "arc coordinate of f2's contact along its pad", "u2"),
    Column("d", "m", "distance between the two contacts (eq. 1)", "d"),
    Column("l1", "m", "signed arc f1's contact moved on its pad since the last step", "l1"),
    Column("l2", "m", "signed arc f2's contact moved on its pad since the last step", "l2"),
    Column("delta_alpha", "rad", "rotation this step, rolling estimator", "delta_alpha"),
    Column("alpha", "rad", "object rotation since the first step, rolling estimator", "alpha"),
    Column("delta_alpha_paper", "rad", "rotation this step by the paper's eq. (8)", "delta_alpha_paper"),
    Column("alpha_paper", "rad", "object rotation since the first step by eq. (8)", "alpha_paper"),
    Column("est_origin", "m", "the rolling estimator's object-frame origin, grasp frame", "est_origin", XZ),
    Column("force", "n", "mean pad force F_i = (F1 + F2) / 2 (eq. 6), newtons", "force"),
    Column("f1", "n", "f1's pad force, newtons", "f1"),
    Column("f2", "n", "f2's pad force, newtons", "f2"),
    Column("pad1", "", "the pad carrying f1's contact", "pad1", kind="str"),
    Column("pad2", "", "the pad carrying f2's contact", "pad2", kind="str"),
    Column("true_origin", "m", "simulator's true object origin, grasp frame (NaN on the real hand)", "true_origin", XZ),
    Column("true_theta", "rad", "simulator's true object rotation (NaN on the real hand)", "true_theta"),
)

FRAMES_KEY = "frames_counts"
FRAMES_MEANING = ("tactile frame, all six pads' cells in texel order (pad after pad, row * cols + col), "
                  "12-bit counts (0 = no contact or dead cell)")


def pad_key(pad) -> str:
    return f"frame_{pad.name}_counts"


def column_arrays(steps: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """Every ``COLUMNS`` entry as one array over the steps (``None`` becomes NaN)."""
    rows = [_with_truth(step) for step in steps]
    return {column.key: _array(column, rows) for column in COLUMNS}


def frame_arrays(steps: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """The frames as (N, 486) and per pad as (N, rows, cols), uint16 counts."""
    texels = sum(pad.rows * pad.cols for pad in PADS)
    flat = np.array([s["frame"] for s in steps], dtype=np.uint16).reshape(len(steps), texels)
    out = {FRAMES_KEY: flat}
    start = 0
    for pad in PADS:
        n = pad.rows * pad.cols
        out[pad_key(pad)] = flat[:, start:start + n].reshape(len(steps), pad.rows, pad.cols)
        start += n
    return out


def units() -> dict[str, dict[str, str]]:
    """Per key: unit and meaning (the npz's metadata and the export's documentation)."""
    out = {c.key: {"unit": _unit_text(c.unit), "meaning": c.meaning} for c in COLUMNS}
    out[FRAMES_KEY] = {"unit": "counts", "meaning": FRAMES_MEANING}
    for pad in PADS:
        out[pad_key(pad)] = {"unit": "counts", "meaning": f"{pad.name}'s cells, {pad.rows} rows x {pad.cols} columns"}
    return out


def _unit_text(unit: str) -> str:
    return {"n": "N", "": "1"}.get(unit, unit)


def _with_truth(step: dict[str, Any]) -> dict[str, Any]:
    """The step with the true pose as one (x, z) vector and a scalar angle."""
    x, z = step.get("true_x"), step.get("true_z")
    return {**step, "true_origin": None if x is None else (x, z), "true_theta": step.get("true_theta")}


def _array(column: Column, rows: list[dict[str, Any]]) -> np.ndarray:
    values = [row.get(column.source) for row in rows]
    if column.kind == "str":
        return np.array(["" if v is None else str(v) for v in values], dtype=str)
    if column.kind == "int":
        return np.array(values, dtype=np.int64)
    width = len(column.parts)
    blank = np.full(width, np.nan) if width else np.nan
    return np.array([blank if v is None else np.asarray(v, dtype=float) for v in values], dtype=float).reshape(
        (len(rows), width) if width else (len(rows),))
