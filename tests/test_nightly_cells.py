"""The nightly compares like with like: per (object, noise level), over the seeds both runs share.
A different noise plan from the baseline's is named and passes; a baseline better at one noise
level only fails naming that object and level; nightly.json records the cells compared."""

import json
from pathlib import Path

import pytest

from conftest import run_cli_captured as _cli


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A baseline with --noise none, then a run with --noise none,high against it."""
    root = tmp_path_factory.mktemp("cells")
    config = root / "short.toml"
    config.write_text("[manipulation]\ncycles = 1\n")
    common = ("nightly", "--objects", "cylinder", "--seeds", "1", "--workers", "1", "--config", str(config),
              "--db", str(root / "h.sqlite"), "--out", str(root / "runs"), "--json")
    status, out, err = _cli(*common, "--noise", "none")
    assert status == 0, err
    status, out, err = _cli(*common, "--noise", "none,high")
    return common, status, json.loads(out), err


def test_a_different_noise_plan_is_named_not_called_a_regression(runs):
    _, status, result, err = runs
    assert status == 0, err
    assert result["regressions"] == []
    assert "harness: not compared: cylinder: the baseline has no 'high' noise level; not compared" in err
    assert result["compared"] == ["cylinder/none"]
    recorded = json.loads((Path(result["folder"]) / "nightly.json").read_text())
    assert recorded["compared"] == [{"object": "cylinder", "noise": "none", "seeds": [1]}]
    assert recorded["not_compared"] == ["cylinder: the baseline has no 'high' noise level; not compared"]


def test_a_baseline_better_at_one_noise_level_only_fails_naming_it(runs, tmp_path):
    common, _, result, _ = runs
    better = json.loads((Path(result["folder"]) / "summary.json").read_text())
    for outcome in better["cells"]["cylinder"]["high"].values():
        outcome["reconstruction_rms_mm"] = round(outcome["reconstruction_rms_mm"] / 4, 6)
    doctored = tmp_path / "better-at-high.json"
    doctored.write_text(json.dumps(better))
    status, out, err = _cli(*common, "--noise", "none,high", "--baseline", str(doctored))
    assert status == 1, err
    regressions = json.loads(out)["regressions"]
    assert len(regressions) == 1 and regressions[0].startswith("cylinder at noise 'high': reconstruction error")
    assert sorted(json.loads(out)["compared"]) == ["cylinder/high", "cylinder/none"]
