"""Algorithm 1's loop: force regulation, reversals, drops, determinism, records, interruption."""

import json
from dataclasses import replace

import numpy as np
import pytest
from conftest import run_cli

from harness import equations as eq
from harness import kinematics, sdh2
from harness.hand import ContactPair, _finger_contact
from harness.pads import PADS
from harness.spec import SensorSpec, SimSpec, TrialSpec
from harness.tactile import summarise
from harness.trial import Controller, TrialRecord, run_trial, summary

PRESHAPE = np.array([90.0, -27.0, 50.0, -90.0, 0.0, -27.0, 50.0])


def _contacts(q_deg, force_n, row=10):
    """A ContactPair as the pads would give it: one lit cell on each distal pad, at ``row``."""
    values = [np.zeros((p.rows, p.cols), np.uint16) for p in PADS]
    counts = int(round(force_n * SensorSpec().counts_per_newton))
    for index in (1, 5):
        values[index][row, 2] = values[index][row, 3] = counts // 2
    frame = summarise(values, SensorSpec(), kinematics.pad_link_poses(q_deg), 0.0)
    return ContactPair(_finger_contact(frame, 0), _finger_contact(frame, 2))


def _commanded_distance(q_deg, contacts):
    points = []
    for finger, contact in ((sdh2.FINGER0, contacts.p1), (sdh2.FINGER2, contacts.p2)):
        local, _ = (a.ravel() for a in contact.pad.layout.surface(contact.u))
        _, distal = kinematics.finger_links_deg(finger, q_deg)
        points.append(distal.to_grasp(local))
    return eq.distance(*points)


@pytest.mark.parametrize("force, change_mm", [(1.2, -1.0), (3.0, 0.0), (6.0, +1.0)])
def test_a_weak_grasp_closes_and_a_strong_one_opens_by_rho(force, change_mm):
    # weightless: 1.2 N of squeeze cannot carry a 2 N object, and the friction check would say so
    spec = _short(TrialSpec(), weight_n=0.0)
    controller = Controller(hand=None, spec=spec, record=TrialRecord("x", "test", 0, spec, ""))
    contacts = _contacts(PRESHAPE, force)
    target, reason = controller.plan(contacts, PRESHAPE)
    assert reason == "" and target is not None
    before = _commanded_distance(PRESHAPE, contacts)
    after = _commanded_distance(target, contacts)
    assert (after - before) * 1000 == pytest.approx(change_mm, abs=1e-6)


def _short(spec=None, **manipulation):
    spec = spec or TrialSpec()
    return replace(spec, manipulation=replace(spec.manipulation, cycles=1, **manipulation))


def _trial(models, name, spec, seed=1):
    from harness.sim.hand import SimHand

    with SimHand(spec, seed=seed) as hand:
        return run_trial(hand, models[name], spec, seed)


def test_the_direction_reverses_on_the_friction_limit(models):
    record = _trial(models, "cylinder", _short(mu=0.05))  # atan(0.05) = 2.9 deg: no cone fits
    assert record.reversals[:2] == [(0, "friction"), (1, "friction")]
    assert record.status == "aborted" and "neither direction" in record.message


def test_the_direction_reverses_on_the_workspace_limit(models):
    record = _trial(models, "ellipse", _short(joint_margin_deg=40.0))  # 40 deg from every limit
    assert record.reversals and all(reason == "workspace" for _, reason in record.reversals)


def test_a_slippery_object_is_dropped(models):
    slippery = TrialSpec(sim=SimSpec(friction=0.15))
    record = _trial(models, "cylinder", _short(slippery))
    assert record.status == "dropped"


@pytest.mark.parametrize("name", ["cylinder", "ellipse", "object-1"])
def test_a_default_trial_turns_each_table_ii_object_both_ways(models, name):
    record = _trial(models, name, TrialSpec(), seed=2)
    figures = summary(record)
    assert figures["status"] == "ok" and figures["cycles_completed"] == 3
    assert figures["true_alpha_min_deg"] <= -15 and figures["true_alpha_max_deg"] >= 15
    assert figures["alpha_error_rms_deg"] < 2.0
    assert figures["alpha_paper_error_rms_deg"] > figures["alpha_error_rms_deg"]
    assert figures["hand_s"] > figures["wall_s"]


