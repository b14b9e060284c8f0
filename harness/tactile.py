"""A tactile frame as both backends deliver it: six pads of 12-bit cell values, summarised.

A backend produces raw value matrices (one per pad, dead and non-live cells 0); ``summarise``
turns them into what the controller needs per pad: contact mask, normal force, the sub-cell
contact centroid (in pad coordinates, in the link frame and in the hand frame), the contact
normal and an indentation estimate. Hand-frame quantities use the link poses the caller passes
(the hand's kinematics at the frame's joint angles), so sim and real share this code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness import pad_profile
from harness.pads import PADS, PadLayout
from harness.spec import SensorSpec


_ARANGE = np.arange(64, dtype=float)


@dataclass(frozen=True)
class PadReading:
    """One pad's summary. Positions in metres; ``None`` where the pad has no contact."""

    layout: PadLayout
    values: np.ndarray  # (rows, cols) uint16
    force_n: float
    centroid_rc: np.ndarray | None  # fractional (row, col)
    centroid_uv: np.ndarray | None  # (u, y) on the pad surface
    centroid_link: np.ndarray | None  # (3,) link frame
    normal_link: np.ndarray | None  # (3,) link frame, outward
    centroid_hand: np.ndarray | None  # (3,) palm frame
    normal_hand: np.ndarray | None
    indentation_m: float
    tangent_hand: np.ndarray | None = None  # (3,) palm frame, the direction of growing u

    @property
    def name(self) -> str:
        return self.layout.name

    @property
    def mask(self) -> np.ndarray:
        return self.values > 0

    @property
    def contact_cells(self) -> int:
        return int(np.count_nonzero(self.values))

    @property
    def in_contact(self) -> bool:
        return self.centroid_rc is not None


@dataclass(frozen=True)
class TactileFrame:
    """Six pads in matrix order, with the time the frame was taken (s, backend clock)."""

    pads: tuple[PadReading, ...]
    time_s: float

    def pad(self, name: str) -> PadReading:
        for reading in self.pads:
            if reading.name == name:
                return reading
        raise KeyError(name)

    def distal(self, finger: int) -> PadReading:
        return self.pads[2 * finger + 1]

    def proximal(self, finger: int) -> PadReading:
        return self.pads[2 * finger]

    def values(self) -> list[np.ndarray]:
        return [reading.values for reading in self.pads]


def live_values(layout: PadLayout, values: np.ndarray) -> np.ndarray:
    """A pad's values with its non-live cells at 0, as uint16 (what a reading keeps)."""
    return np.where(layout.live_mask, values, 0).astype(np.uint16)


def summarise_pad(layout: PadLayout, values: np.ndarray, sensor: SensorSpec,
                  link_pose: np.ndarray | None = None) -> PadReading:
    """Summarise one pad's (rows, cols) values; ``link_pose`` is the link's 4x4 palm transform."""
    if not np.any(values):
        return PadReading(layout, np.zeros(values.shape, np.uint16), 0.0, None, None, None, None, None, None, 0.0)
    values = live_values(layout, values)
    total = float(values.sum(dtype=np.int64))
    if total <= 0.0:
        return PadReading(layout, values, 0.0, None, None, None, None, None, None, 0.0)
    whole = values.astype(float)
    weights = contact_patch(layout, whole)
    patch_total = total if weights is whole else float(weights.sum())
    force = patch_total / sensor.counts_per_newton
    rc = np.array([along_pad_row(layout, weights, patch_total, sensor),
                   weights.sum(axis=0) @ _ARANGE[: values.shape[1]] / patch_total])
    u = float(sensor.corrected_u(layout.part, float(layout.row_u(rc[0]))))
    y = float(layout.col_y(rc[1]))
    (px, pz), (nx, nz) = (a.ravel() for a in layout.surface(u))
    centroid_link = np.array([px, y, pz])
    normal_link = np.array([nx, 0.0, nz])
    centroid_hand = normal_hand = tangent_hand = None
    if link_pose is not None:
        centroid_hand = link_pose[:3, :3] @ centroid_link + link_pose[:3, 3]
        normal_hand = link_pose[:3, :3] @ normal_link
        tangent_hand = link_pose[:3, :3] @ np.array([-nz, 0.0, nx])  # the surface's d/du
    indentation = force / sensor.stiffness_n_per_m
    return PadReading(layout, values, force, rc, np.array([u, y]), centroid_link, normal_link,
                      centroid_hand, normal_hand, indentation, tangent_hand)


def contact_patch(layout: PadLayout, weights: np.ndarray) -> np.ndarray:
    """The pad's values without the rows that are noise: of the runs of rows with any value, the
    one around the row whose mean value peaks, and every other run whose own peak reaches
    ``PATCH_SHARE`` of that row's (a concave object bridging the pad presses it in two places).

    A noisy cell that passes the threshold away from the contact would otherwise pull the
    centroid (and the row vertex, where it falls back to the centroid) towards itself: at
    ``--noise high`` (10 counts of noise against a 12-count threshold) about one cell in nine
    passes on its own. Such cells also added to the pad's force, so to the indentation the
    contact point is moved in by, and so to every reconstructed point (``--noise high``: a
    reconstruction RMS of 0.23-0.31 mm on Table II, 0.07-0.12 with the patch; docs/measurements.md).
    So the contact's place, force and indentation are the patch's; ``values`` stay the pad's."""
    means = row_means(layout, weights)
    lit = np.flatnonzero(means > 0.0)
    if lit[-1] - lit[0] + 1 == len(lit):
        return weights  # one unbroken run, the peak's: the common case, on every frame
    peak = float(means.max())
    keep = np.zeros(len(means), dtype=bool)
    for run in np.split(lit, np.flatnonzero(np.diff(lit) > 1) + 1):
        keep[run] = means[run].max() >= PATCH_SHARE * peak
    if keep[lit].all():
        return weights  # nothing to leave out
    patch = weights.copy()
    patch[~keep] = 0.0
    return patch


