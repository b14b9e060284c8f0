"""The nightly: jobs run in worker processes and stored by the parent, the report agrees with the
stored trials, the verdict against a baseline, a crashing worker, and the Ray executor."""

import json
import os
from pathlib import Path

import pytest
from conftest import run_cli, run_cli_captured

from harness.nightly.jobs import plan, run_job
from harness.nightly.run import previous_summary, run_nightly
from harness.recognition.models import find_builtin
from harness.spec import TrialSpec, build
from harness.storage.db import open_db

SHORT = build(TrialSpec, {"manipulation": {"cycles": 1}})


def crashing_work(job):
    """Seed 2's worker dies as a segfault would (no exception, no cleanup); seed 3's raises."""
    if job.seed == 2:
        os._exit(11)
    if job.seed == 3:
        raise RuntimeError("no hand for seed 3")
    return run_job(job)


def trial_figures(db, ids):
    """What two runs of the same jobs must agree on, by (object, seed, noise)."""
    rows = db.query(f"select t.*, r.recognized, r.reconstruction_rms_mm as recon from trials t left join results r "
                    f"on r.trial_id = t.id where t.id in ({', '.join('?' * len(ids))})", list(ids))
    keys = ("status", "steps", "reversals", "alpha_min_deg", "alpha_max_deg", "alpha_error_rms_deg",
            "true_alpha_min_deg", "grasp_force_n", "hand_s", "recognized", "recon")
    return {(r["object"], r["seed"], r["noise"]): tuple(r[k] for k in keys) for r in rows}


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """One nightly of the Table II objects with 2 seeds on 2 workers, through the CLI."""
    root = tmp_path_factory.mktemp("nightly")
    db = root / "harness.sqlite"
    status, out, err = _cli("nightly", "--seeds", "2", "--workers", "2", "--db", str(db), "--out", str(root / "runs"),
                            "--json")
    assert status == 0, err
    return root, db, json.loads(out)


_cli = run_cli_captured


def test_the_nightly_report_agrees_with_harness_trials(first_run, capsys):
    root, db, result = first_run
    assert result["trials"] == 6 and result["baseline"] is None and result["regressions"] == []
    folder = Path(result["folder"])
    for name in ("index.html", "report.md", "summary.json", "nightly.json", "figures/confusion.png"):
        assert (folder / name).is_file(), name
    summary = json.loads((folder / "summary.json").read_text())
    status, out, _ = run_cli(capsys, "trials", "--db", str(db), "--json")
    listed = json.loads(out)
    assert sorted(t["id"] for t in listed) == sorted(json.loads((folder / "nightly.json").read_text())["trial_ids"])
    for name in ("cylinder", "ellipse", "object-1"):
        mine = [t for t in listed if t["object"] == name]
        block = summary["objects"][name]
        assert block["n"] == len(mine) == 2
        assert block["ok"] == sum(t["status"] == "ok" for t in mine)
        alpha = sorted(t["alpha_error_rms_deg"] for t in mine if t["status"] == "ok")
        assert block["alpha_error_rms_deg_median"] == pytest.approx(sum(alpha) / len(alpha), abs=1e-6)
        assert block["accuracy"] == 1.0
    assert summary["totals"]["wall_s"] == pytest.approx(sum(t["wall_s"] for t in listed), abs=1e-3)


def test_a_trial_in_a_worker_is_the_trial_harness_trial_runs(first_run, capsys):
    root, db, _ = first_run
    status, out, _ = run_cli(capsys, "trial", "--object", "ellipse", "--seed", "2", "--json")
    alone = json.loads(out)
    stored = next(open_db(db)["trials"].rows_where("object = 'ellipse' and seed = 2"))
    for key in ("steps", "alpha_min_deg", "alpha_max_deg", "alpha_error_rms_deg", "hand_s", "grasp_force_n"):
        assert stored[key] == alone[key], key


