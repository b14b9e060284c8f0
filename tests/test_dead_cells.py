"""Dead cells found from the frames and filled in (``harness.dead_cells``), and what the hand
reports with them."""

import numpy as np
import pytest

from harness.dead_cells import STRIKES, DeadCells
from harness.pads import PADS
from harness.spec import SensorSpec
from harness.tactile import contact_row, summarise

DISTAL = 1  # finger 0's distal pad, in matrix order
LAYOUT = PADS[DISTAL]


def _frame(centre_row: float, dead: tuple[int, int] | None = None, peak: float = 400.0) -> list[np.ndarray]:
    """All six pads, finger 0's distal pad pressed by a curved object centred at ``centre_row``."""
    rows = np.arange(LAYOUT.rows, dtype=float)[:, None]
    profile = peak * np.clip(1.0 - ((rows - centre_row) / 2.8) ** 2, 0.0, None)
    cols = np.exp(-0.5 * ((np.arange(LAYOUT.cols) - 2.5) / 1.5) ** 2)[None, :]
    pad = np.where(LAYOUT.live_mask, np.rint(profile * cols), 0).astype(np.uint16)
    if dead is not None:
        pad[dead] = 0
    values = [np.zeros((p.rows, p.cols), np.uint16) for p in PADS]
    values[DISTAL] = pad
    return values


def test_a_cell_that_reads_nothing_under_a_contact_is_taken_as_dead_after_a_few_frames():
    cells = DeadCells(SensorSpec().threshold_counts)
    for k in range(STRIKES):
        assert not cells.dead(DISTAL)[5, 2]
        cells.repair(_frame(5.0, dead=(5, 2)))
    assert cells.dead(DISTAL)[5, 2] and cells.dead(DISTAL).sum() == 1


def test_the_filled_cell_moves_the_contact_back_to_where_it_presses():
    cells = DeadCells(SensorSpec().threshold_counts)
    for _ in range(STRIKES):
        cells.repair(_frame(5.0, dead=(5, 2)))
    # later the contact has rolled on: the dead cell sits on the patch's flank
    holed = _frame(6.2, dead=(5, 2))
    repaired = cells.repair(holed)
    truth = contact_row(LAYOUT, _frame(6.2)[DISTAL].astype(float))
    with_hole = contact_row(LAYOUT, holed[DISTAL].astype(float))
    filled = contact_row(LAYOUT, repaired[DISTAL].astype(float))
    assert abs(with_hole - truth) > 0.1  # the bias the filling removes
    assert abs(filled - truth) < abs(with_hole - truth) / 3
    assert holed[DISTAL][5, 2] == 0  # the frame the pads sent is not changed


def test_the_edge_of_a_contact_and_an_empty_pad_are_not_dead_cells():
    cells = DeadCells(SensorSpec().threshold_counts)
    for centre in np.linspace(2.0, 10.0, 30):
        values = _frame(float(centre))
        assert cells.repair(values) is values  # nothing to fill: the same frame back
    assert not any(cells.dead(i).any() for i in range(len(PADS)))


def test_the_gap_between_two_patches_of_a_concave_object_is_not_dead():
    """A bean's two lobes press two patches with a whole row at 0 between them: a gap, not a
    hole (a prism presses evenly across the pad, so a dead cell's row has others pressed)."""
    cells = DeadCells(SensorSpec().threshold_counts)
    for _ in range(3 * STRIKES):
        values = [a + b for a, b in zip(_frame(3.0), _frame(7.0))]
        values[DISTAL][5] = 0
        assert cells.repair(values) is values
    assert not cells.dead(DISTAL).any()


def test_a_dead_cell_at_the_pad_side_is_found_along_the_pad():
    """Column 0 has no neighbour across: only the cells before and after it along the pad, with
    the rest of its row pressed, show it."""
    cells = DeadCells(SensorSpec().threshold_counts)
    for _ in range(STRIKES):
        cells.repair(_frame(5.0, dead=(5, 0)))
    assert cells.dead(DISTAL)[5, 0] and cells.dead(DISTAL).sum() == 1


def test_a_cell_that_reads_again_is_not_dead_any_more():
    cells = DeadCells(SensorSpec().threshold_counts)
    for _ in range(STRIKES):
        cells.repair(_frame(5.0, dead=(5, 2)))
    cells.repair(_frame(5.0))
    assert not cells.dead(DISTAL).any()


@pytest.mark.parametrize("dead_row", [4, 6])
def test_a_hand_reports_the_contact_of_the_filled_frame_and_stores_the_raw_one(dead_row):
    from harness.hand import Hand

    class Replay(Hand):
        """A hand whose pads replay a list of frames."""
        backend = "replay"

        def __init__(self, frames):
            super().__init__()
            self.frames = iter(frames)

        def _read_angles(self):
            return np.zeros(7)

        def _move(self, targets_deg, velocity_deg_s):
            pass

        def _read_tactile_values(self):
            return next(self.frames), 0.0

        def _power(self, on):
            pass

    frames = [_frame(5.0, dead=(dead_row, 2))] * STRIKES + [_frame(5.0, dead=(dead_row, 2))]
    hand = Replay(frames)
    for _ in range(STRIKES):
        hand.read_tactile()
    frame = hand.read_tactile()
    healthy = summarise(_frame(5.0), hand.sensor, None, 0.0).pads[DISTAL]
    reading = frame.pads[DISTAL]
    assert reading.values[dead_row, 2] == 0
    assert reading.centroid_rc[0] == pytest.approx(healthy.centroid_rc[0], abs=0.05)


def test_the_cells_a_simulated_trial_reports_dead_are_the_seeded_dead_cells_under_its_contacts():
    """Judged against the simulator's own dead-cell draw (which the detector never reads): every
    cell reported is one the sim killed, and a trial over a pad with dead cells finds some."""
    from dataclasses import replace

    from harness.recognition.models import find_builtin
    from harness.sim.hand import SimHand
    from harness.spec import TrialSpec
    from harness.trial import run_trial

    base = TrialSpec()
    spec = replace(base, sensor=replace(base.sensor, dead_cell_fraction=0.05),
                   manipulation=replace(base.manipulation, cycles=1)).validate()
    with SimHand(spec, seed=3) as hand:
        record = run_trial(hand, find_builtin("cylinder"), spec, 3)
        rays = hand.tactile
        seeded = {(PADS[p].name, int(r), int(c)) for p, (r, c) in
                  zip(rays.pad_of_ray[rays.dead], np.concatenate([pad.cell_rc for pad in PADS])[rays.dead])}
    assert record.status == "ok"
    reported = {(pad, r, c) for pad, cells in record.dead_cells.items() for r, c in cells}
    assert reported and reported <= seeded
