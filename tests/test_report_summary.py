"""summary.json's numbers on hand-made trials, and the nightly's verdict (compare) on doctored baselines."""

import copy
import json

import pytest

from harness.errors import ConfigError
from harness.report import RegressionThresholds, ReportData, TrialRow, compare, summarise


def row(id, obj, recognized, err, status="ok", method="paper", wall=1.0, seed=0):
    return TrialRow(id=id, object=obj, seed=seed, status=status, recognized=recognized, score=0.8, r2=0.7,
                    reconstruction_rms_mm=err, method=method, noise="default", wall_s=wall, hand_s=10.0,
                    started="2026-11-01T00:00:00", alpha_error_rms_deg=0.3)


def hand_made() -> ReportData:
    """cylinder: right, unknown, dropped (recognised as itself, yet not ok), confused with ellipse;
    ellipse: right, error. Trials 1 and 5 were also reconstructed by the paper's method."""
    return ReportData("t", "2026-11-01", [
        row(1, "cylinder", "cylinder", 0.5), row(2, "cylinder", "unknown", 0.7),
        row(3, "cylinder", "cylinder", 9.9, status="dropped"), row(4, "cylinder", "ellipse", 0.9),
        row(5, "ellipse", "ellipse", 0.2), row(6, "ellipse", None, None, status="error", wall=0.5),
        row(1, "cylinder", "cylinder", 1.5, method="pose"), row(5, "ellipse", None, 1.0, method="pose"),
    ])


def test_per_object_numbers_count_ok_trials_only_and_unknown_as_wrong():
    s = summarise(hand_made())
    cyl = s["objects"]["cylinder"]
    assert (cyl["n"], cyl["ok"], cyl["not_ok"], cyl["correct"], cyl["unknown"]) == (4, 3, 1, 1, 1)
    assert cyl["status_counts"] == {"ok": 3, "dropped": 1, "aborted": 0, "error": 0}
    assert cyl["accuracy"] == pytest.approx(1 / 3, abs=1e-6)
    assert cyl["reconstruction_rms_mm"] == pytest.approx(0.7)  # median of 0.5, 0.7, 0.9; the dropped 9.9 is out
    assert cyl["reconstruction_rms_max_mm"] == pytest.approx(0.9)
    ell = s["objects"]["ellipse"]
    assert (ell["n"], ell["ok"], ell["not_ok"], ell["accuracy"]) == (2, 1, 1, 1.0)
    assert ell["status_counts"]["error"] == 1


def test_methods_are_kept_apart_and_the_default_is_the_headline():
    s = summarise(hand_made())
    assert s["method"] == "paper"
    cyl = s["objects"]["cylinder"]
    assert cyl["methods"]["paper"]["reconstruction_rms_mm"] == cyl["reconstruction_rms_mm"]
    assert cyl["methods"]["pose"]["n"] == 1 and cyl["methods"]["pose"]["reconstruction_rms_mm"] == 1.5
    assert s["objects"]["ellipse"]["methods"]["pose"]["accuracy"] == 0.0
    paper_only = ReportData("t", "c", [r for r in hand_made().trials if r.method == "pose"])
    assert summarise(paper_only)["method"] == "pose"
    assert summarise(hand_made(), method="pose")["totals"]["n"] == 2


def test_totals_pool_objects_and_count_each_trials_time_once():
    t = summarise(hand_made())["totals"]
    assert (t["objects"], t["n"], t["ok"], t["correct"]) == (2, 6, 4, 2)
    assert t["ok_fraction"] == pytest.approx(4 / 6, abs=1e-6)
    assert t["accuracy"] == 0.5
    assert t["reconstruction_rms_mm"] == pytest.approx(0.6)  # median of 0.5, 0.7, 0.9, 0.2
    assert t["wall_s"] == pytest.approx(5.5)  # six trials; the paper rows of 1 and 5 add no time
    assert t["noise_levels"] == ["default"]


def test_confusion_has_unknown_as_last_column():
    c = summarise(hand_made())["confusion"]
    assert c["true"] == ["cylinder", "ellipse"]
    assert c["recognised"] == ["cylinder", "ellipse", "unknown"]
    assert c["counts"] == [[1, 1, 1], [0, 1, 0]]


def test_a_model_that_is_never_the_true_object_gets_its_own_column():
    data = ReportData("t", "c", [row(1, "cylinder", "square", 0.4), row(2, "cylinder", "cylinder", 0.4)])
    c = summarise(data)["confusion"]
    assert c["recognised"] == ["cylinder", "square", "unknown"] and c["counts"] == [[1, 1, 0]]


def test_summary_is_json_ready_and_survives_a_round_trip():
    s = summarise(hand_made())
    assert json.loads(json.dumps(s, allow_nan=False)) == s


def test_no_ok_trial_gives_no_accuracy_rather_than_zero():
    s = summarise(ReportData("t", "c", [row(1, "cylinder", None, None, status="aborted")]))
    block = s["objects"]["cylinder"]
    assert block["accuracy"] is None and block["reconstruction_rms_mm"] is None and block["not_ok"] == 1


def baseline_of(data=None) -> dict:
    return json.loads(json.dumps(summarise(data or hand_made())))


def test_compare_passes_an_equal_baseline_and_an_improvement():
    current = summarise(hand_made())
    assert compare(current, baseline_of()) == []
    worse = baseline_of()
    worse["objects"]["cylinder"]["accuracy"] = 0.1
    worse["objects"]["cylinder"]["reconstruction_rms_mm"] = 5.0
    assert compare(current, worse) == []


