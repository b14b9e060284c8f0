"""A trial's step table as CSV, one row a step, each header naming its unit (``alpha_rad``).

Vectors are spread over one column per component (``q_knuckle_deg`` .. ``q_finger2_distal_deg``,
``p1_x_m``, ``p1_z_m``); the tactile frames are left to npz and MCAP (486 columns a row would
bury the rest), and ``contact_cells`` says how many cells touched.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from harness.export.columns import COLUMNS, column_arrays
from harness.export.trial_data import TrialExport


def header() -> list[str]:
    return [key for column in COLUMNS for key in column.part_keys()] + ["contact_cells"]


def write_csv(data: TrialExport, path: Path) -> None:
    arrays = column_arrays(data.steps)
    cells = [int(np.count_nonzero(step["frame"])) for step in data.steps]
    with open(path, "w", newline="", encoding="utf-8") as out:
        writer = csv.writer(out)
        writer.writerow(header())
        for i in range(len(data.steps)):
            row: list = []
            for column in COLUMNS:
                value = arrays[column.key][i]
                row.extend(_cells(value))
            writer.writerow([*row, cells[i]])


def _cells(value) -> list:
    values = np.atleast_1d(value)
    return ["" if isinstance(v, float | np.floating) and np.isnan(v) else _text(v) for v in values]


def _text(value) -> str:
    if isinstance(value, np.floating | float):
        return repr(float(value))
    return str(value)
