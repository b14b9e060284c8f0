"""The report's data contract: what it refuses, what it normalises, and what importing it costs."""

import subprocess
import sys

import numpy as np
import pytest

from harness.report import AlphaTrack, ReportData, ShapeFigure, TrialRow

ROW = {"id": 1, "object": "cylinder", "seed": 0, "status": "ok", "recognized": "cylinder", "score": 0.9, "r2": 0.8,
       "reconstruction_rms_mm": 0.4, "method": "pose", "noise": "default", "wall_s": 1.0, "hand_s": 2.0,
       "started": "2026-11-01"}


def test_trial_rows_refuse_unknown_status_and_method_naming_the_allowed_ones():
    with pytest.raises(ValueError, match="ok, dropped, aborted, error"):
        TrialRow(**{**ROW, "status": "crashed"})
    with pytest.raises(ValueError, match="paper, paper-eq8, pose, smooth"):
        TrialRow(**{**ROW, "method": "icp"})
    with pytest.raises(ValueError, match="reserved"):
        TrialRow(**{**ROW, "object": "unknown"})


def test_trial_rows_normalise_unknown_and_missing_numbers():
    r = TrialRow(**{**ROW, "recognized": "unknown", "score": float("nan"), "r2": None})
    assert r.recognized is None and r.recognized_label == "unknown" and not r.correct
    assert r.score is None and r.r2 is None
    assert TrialRow(**ROW).correct


def test_shapes_check_their_arrays_and_keep_them_read_only():
    f1 = np.zeros((5, 2))
    shape = ShapeFigure(1, "cylinder", None, None, f1, np.ones((3, 2)), np.zeros((4, 2)))
    f1[0] = 7.0
    assert shape.f1_mm[0, 0] == 0.0  # a copy, not a view of the caller's array
    with pytest.raises(ValueError):
        shape.f1_mm[0, 0] = 1.0
    with pytest.raises(ValueError, match=r"extremes_mm must have shape \(4, 2\)"):
        ShapeFigure(1, "cylinder", None, None, f1, f1, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="f2_mm"):
        ShapeFigure(1, "cylinder", None, None, f1, np.zeros(6), np.zeros((4, 2)))
    assert ShapeFigure(1, "c", None, None, [], [], np.zeros((4, 2))).f1_mm.shape == (0, 2)


def test_tracks_need_one_value_per_step():
    AlphaTrack(1, "cylinder", np.arange(3), np.zeros(3), None, np.zeros(3))
    with pytest.raises(ValueError, match="true_alpha_deg has 2 values for 3 steps"):
        AlphaTrack(1, "cylinder", np.arange(3), np.zeros(3), np.zeros(2), np.zeros(3))


def test_report_data_refuses_a_trial_twice_for_one_method():
    rows = [TrialRow(**ROW), TrialRow(**{**ROW, "method": "paper"})]
    assert ReportData("t", "c", rows).objects == ["cylinder"]
    with pytest.raises(ValueError, match="trial 1 appears twice"):
        ReportData("t", "c", rows + [TrialRow(**ROW)])


def test_data_and_summary_do_not_import_matplotlib():
    code = ("import sys, harness.report, harness.report.data, harness.report.summary, harness.report.sample; "
            "print('matplotlib' in sys.modules); harness.report.write_report; print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.split() == ["False", "True"]
