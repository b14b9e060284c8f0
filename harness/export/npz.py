"""A trial as a NumPy ``.npz``: one array per step quantity, for analysis without SQL.

Keys carry their unit (``q_deg``, ``alpha_rad``, ``force_n``; ``harness.export.columns``), the
frames come twice (``frames_counts``, N x 486, and ``frame_<pad>_counts``, N x rows x cols) and
``metadata`` is a JSON string: the trial's row, every key's unit and meaning, the joint and pad
names. Everything loads with ``numpy.load(path)`` alone (no pickles).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from harness.export.columns import column_arrays, frame_arrays, units
from harness.export.trial_data import TrialExport


def write_npz(data: TrialExport, path: Path) -> None:
    arrays: dict[str, Any] = {**column_arrays(data.steps), **frame_arrays(data.steps)}
    arrays["object_contour_mm"] = np.asarray(data.contour_mm, dtype=float)
    if data.reconstruction is not None:
        arrays["reconstruction_f1_m"] = data.reconstruction.f1
        arrays["reconstruction_f2_m"] = data.reconstruction.f2
    arrays["metadata"] = np.array(json.dumps(_metadata(data, arrays)))
    with open(path, "wb") as out:
        np.savez_compressed(out, **arrays)


def _metadata(data: TrialExport, arrays: dict[str, Any]) -> dict[str, Any]:
    described = units()
    described["object_contour_mm"] = {"unit": "mm", "meaning": "the contour the trial used, model frame"}
    for finger in ("f1", "f2"):
        described[f"reconstruction_{finger}_m"] = {
            "unit": "m", "meaning": f"{finger}'s reconstructed boundary points, object frame of the first step "
                                    "(origin at f1's first contact, the grasp frame's axes)"}
    return {"format": "harness trial export 1", "trial": data.trial_row,
            "units": {key: described[key] for key in arrays if key in described},
            "reconstruction_method": None if data.reconstruction is None else data.reconstruction.method,
            **data.names()}