def test_compare_names_a_doctored_better_baseline():
    better = baseline_of()
    better["objects"]["cylinder"]["accuracy"] = 1.0
    better["objects"]["ellipse"]["reconstruction_rms_mm"] = 0.1
    found = compare(summarise(hand_made()), better)
    assert len(found) == 2
    assert found[0].startswith("cylinder: accuracy fell from 100.0% to 33.3%")
    assert found[1].startswith("ellipse: reconstruction error")  # 0.2 mm is twice 0.1 mm: past the ratio


@pytest.mark.parametrize("base_mm, current_mm, flagged", [
    (0.50, 0.76, True),   # +0.26 mm: past 0.25 mm
    (2.00, 2.24, False),  # +0.24 mm, x1.12: within both
    (0.40, 0.50, True),   # +0.10 mm but x1.25: past the ratio
    (0.00, 0.20, False),  # no ratio from zero; +0.20 mm is within 0.25 mm
])
def test_error_growth_past_either_limit_is_a_regression(base_mm, current_mm, flagged):
    current = summarise(ReportData("t", "c", [row(1, "cylinder", "cylinder", current_mm)]))
    base = summarise(ReportData("t", "c", [row(1, "cylinder", "cylinder", base_mm)]))
    assert bool(compare(current, base)) is flagged


def test_thresholds_are_honoured_and_frozen():
    current = summarise(ReportData("t", "c", [row(1, "cylinder", "cylinder", 0.5)]))
    base = summarise(ReportData("t", "c", [row(1, "cylinder", "cylinder", 0.4)]))
    assert compare(current, base)
    assert compare(current, base, RegressionThresholds(error_growth_ratio=float("inf"))) == []
    better = copy.deepcopy(base)
    better["objects"]["cylinder"]["accuracy"] = 1.0
    current["objects"]["cylinder"]["accuracy"] = 0.9
    loose = RegressionThresholds(accuracy_drop=0.15, error_growth_ratio=float("inf"))
    assert compare(current, better, loose) == []
    with pytest.raises(AttributeError):
        loose.accuracy_drop = 0.5
    assert RegressionThresholds().to_dict() == {"accuracy_drop": 0.0, "error_growth_mm": 0.25,
                                                "error_growth_ratio": 1.2, "ok_fraction_drop": 0.0}


def test_missing_objects_and_failing_trials_are_regressions():
    base = baseline_of()
    only_cylinder = ReportData("t", "c", [r for r in hand_made().trials if r.object == "cylinder"])
    found = compare(summarise(only_cylinder), base)
    assert found == ["ellipse: missing from this run (the baseline had 2 trials)"]
    crashed = ReportData("t", "c", [r if r.object != "ellipse" else row(r.id, "ellipse", None, None, status="error")
                                    for r in hand_made().trials if r.method == "paper"])
    found = compare(summarise(crashed), base)
    assert any(f.startswith("ellipse: ok trials fell") for f in found)
    assert any(f.startswith("ellipse: no ok trial") for f in found)


def test_compare_refuses_what_is_not_a_summary_and_flags_a_change_of_method():
    with pytest.raises(ConfigError, match="summary.json"):
        compare(summarise(hand_made()), {"accuracy": 1.0})
    with pytest.raises(ConfigError, match="schema 99"):
        compare(summarise(hand_made()), {**baseline_of(), "schema": 99})
    base = baseline_of()
    base["method"] = "pose"
    assert "not comparable" in compare(summarise(hand_made()), base)[0]


def test_an_object_that_is_not_enrolled_is_right_only_as_unknown():
    from harness.report.data import ReportData, TrialRow

    def row(i, recognized):
        return TrialRow(id=i, object="circle50", seed=i, status="ok", recognized=recognized, score=None, r2=None,
                        reconstruction_rms_mm=0.4, method="paper", noise="default", wall_s=1.0, hand_s=2.0,
                        started="2026-12-14", enrolled=False)

    data = ReportData(title="t", created="now", trials=[row(1, None), row(2, None), row(3, "cylinder")])
    block = summarise(data)["objects"]["circle50"]
    assert block["correct"] == 2 and block["accuracy"] == pytest.approx(2 / 3)


def test_the_open_set_figures_and_the_calibration_of_the_confidence():
    import dataclasses

    def rated(id, obj, recognized, confidence, enrolled=True, grasps=1, status="ok"):
        return dataclasses.replace(row(id, obj, recognized, 0.3, status=status), confidence=confidence,
                                   enrolled=enrolled, grasps=grasps)

    rows = [rated(1, "cylinder", "cylinder", 0.95), rated(2, "cylinder", None, 0.15),
            rated(3, "ellipse", "ellipse", 0.95, grasps=3), rated(4, "blob", None, 0.95, enrolled=False),
            rated(5, "blob", "ellipse", 0.15, enrolled=False), rated(6, "blob", None, None, enrolled=False, status="dropped")]
    rec = summarise(ReportData("t", "now", rows))["recognition"]
    assert rec["known_ok"] == 3 and rec["known_accuracy"] == pytest.approx(2 / 3)
    assert rec["unknown_ok"] == 2 and rec["unknown_recall"] == 0.5
    assert rec["unknown_precision"] == 0.5  # of two 'unknown' answers, one was a known cylinder
    assert rec["by_grasps"] == {"1": {"ok": 4, "correct": 2, "accuracy": 0.5}, "3": {"ok": 1, "correct": 1, "accuracy": 1.0}}
    cal = rec["calibration"]
    assert cal["rated"] == 5 and [b["count"] for b in cal["bins"]] == [2, 3]
    # bins: 0.15 x2 both wrong (|0.15 - 0| each), 0.95 x3 all right (|0.95 - 1|)
    assert cal["ece"] == pytest.approx((2 * 0.15 + 3 * 0.05) / 5)
    assert cal["gap"] == pytest.approx(abs((2 * 0.15 + 3 * 0.95) / 5 - 3 / 5))
