"""Where an object presses deepest into the distal pad's rounded tip: a fit of the pressure profile.

``tactile.contact_row`` takes the vertex of a parabola through the row means. That is right
wherever the pad and the object curve alike on both sides of the contact: on the flat part, or
well on the tip. Near the end of the flat part they do not: the pad curves away on the tip side
only, so the pressure falls off faster there and the vertex leans towards the flat part, the
more the larger the object (a 40 mm circle pressed 2 mm touches the pad over 25 mm). On the
calibration shapes of ``harness.sim.sensing``, with no along-pad map, the vertex was 0.3 mm
behind the engine's contact (median) in the first 2 mm of the tip, with a p95 of 1.2 mm, and
0.7 mm behind in the last 2 mm of the flat part, p95 2.7 mm; a map per arc coordinate cannot
take that out, since it grows with the object's radius. At the last rows the patch is cut off
by the pad's end, and the vertex or centroid of what is left lies short of the contact.

So where the patch reaches the tip (``applies``), the contact is where a model of the profile
fits the row means best (``contact_u``). The object, locally a circle of curvature ``kappa``,
touches the pad's undeformed surface at arc coordinate ``u_c`` and is pressed in by the depth
its force gives (force over ``SensorSpec.stiffness_n_per_m``). A row's penetration is that depth
less the gap between the two surfaces there: the pad's own drop below its tangent at ``u_c``
(exact, from the pad's outline) and the object's, ``kappa / 2 * t**2`` along that tangent. A
row's value is then the sensor model's (``SensorSpec``): the skin-spread penetration's share of
the pad's load, and 0 below the threshold. ``u_c`` and ``kappa`` are searched on a grid, coarse
then fine; the values' scale is the pad's total, so no other parameter is fitted.

What the fit assumes: a convex stretch of the object presses the pad (a flat face or a corner
gives a profile the model fits too, with ``kappa`` 0 or large); the sensor model of
``SensorSpec``, which the simulator honours and a real pad would be calibrated to. A patch of
one lit row says nothing of where along that row the object presses, so it keeps the vertex.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from harness.pads import PadLayout
from harness.spec import SensorSpec

#: The fit is used when the patch's last lit row (its mean at least ``LIT_SHARE`` of the peak
#: row's) lies at or beyond the last half pitch of the flat part: the profile then meets the tip.
LIT_SHARE = 0.1
#: The fewest rows with any value the fit takes: a patch of one row keeps the row vertex (the
#: row's centre); fitted, one on the pad's last row went up to a pitch beyond the pad's end.
MIN_ROWS = 2
#: Object curvatures the coarse search tries (1/m): a flat face, radii from 200 mm down to a 2 mm
#: corner. The fine search tries the best one, its neighbours and the points halfway to them.
KAPPA = np.array([0.0, 5.0, 10.0, 20.0, 30.0, 45.0, 60.0, 80.0, 100.0, 130.0, 170.0, 220.0, 300.0, 400.0, 550.0])
#: The grid of contact coordinates (m apart); the coarse search's step, the fine search's step
#: and reach (in grid steps: 0.4 mm, 0.05 mm, 0.8 mm); the coarse search's reach on either side
#: of its centre (m). A fine reach of two coarse steps follows the valley along which a little
#: more curvature and a contact a little further along fit alike.
FINE_STEP_M = 2.5e-5
COARSE_EVERY = 16
FINE_EVERY = 2
FINE_REACH = 32
REACH_M = 4.0e-3
#: Rows compared beyond the lit ones on either side: they read 0, and a too wide profile would not.
WINDOW_ROWS = 2


def applies(layout: PadLayout, means: np.ndarray) -> bool:
    """Whether the patch of row ``means`` reaches the rounded tip of a pad that has one, over at
    least ``MIN_ROWS`` rows (one lit row says nothing of where along it the object presses)."""
    if layout.tip_radius <= 0.0 or np.count_nonzero(means > 0.0) < MIN_ROWS:
        return False
    lit = np.flatnonzero(means >= LIT_SHARE * means.max())
    return bool(layout.row_u(lit[-1]) >= -layout.pitch / 2.0)


def contact_u(layout: PadLayout, means: np.ndarray, total: float, sensor: SensorSpec, guess_u: float) -> float:
    """The arc coordinate (m) of the contact whose modelled profile fits the row ``means`` best.

    ``total`` is the patch's summed value (its force times ``counts_per_newton``), ``guess_u``
    where the coarse search is centred: the row means' centroid, within 3.5 mm of the exact
    contact in all 8,279 such frames of the sensing bench's shapes (p99 2.2 mm)."""
    u_grid, drop, along2 = _table(layout)
    depth = total / sensor.counts_per_newton / sensor.stiffness_n_per_m
    lit = np.flatnonzero(means > 0.0)
    rows = slice(max(lit[0] - WINDOW_ROWS, 0), lit[-1] + WINDOW_ROWS + 1)  # the rest predict 0 and read 0
    fit = _Fit(means[rows], drop, along2, rows, layout.live_per_row[rows], total, depth, sensor)
    last = len(u_grid) - 1
    centre = int(np.clip(np.searchsorted(u_grid, guess_u), 0, last))
    reach = int(round(REACH_M / FINE_STEP_M))
    coarse = np.arange(max(centre - reach, 0), min(centre + reach, last) + 1, COARSE_EVERY)
    at, k = fit.best(coarse, KAPPA)
    fine = np.arange(max(at - FINE_REACH, 0), min(at + FINE_REACH, last) + 1, FINE_EVERY)
    at, _ = fit.best(fine, np.interp(np.arange(k - 1.0, k + 1.01, 0.5), np.arange(len(KAPPA)), KAPPA))
    return float(u_grid[at])


