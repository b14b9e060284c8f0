"""The novelty test: are the best model's residuals what the noise model expects?

A shape that is not enrolled can still fit an enrolled model well on most of the touched
boundary: a rounded square against a circle differs only near its corners, a flat only where
it bends. A global average of the residuals dilutes such a stretch, so the statistic is local:
the largest mean of the squared standardised residuals over any window of
``novelty_window_mm`` of boundary on either finger's portion. Squares are capped at
``novelty_cap`` so that one bad point (a slip, a dead cell) cannot fail a window alone. Under
the noise model a window's mean is about 1 (a little more for a Student-t); a stretch the model
does not have pushes it up wherever it is: on a flat, a corner, a concave or a curved part
alike, since the residual is a distance to the contour whatever its shape. The threshold
``novelty_max`` is measured on the zoo (the knowns' statistic against the unknowns').
"""

from __future__ import annotations

import numpy as np

from harness.recognition.signature import BIN_MM
from harness.spec import MatchSpec


def window_statistic(z: np.ndarray, spec: MatchSpec) -> float:
    """Largest windowed mean of capped z^2 along one portion (its whole length if shorter)."""
    if len(z) == 0:
        return 0.0
    sq = np.minimum(np.asarray(z, dtype=float) ** 2, spec.novelty_cap)
    width = max(1, min(len(sq), int(round(spec.novelty_window_mm / BIN_MM))))
    sums = np.convolve(sq, np.ones(width), mode="valid")
    return float(sums.max() / width)


def novelty_statistic(z1: np.ndarray, z2: np.ndarray, spec: MatchSpec) -> float:
    return max(window_statistic(z1, spec), window_statistic(z2, spec))


def is_novel(z1: np.ndarray, z2: np.ndarray, spec: MatchSpec) -> bool:
    """True when the residuals are too large somewhere for the model to be the object."""
    return novelty_statistic(z1, z2, spec) > spec.novelty_max