def test_the_same_seed_gives_the_same_trial_bit_for_bit(models):
    spec = _short()
    a, b = _trial(models, "ellipse", spec, 5), _trial(models, "ellipse", spec, 5)
    c = _trial(models, "ellipse", spec, 6)
    assert len(a.steps) == len(b.steps)
    for sa, sb in zip(a.steps, b.steps):
        assert np.array_equal(sa.frame, sb.frame) and np.array_equal(sa.q, sb.q)
        assert sa.alpha == sb.alpha and sa.true_pose == sb.true_pose
    assert [s.alpha for s in a.steps] != [s.alpha for s in c.steps]


def test_an_interrupted_trial_is_stored_as_aborted(models, tmp_path):
    from harness.runner import TrialInterrupted, run_and_store
    from harness.storage.db import open_db
    from harness.storage.store import load_trial

    def interrupt(step):
        if step.index == 10:
            raise KeyboardInterrupt

    db = open_db(tmp_path / "h.sqlite")
    with pytest.raises(TrialInterrupted) as stop:
        run_and_store(db, "sim", models["cylinder"], TrialSpec(), 1, on_step=interrupt)
    stored = load_trial(db, stop.value.outcome.trial_id)
    assert stored["status"] == "aborted" and stored["message"] == "interrupted"
    assert [s["i"] for s in stored["steps"]] == list(range(11))


def test_the_stored_record_reads_back(models, tmp_path):
    from harness.runner import run_and_store
    from harness.storage.db import open_db
    from harness.storage.store import list_trials, load_trial

    db = open_db(tmp_path / "h.sqlite")
    outcome = run_and_store(db, "sim", models["object-1"], _short(), 3)
    stored = load_trial(db, outcome.trial_id)
    record = outcome.record
    assert stored["status"] == record.status and len(stored["steps"]) == len(record.steps)
    first, again = record.steps[5], stored["steps"][5]
    assert np.array_equal(again["frame"], first.frame)
    assert again["alpha"] == pytest.approx(first.alpha) and again["p1"] == pytest.approx(first.p1)
    assert again["true_theta"] == pytest.approx(first.true_pose[2])
    assert stored["spec"]["manipulation"]["cycles"] == 1 and stored["code_version"]
    assert list_trials(db)[0]["id"] == outcome.trial_id


def test_trial_json_has_the_documented_keys(capsys, tmp_path):
    status, out, err = run_cli(capsys, "trial", "--object", "ellipse", "--cycles", "1", "--seed", "2",
                               "--db", str(tmp_path / "h.sqlite"), "--json")
    assert status == 0, err
    report = json.loads(out)
    for key in ("trial_id", "object", "backend", "seed", "status", "steps", "cycles_completed", "reversals",
                "alpha_min_deg", "alpha_max_deg", "alpha_error_rms_deg", "wall_s", "hand_s"):
        assert key in report
    assert report["status"] == "ok" and report["cycles_completed"] == 1
    status, out, _ = run_cli(capsys, "trials", "--db", str(tmp_path / "h.sqlite"), "--json")
    assert json.loads(out)[0]["id"] == report["trial_id"]


def test_a_config_file_and_flags_set_the_trial_spec(capsys, tmp_path):
    config = tmp_path / "t.toml"
    config.write_text("[manipulation]\ndelta_alpha_deg = 2.0\n")
    status, out, err = run_cli(capsys, "trial", "--object", "cylinder", "--config", str(config), "--cycles", "1",
                               "--set", "manipulation.mu=0.8", "--db", str(tmp_path / "h.sqlite"), "--json")
    assert status == 0, err
    status, out, _ = run_cli(capsys, "show", str(json.loads(out)["trial_id"]), "--db", str(tmp_path / "h.sqlite"),
                             "--json")
    spec = json.loads(out)["spec"]["manipulation"]
    assert spec["delta_alpha_deg"] == 2.0 and spec["mu"] == 0.8 and spec["cycles"] == 1


def test_bad_database_paths_are_one_line_errors(capsys, tmp_path):
    status, _, err = run_cli(capsys, "trials", "--db", str(tmp_path / "nowhere" / "h.sqlite"))
    assert status == 1 and "database folder does not exist" in err
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database" * 100)
    status, _, err = run_cli(capsys, "trials", "--db", str(junk))
    assert status == 1 and "not a usable harness database" in err and len(err.strip().splitlines()) == 1
    assert junk.read_bytes() == b"this is not a database" * 100
