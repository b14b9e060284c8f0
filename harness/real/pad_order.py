"""How the DSACON32m's texels map onto our pads: the one place the wire order is decided.

Matrices arrive in matrix order (2 * finger + part), each ``cells_y`` rows of ``cells_x`` texels,
texel ``y * cells_x + x``. Whether the controller's row 0 is the end of the pad nearest the
joint (as our ``harness.pads`` row 0 is) or the far end is *unconfirmed*: ``WIRE_ROW0_AT_JOINT``
is the one constant to change once a real pad has been pressed near its joint. The client and
the emulator both go through these functions, so changing it keeps them consistent.

The distal matrices are sent as 6 x 13 with 8 dead corner cells; ``from_wire`` zeroes every
cell that is not live, so a frame looks exactly like the simulator's.
"""

from __future__ import annotations

import numpy as np

from harness.pads import PADS, PadLayout
from harness.tactile import pack_values, unpack_values

#: *Unconfirmed*: True if the controller's row 0 of each matrix is the end nearest the joint.
WIRE_ROW0_AT_JOINT = True

TEXELS = sum(p.rows * p.cols for p in PADS)


def from_wire(flat: np.ndarray, layouts: tuple[PadLayout, ...] = PADS, row0_at_joint: bool = WIRE_ROW0_AT_JOINT
              ) -> list[np.ndarray]:
    """Six (rows, cols) uint16 matrices in our row order, non-live cells zeroed."""
    pads = unpack_values(np.asarray(flat, dtype=np.uint16), layouts)
    out = []
    for layout, values in zip(layouts, pads):
        values = values if row0_at_joint else values[::-1]
        out.append(np.where(layout.live_mask, values, 0).astype(np.uint16))
    return out


def to_wire(pads: list[np.ndarray], row0_at_joint: bool = WIRE_ROW0_AT_JOINT) -> np.ndarray:
    """Inverse of ``from_wire`` (for the emulator): the flat texel array the controller sends."""
    return pack_values([np.asarray(v) if row0_at_joint else np.asarray(v)[::-1] for v in pads])