class _Fit:
    """One pad's row means and the model's terms over its window of rows."""

    def __init__(self, means, drop, along2, rows: slice, live, total: float, depth: float, sensor: SensorSpec):
        self.means, self.drop, self.along2, self.rows, self.live = means, drop, along2, rows, live
        self.total, self.depth, self.sensor = total, depth, sensor

    def best(self, grid: np.ndarray, kappas: np.ndarray) -> tuple[int, int]:
        """(grid index, index into ``kappas``) of the hypothesis whose predicted row means fit best."""
        drop, along2 = self.drop[grid, self.rows], self.along2[grid, self.rows]
        gap = drop[:, None, :] + (0.5 * kappas)[None, :, None] * along2[:, None, :]
        spread = self.sensor.spread_m
        x = (self.depth - gap) / spread
        weight = np.maximum(x, 0.0) + np.log1p(np.exp(-np.abs(x)))  # softplus (4x faster than logaddexp)
        norm = weight @ self.live
        predicted = weight * (self.total / np.where(norm > 0.0, norm, np.inf))[..., None]
        predicted[predicted < self.sensor.threshold_counts] = 0.0
        misfit = ((predicted - self.means) ** 2) @ self.live
        i, k = np.unravel_index(int(np.argmin(misfit)), misfit.shape)
        return int(grid[i]), int(k)


@lru_cache(maxsize=8)
def _table(layout: PadLayout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For contact coordinates every ``FINE_STEP_M`` over the pad (one pitch beyond its edges):
    the coordinates, and for each the pad's drop below its tangent there at every row's centre
    (m) and the square of the rows' distance along that tangent (m^2)."""
    lo, hi = layout.u_range
    u_grid = np.arange(lo - layout.pitch, hi + layout.pitch + FINE_STEP_M / 2, FINE_STEP_M)
    rows_xz, _ = layout.surface(layout.row_u(np.arange(layout.rows, dtype=float)))
    point, normal = layout.surface(u_grid)
    tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=-1)
    offset = rows_xz[None, :, :] - point[:, None, :]
    drop = -(offset * normal[:, None, :]).sum(axis=-1)
    along = (offset * tangent[:, None, :]).sum(axis=-1)
    return u_grid, drop, along ** 2