def test_a_better_baseline_fails_the_run_naming_the_regression_and_an_equal_one_passes(tmp_path):
    """Short trials of one object: a first run (no baseline), a doctored better baseline (exit 1
    naming the object), then the default baseline, the previous run, equal to this one (exit 0)."""
    config = tmp_path / "short.toml"
    config.write_text("[manipulation]\ncycles = 1\n")
    runs = tmp_path / "runs"
    args = ("nightly", "--objects", "cylinder", "--seeds", "2", "--workers", "2", "--config", str(config),
            "--db", str(tmp_path / "h.sqlite"), "--out", str(runs), "--json")
    status, out, err = _cli(*args)
    assert status == 0, err
    own = Path(json.loads(out)["folder"]) / "summary.json"
    better = json.loads(own.read_text())
    for outcome in better["cells"]["cylinder"]["default"].values():
        outcome["reconstruction_rms_mm"] = round(outcome["reconstruction_rms_mm"] / 4, 6)
    doctored = tmp_path / "better.json"
    doctored.write_text(json.dumps(better))
    status, out, err = _cli(*args, "--baseline", str(doctored))
    assert status == 1
    named = [line for line in err.splitlines() if line.startswith("harness: regression:")]
    assert len(named) == 1 and "cylinder at noise 'default': reconstruction error" in named[0], err
    assert json.loads(out)["regressions"] == [named[0].removeprefix("harness: regression: ")]
    status, out, err = _cli(*args)
    assert status == 0, err
    result = json.loads(out)
    assert result["baseline"] == str(previous_summary(Path(result["folder"]))) and result["regressions"] == []


def test_the_default_baseline_is_the_previous_run_in_the_folder(tmp_path):
    runs = tmp_path / "runs"
    for name in ("20261201T010000Z", "20261202T010000Z", "20261202T010000Z-2", "20261203T010000Z", "notes"):
        (runs / name).mkdir(parents=True)
    for name in ("20261201T010000Z", "20261202T010000Z-2", "notes"):
        (runs / name / "summary.json").write_text("{}")
    assert previous_summary(runs / "20261203T010000Z") == runs / "20261202T010000Z-2" / "summary.json"
    assert previous_summary(runs / "20261202T010000Z-2") == runs / "20261201T010000Z" / "summary.json"
    assert previous_summary(runs / "20261201T010000Z") is None


def test_a_worker_that_dies_marks_its_trial_error_and_the_run_goes_on(tmp_path):
    db = open_db(tmp_path / "crash.sqlite")
    jobs = plan([find_builtin("cylinder")], 4, ["default"], SHORT)
    result = run_nightly(db, jobs, tmp_path / "runs", workers=2, work=crashing_work)
    rows = {r["seed"]: r for r in db["trials"].rows_where("run = ?", [result.run_id])}
    assert sorted(rows) == [1, 2, 3, 4]
    assert rows[2]["status"] == "error" and "died" in rows[2]["message"]
    assert rows[3]["status"] == "error" and "no hand for seed 3" in rows[3]["message"]
    assert rows[1]["status"] == rows[4]["status"] == "ok"
    assert result.summary["objects"]["cylinder"]["status_counts"]["error"] == 2


def test_the_ray_executor_gives_the_local_results(tmp_path):
    try:
        import ray  # noqa: F401
    except ImportError:
        if os.environ.get("HARNESS_REQUIRE_RAY"):
            pytest.fail("ray is not installed but HARNESS_REQUIRE_RAY is set; the test extra includes it")
        pytest.skip('ray is not installed (pip install -e ".[ray]")')
    jobs = plan([find_builtin("cylinder"), find_builtin("ellipse")], 1, ["default"], SHORT)
    db = open_db(tmp_path / "both.sqlite")
    local = run_nightly(db, jobs, tmp_path / "local", executor="local", workers=2)
    remote = run_nightly(db, jobs, tmp_path / "ray", executor="ray", workers=2)
    assert trial_figures(db, remote.trial_ids) == trial_figures(db, local.trial_ids)
    assert len(trial_figures(db, local.trial_ids)) == 2


@pytest.mark.parametrize("argv, says", [
    (("--noise", "loud"), "unknown level 'loud'"),
    (("--objects", "all,cylinder"), "'all' cannot be mixed"),
    (("--objects", "teapot"), "teapot"),
    (("--baseline", "missing.json"), "baseline not found"),
    (("--executor", "local", "--address", "auto"), "--address is for --executor ray"),
])
def test_bad_nightly_input_is_one_line_and_leaves_no_run_folder(argv, says, tmp_path, capsys):
    runs = tmp_path / "runs"
    status, out, err = run_cli(capsys, "nightly", "--seeds", "1", "--out", str(runs), *argv)
    assert status in (1, 2) and says in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not runs.exists() or not any(runs.iterdir())


def test_an_unwritable_out_folder_is_a_clear_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    status, _, err = run_cli(capsys, "nightly", "--seeds", "1", "--objects", "cylinder", "--out", str(blocker / "x"))
    assert status == 1 and "cannot create the report folder" in err
