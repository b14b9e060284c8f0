"""How far each reconstructed boundary point may be off: the per-point scale of the likelihood.

A signature point is the mean of the reconstruction's samples in one 0.5 mm arc bin
(``signature._binned``); the trial sweeps each stretch three times back and forth, so a bin holds
samples from several passes. Their disagreement is the reconstruction's own measure of its
error there: it grows with the tactile noise (the contact centroids wander), with dead cells and
with the step count (eqs. 9-16 integrate L1, L2 step by step, so a late pass has drifted further
than an early one). The scale of a point is the root sum of squares of

* that spread (RMS distance of the bin's samples from their mean),
* the contact localisation of one sample, from the sensor spec: the centroid of a contact
  spread over ``CONTACT_CELLS`` cells with ``noise_counts`` of noise each, at the grasp's signal,
  times the pad pitch (0.03 mm at the default noise, 0.1 mm at ``high``), and
* ``MatchSpec.sigma_floor_mm``: what passes share and so cannot show (the pad-indentation model,
  the rolling estimate's common error, the model contour's own resolution).

Nothing here reads the simulator's truth.
"""

from __future__ import annotations

import numpy as np

from harness.recognition.reconstruct import Reconstruction
from harness.recognition.signature import BIN_MM
from harness.spec import MatchSpec, SensorSpec

#: Cells under one contact (a fingertip pressing a prism at 3 N covers about 3 x 3).
CONTACT_CELLS = 9
PAD_PITCH_MM = 3.4
GRASP_FORCE_N = 3.0


def localisation_mm(sensor: SensorSpec, force_n: float = GRASP_FORCE_N) -> float:
    """Standard deviation of one contact centroid (mm) under the sensor's noise model."""
    signal = max(sensor.counts_per_newton * force_n, 1.0)
    noise = sensor.noise_counts * np.sqrt(CONTACT_CELLS)
    dead = PAD_PITCH_MM * np.sqrt(sensor.dead_cell_fraction)  # a dead cell under the contact shifts it
    return float(np.hypot(PAD_PITCH_MM * noise / signal, dead))


def arc_bins(arc_mm: np.ndarray) -> list[np.ndarray]:
    """The samples of each non-empty arc bin, in the order of the signature's bins (the same
    edges as ``signature._binned``)."""
    lo, hi = float(arc_mm.min()), float(arc_mm.max())
    edges = np.arange(lo, hi + BIN_MM, BIN_MM)
    index = np.clip(np.searchsorted(edges, arc_mm, side="right") - 1, 0, len(edges) - 1)
    members = [m for m in (np.flatnonzero(index == k) for k in range(len(edges))) if len(m)]
    if len(members) < 2:  # the signature then takes the two end samples
        return [np.array([int(np.argmin(arc_mm))]), np.array([int(np.argmax(arc_mm))])]
    return members


def bin_spread_mm(points_mm: np.ndarray, arc_mm: np.ndarray) -> np.ndarray:
    """RMS distance of each arc bin's samples from their mean, in the signature's bin order."""
    return np.array([float(np.sqrt(np.mean(np.sum((points_mm[m] - points_mm[m].mean(axis=0)) ** 2, axis=1))))
                     for m in arc_bins(arc_mm)])


def point_scales(recon: Reconstruction, spec: MatchSpec, sensor: SensorSpec | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Per-point scales (mm) for the signature's curve1 and curve2."""
    base = np.hypot(spec.sigma_floor_mm, localisation_mm(sensor or SensorSpec()))
    out = []
    for points, arc in ((recon.f1, recon.arc1), (recon.f2, recon.arc2)):
        spread = bin_spread_mm(points * 1000.0, arc * 1000.0)
        out.append(np.sqrt(base ** 2 + (spec.spread_weight * spread) ** 2))
    return out[0], out[1]


def uniform_scales(sig, sigma_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """The same scale everywhere (a signature without its reconstruction, e.g. in tests)."""
    return np.full(len(sig.curve1), sigma_mm), np.full(len(sig.curve2), sigma_mm)
