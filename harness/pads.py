"""Where the tactile cells of the SDH2's six DSA 9205 pads sit on the fingers (paper Table I).

A pad is a grid of 3.4 mm cells laid on a finger link's inner surface. Its rows run along the
finger, its columns across it. The distal pad follows the rounded fingertip, so a cell's position
is found from its arc-length coordinate ``u`` along the surface, which is what makes sub-cell
contact centroids on the curved tip meaningful.

Link frames (both backends): local x is the pad's outward normal on the flat part, local y runs
across the finger, local z runs along the link from its joint. Matrix index = 2 * finger + part
(0 proximal, 1 distal), texel order ``row * cols + col``; here row 0 is the end nearest the joint.
How the DSACON32m orders rows on the wire is *unconfirmed*; ``harness.real`` maps it in one place.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from harness import sdh2

PITCH = 0.0034


@dataclass(frozen=True)
class PadLayout:
    """One pad: its grid, which cells are live, and the surface it lies on.

    ``u0`` is the arc coordinate (m) of row 0's centre; the flat surface runs up to ``u = 0`` at
    link height ``z_flat_end``, after which a pad with ``tip_radius > 0`` wraps around the tip.
    """

    name: str
    finger: int
    part: str  # "proximal" or "distal"
    rows: int
    cols: int
    live: tuple[tuple[bool, ...], ...]
    u0: float
    z_flat_end: float
    half_thickness: float
    tip_radius: float = 0.0
    pitch: float = PITCH

    @property
    def matrix_index(self) -> int:
        return 2 * self.finger + (0 if self.part == "proximal" else 1)

    @cached_property
    def live_mask(self) -> np.ndarray:
        return np.array(self.live, dtype=bool)

    @cached_property
    def live_per_row(self) -> np.ndarray:
        """Live cells in each row (the tip rows have four, the flat rows six), as floats."""
        return self.live_mask.sum(axis=1).astype(float)

    @property
    def live_cells(self) -> int:
        return int(self.live_mask.sum())

    def row_u(self, row: np.ndarray | float) -> np.ndarray:
        """Arc coordinate (m) of a (fractional) row index."""
        return self.u0 + np.asarray(row, dtype=float) * self.pitch

    def col_y(self, col: np.ndarray | float) -> np.ndarray:
        """Across-finger coordinate (m) of a (fractional) column index."""
        return (np.asarray(col, dtype=float) - (self.cols - 1) / 2.0) * self.pitch

    def surface(self, u: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Planar point (x, z) and outward normal (nx, nz) on the link at arc coordinate ``u``.

        Returns two (..., 2) arrays in the link frame. Beyond the flat part the surface is an arc of
        ``tip_radius`` centred on the link's centre line.
        """
        u = np.asarray(u, dtype=float)
        flat = u <= 0.0
        point = np.empty(u.shape + (2,))
        normal = np.empty(u.shape + (2,))
        point[..., 0] = self.half_thickness
        point[..., 1] = self.z_flat_end + u
        normal[..., 0] = 1.0
        normal[..., 1] = 0.0
        if self.tip_radius > 0.0:
            psi = np.where(flat, 0.0, u / self.tip_radius)
            arc_point = np.stack([self.tip_radius * np.cos(psi), self.z_flat_end + self.tip_radius * np.sin(psi)], -1)
            arc_normal = np.stack([np.cos(psi), np.sin(psi)], -1)
            point = np.where(flat[..., None], point, arc_point)
            normal = np.where(flat[..., None], normal, arc_normal)
        return point, normal

    def depth_below(self, local_xz: np.ndarray) -> np.ndarray:
        """How far (m) link-frame points (..., 2) lie inside the pad's undeformed surface: below
        the flat part, or inside the tip's arc beyond it (negative outside)."""
        local_xz = np.asarray(local_xz, dtype=float)
        x, z = local_xz[..., 0], local_xz[..., 1]
        flat = self.half_thickness - x
        if self.tip_radius <= 0.0:
            return flat
        return np.where(z <= self.z_flat_end, flat, self.tip_radius - np.hypot(x, z - self.z_flat_end))

    def u_of(self, local_xz: np.ndarray) -> np.ndarray:
        """Arc coordinate of the surface point nearest to (..., 2) link-frame points (x, z)."""
        local_xz = np.asarray(local_xz, dtype=float)
        u_flat = local_xz[..., 1] - self.z_flat_end
        if self.tip_radius <= 0.0:
            return u_flat
        psi = np.arctan2(local_xz[..., 1] - self.z_flat_end, local_xz[..., 0])
        return np.where(u_flat <= 0.0, u_flat, np.clip(psi, 0.0, np.pi / 2) * self.tip_radius)

    @property
    def u_range(self) -> tuple[float, float]:
        """Arc coordinates of the pad's two outer cell edges."""
        return (float(self.row_u(-0.5)), float(self.row_u(self.rows - 0.5)))

    @cached_property
    def cell_rc(self) -> np.ndarray:
        """(n_live, 2) row and column indices of the live cells, in texel order."""
        rows, cols = np.nonzero(self.live_mask)
        return np.stack([rows, cols], -1)

    @cached_property
    def cell_points(self) -> np.ndarray:
        """(n_live, 3) live-cell centres on the pad surface, link frame."""
        (x, z), _ = self._cell_surface()
        y = self.col_y(self.cell_rc[:, 1])
        return np.stack([x, y, z], -1)

    @cached_property
    def cell_normals(self) -> np.ndarray:
        """(n_live, 3) outward unit normals of the live cells, link frame."""
        _, (nx, nz) = self._cell_surface()
        return np.stack([nx, np.zeros_like(nx), nz], -1)

    def _cell_surface(self):
        point, normal = self.surface(self.row_u(self.cell_rc[:, 0]))
        return (point[:, 0], point[:, 1]), (normal[:, 0], normal[:, 1])


def _proximal(finger: int) -> PadLayout:
    rows, cols = 14, 6
    z_mid = sdh2.L1 / 2.0
    z_end = z_mid + (rows - 1) / 2.0 * PITCH  # centre of the last row
    live = tuple(tuple(True for _ in range(cols)) for _ in range(rows))
    return PadLayout(
        name=f"finger{finger}_proximal", finger=finger, part="proximal", rows=rows, cols=cols, live=live,
        u0=-(rows - 1) * PITCH, z_flat_end=z_end, half_thickness=sdh2.HALF_THICKNESS,
    )


def _distal(finger: int) -> PadLayout:
    rows, cols, flat_rows = 13, 6, 9
    live = tuple(
        tuple(r < flat_rows or 0 < c < cols - 1 for c in range(cols)) for r in range(rows)
    )
    z_arc = sdh2.L2 - sdh2.TIP_RADIUS
    return PadLayout(
        name=f"finger{finger}_distal", finger=finger, part="distal", rows=rows, cols=cols, live=live,
        u0=-(flat_rows - 0.5) * PITCH, z_flat_end=z_arc, half_thickness=sdh2.HALF_THICKNESS,
        tip_radius=sdh2.TIP_RADIUS,
    )


#: The six pads in matrix order: (finger 0 proximal, finger 0 distal, thumb ..., finger 2 ...).
PADS: tuple[PadLayout, ...] = tuple(
    layout for finger in (0, 1, 2) for layout in (_proximal(finger), _distal(finger))
)
PAD_BY_NAME = {pad.name: pad for pad in PADS}
