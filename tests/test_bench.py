"""``harness bench``'s figures: the split of a trial's time adds up, and every run carries the
machine's reference (no timing is judged)."""

from __future__ import annotations

import pytest

from harness.bench import bench_trial, run
from harness.spec import SimSpec


def test_the_trial_bench_splits_its_fastest_run_into_physics_and_the_rest():
    figures = bench_trial(runs=1)
    assert figures["trial_status"] == "ok"
    # the simulated hand time is the substeps the world ran, so the substeps counted are all of them
    assert figures["trial_substeps"] * SimSpec().timestep_s == pytest.approx(figures["trial_hand_s"], abs=1e-3)
    assert figures["trial_physics_s"] + figures["trial_other_s"] == pytest.approx(figures["trial_wall_s"], abs=2e-3)
    assert figures["trial_physics_step_us"] == pytest.approx(
        1e6 * figures["trial_physics_s"] / figures["trial_substeps"], rel=1e-2)


def test_every_bench_run_is_framed_by_the_machines_reference_before_and_after():
    figures = run(("fake",), benches={"fake": lambda: {"fake_ms": 1.0}, "other": lambda: {"other_ms": 2.0}})
    assert list(figures) == ["machine_reference_ms", "fake_ms", "machine_reference_end_ms"]
    assert figures["machine_reference_ms"] > 0 and figures["machine_reference_end_ms"] > 0
