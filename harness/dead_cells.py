"""Cells that have stopped reading, found from the frames themselves, and filled in.

A DSA cell can die: it reads 0 whatever presses on it. Under a contact that is a hole in the
pressure image, and every centroid computed over it leans away from the hole. The bias is the
same on every pass over that part of the pad, so the passes' spread (``recognition.uncertainty``)
cannot show it: at ``--noise high`` (1 % dead cells) it was the larger part of the error of the
Table II ellipse at seeds 2 and 7 (0.38 and 0.41 mm RMS with the dead cells, 0.29 and 0.20
without, the same noise otherwise).

A live cell inside a contact does not read 0: pressure on an elastic pad falls off smoothly, so
when both neighbours of a cell on one line (along the pad or across it) read well above the
threshold, and so does another cell of its row, the cell should too. The row condition is for
concave objects: a prism's pressure barely changes across the pad, so a bean whose two lobes
press two patches one row apart leaves that whole row at 0, a gap and not a hole (without it,
the default bean's trial at seed 2 had cells filled that were never dead). A cell seen so
``STRIKES`` times is taken as dead until it reads something again; while it is, its value is
the mean of its live 4-neighbours that are not dead, a linear fill that also serves when the
contact has moved to one side of it. Only the summary
uses the filled values (``Hand.read_tactile``): the frame keeps what the pads sent.

Nothing here depends on the backend, and nothing is known in advance: the sim's seeded dead
cells are not read, the real hand's are found the same way.
"""

from __future__ import annotations

import numpy as np

from harness.pads import PADS, PadLayout

#: Neighbours count as pressed when they read this many times the sensor's threshold.
STRONG_THRESHOLDS = 4.0
#: Frames a cell must look dead in before it is filled.
STRIKES = 2


class DeadCells:
    """Per pad, the cells that look dead so far; one per hand, updated with every frame."""

    def __init__(self, threshold_counts: float, layouts: tuple[PadLayout, ...] = PADS):
        self.layouts = layouts
        self.strong = STRONG_THRESHOLDS * max(threshold_counts, 1.0)
        self.strikes = [np.zeros((p.rows, p.cols), dtype=int) for p in layouts]
        self.suspects = [False] * len(layouts)  # per pad: any strikes at all (skips idle pads)

    def dead(self, pad: int) -> np.ndarray:
        """The pad's cells taken as dead now, (rows, cols) bool."""
        return self.strikes[pad] >= STRIKES

    def found(self) -> dict[str, list[list[int]]]:
        """The cells taken as dead now, as [row, column] per pad name (pads without any left
        out): what a trial reports, so a user learns that a pad has cells to be looked at."""
        out = {}
        for i, layout in enumerate(self.layouts):
            cells = np.argwhere(self.dead(i))
            if len(cells):
                out[layout.name] = cells.tolist()
        return out

    def repair(self, values: list[np.ndarray]) -> list[np.ndarray]:
        """Learn from this frame, then return it with the dead cells filled (the same list
        object when no cell is dead, so a healthy pad costs nothing). Runs at every frame."""
        out = None
        for i, (layout, v) in enumerate(zip(self.layouts, values)):
            if self._learn(i, layout, v):
                out = list(values) if out is None else out
                dead = self.dead(i)
                out[i] = _filled(v, dead, layout.live_mask & ~dead)
        return values if out is None else out

    def _learn(self, i: int, layout: PadLayout, v: np.ndarray) -> bool:
        """Count this frame's holes under a contact; True when the pad has dead cells now."""
        strikes = self.strikes[i]
        pressed = layout.live_mask & (v >= self.strong)
        if pressed.any():
            strikes[(v == 0) & layout.live_mask & _between(pressed) & pressed.any(axis=1, keepdims=True)] += 1
        elif not self.suspects[i]:
            return False
        strikes[v > 0] = 0  # it reads: it is not dead (or no longer)
        self.suspects[i] = bool(strikes.any())
        return self.suspects[i] and bool((strikes >= STRIKES).any())


def _between(mask: np.ndarray) -> np.ndarray:
    """Where both neighbours on one line, along the pad (rows) or across it (columns), are set."""
    out = np.zeros_like(mask)
    out[1:-1] = mask[:-2] & mask[2:]
    out[:, 1:-1] |= mask[:, :-2] & mask[:, 2:]
    return out


def _filled(v: np.ndarray, holes: np.ndarray, donors: np.ndarray) -> np.ndarray:
    """``v`` with each hole set to the mean of its donor 4-neighbours (left at 0 without any)."""
    values = np.where(donors, v, 0).astype(float)
    padded_v = np.pad(values, 1)
    padded_d = np.pad(donors, 1).astype(float)
    total = padded_v[:-2, 1:-1] + padded_v[2:, 1:-1] + padded_v[1:-1, :-2] + padded_v[1:-1, 2:]
    count = padded_d[:-2, 1:-1] + padded_d[2:, 1:-1] + padded_d[1:-1, :-2] + padded_d[1:-1, 2:]
    out = v.copy()
    fill = holes & (count > 0)
    out[fill] = np.rint(total[fill] / count[fill]).astype(v.dtype)
    return out