#: A run of rows apart from the contact's is a second contact, not noise, when its peak row's
#: mean reaches this share of the contact's (a noise cell of 12-30 counts alone in a row of six
#: makes a mean of 2-5 counts).
PATCH_SHARE = 0.1


#: Rows whose mean value reaches this share of the peak row's take part in the vertex fit
#: (measured on the calibration shapes, ``harness.sim.sensing``: 0.1 beat 0.2, 0.35 and 3 rows).
FIT_SHARE = 0.1
#: A fitted parabola that falls by less than this share of the peak over the lit rows is no peak.
FLAT_DROP = 0.2


def row_means(layout: PadLayout, weights: np.ndarray) -> np.ndarray:
    """Each row's mean value over its live cells (the tip rows have four, the flat rows six)."""
    live = layout.live_per_row
    return np.divide(weights.sum(axis=1), live, out=np.zeros(len(live)), where=live > 0)


def contact_row(layout: PadLayout, weights: np.ndarray) -> float:
    """The (fractional) row of the contact's centre: where the pressure along the pad peaks.

    Two biases of the plain centroid are removed. The tip rows have four live cells, the flat
    rows six, so a centroid of row sums leans towards the flat part; the mean over each row's
    live cells does not. And a patch of a few rows, or one cut off by the pad's end, pulls the
    centroid towards the cells it has; the pressure of a curved object on the pad falls off
    from its centre like a parabola, so the vertex of a parabola fitted to the rows near the
    peak finds the centre between cells. Where the fit is not a clear peak (fewer than three
    rows, no clear fall from the middle as under a flat face, or a vertex outside the lit rows),
    the centroid of the row means is used.
    """
    return _peak_row(row_means(layout, weights))


def _peak_row(means: np.ndarray) -> float:
    """``contact_row`` from the row means."""
    rows = np.arange(len(means), dtype=float)
    centroid = float(means @ rows / means.sum())
    lit = np.flatnonzero(means >= FIT_SHARE * means.max())
    if len(lit) < 3:
        return centroid
    a, b, _ = np.polyfit(rows[lit], means[lit], 2, w=np.sqrt(means[lit]))
    if a >= 0.0:
        return centroid
    vertex = -b / (2.0 * a)
    if not lit[0] - 1.0 <= vertex <= lit[-1] + 1.0:
        return centroid
    reach = max(vertex - lit[0], lit[-1] - vertex)
    if -a * reach ** 2 < FLAT_DROP * means.max():
        return centroid  # no peak: a flat face pressed evenly, whose centre is the centroid
    return float(vertex)


def along_pad_row(layout: PadLayout, weights: np.ndarray, total: float, sensor: SensorSpec) -> float:
    """The (fractional) row of the contact: the profile fit of ``pad_profile`` where the patch
    reaches a rounded tip (and ``SensorSpec.tip_profile_fit`` is on), else ``contact_row``."""
    means = row_means(layout, weights)
    if not sensor.tip_profile_fit or not pad_profile.applies(layout, means):
        return _peak_row(means)
    centroid = float(means @ np.arange(len(means)) / means.sum())
    u = pad_profile.contact_u(layout, means, total, sensor, float(layout.row_u(centroid)))
    return (u - layout.u0) / layout.pitch


def summarise(values: list[np.ndarray], sensor: SensorSpec, link_poses: np.ndarray | None,
              time_s: float, layouts: tuple[PadLayout, ...] = PADS) -> TactileFrame:
    """Summarise all pads; ``link_poses`` is (6, 4, 4) in matrix order or ``None``."""
    readings = tuple(
        summarise_pad(layout, v, sensor, None if link_poses is None else link_poses[i])
        for i, (layout, v) in enumerate(zip(layouts, values))
    )
    return TactileFrame(readings, time_s)


def pack_values(values: list[np.ndarray]) -> np.ndarray:
    """All pads' values as one flat uint16 array in texel order (6x14 + 6x13 per finger = 486)."""
    return np.concatenate([np.asarray(v, dtype=np.uint16).ravel() for v in values])


def unpack_values(flat: np.ndarray, layouts: tuple[PadLayout, ...] = PADS) -> list[np.ndarray]:
    """Inverse of ``pack_values``."""
    out, start = [], 0
    for layout in layouts:
        n = layout.rows * layout.cols
        out.append(np.asarray(flat[start:start + n], dtype=np.uint16).reshape(layout.rows, layout.cols))
        start += n
    if start != len(flat):
        raise ValueError(f"expected {start} texels, got {len(flat)}")
    return out
