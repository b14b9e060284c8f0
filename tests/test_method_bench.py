"""The four-method comparison's arithmetic (the trials themselves are the bench's, not a test's)."""

from harness.method_bench import summarise_rows


def test_the_summary_takes_medians_per_object_and_counts_right_per_part():
    rows = [{"trial_id": 1, "object": "cylinder", "method": "paper", "rms_mm": 0.3, "right": True, "fallback": 0.5},
            {"trial_id": 2, "object": "cylinder", "seed": 4, "method": "paper", "rms_mm": 0.5, "right": False,
             "recognized": None, "fallback": 0.1},
            {"trial_id": 3, "object": "bean", "method": "paper", "rms_mm": 0.9, "right": True, "fallback": 0.2},
            {"trial_id": 1, "object": "cylinder", "method": "smooth", "rms_mm": 0.2, "right": True, "fallback": None},
            {"trial_id": 1, "object": "cylinder", "method": "smooth-time", "ms": 120.0},
            {"trial_id": 2, "object": "cylinder", "method": "smooth-time", "ms": 80.0}]
    out = summarise_rows(rows)
    assert out["methods_trials"] == 3
    assert out["methods_rms_mm_by_object"]["cylinder"] == {"paper": 0.4, "smooth": 0.2}
    assert out["paper_rms_mm_table_ii"] == 0.4 and out["paper_rms_mm_others"] == 0.9
    assert out["paper_right_table_ii"] == "1/2" and out["paper_right_others"] == "1/1"
    assert out["paper_misses"] == ["cylinder seed 4 -> unknown"] and out["smooth_misses"] == []
    assert out["paper_fallback_median"] == 0.2 and out["paper_fallback_range"] == "0.10-0.50"
    assert "smooth_fallback_median" not in out and out["smooth_ms_median"] == 100.0
    assert "pose_rms_mm_table_ii" not in out and "paper-strict_right_table_ii" not in out
