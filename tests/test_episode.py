"""Episodes: several grasps of one object stored as linked trial rows and recognised together."""

import json

from conftest import run_cli

from harness import episode as episodes
from harness.recognition.models import find_builtin
from harness.recognize import presented_turn_deg, recognize_episode
from harness.session import resolve_spec
from harness.storage.db import open_db
from harness.storage.store import load_trial


def test_every_grasp_is_stored_linked_and_the_episode_is_fused_again(tmp_path, monkeypatch):
    db = open_db(tmp_path / "h.sqlite")
    spec = resolve_spec(None, {"manipulation.cycles": 1})
    # never confident, so that both grasps run (the stopping rule is tested below)
    monkeypatch.setattr(episodes, "recognize_episode", lambda *a, **k: {"grasps": 1, "confidence": None})
    outcome = episodes.run_episode(db, "sim", find_builtin("ellipse"), spec, seed=2, grasps=2)
    rows = list(db.query("select id, episode, grasp, seed, spec from trials order by id"))
    assert [(r["episode"], r["grasp"]) for r in rows] == [(outcome.episode_id, 0), (outcome.episode_id, 1)]
    assert [r["seed"] for r in rows] == [2, episodes.grasp_seed(2, 1)]
    turns = [json.loads(r["spec"])["placement"]["orientation_deg"] for r in rows]
    assert turns[0] == 0.0 and turns[1] in episodes.presentations(1)
    # what the fused recognition reads as each grasp's turn (``probabilistic.turn_consistent``)
    assert [presented_turn_deg(load_trial(db, r["id"])) for r in rows] == turns
    assert presented_turn_deg({"spec": {}}) is None
    fused = recognize_episode(db, outcome.episode_id, spec.match)
    ok = [r["id"] for r in db.query("select id from trials where status = 'ok'")]
    assert fused["grasps"] == len(ok) and fused["trial_ids"] == ok
    if ok:
        assert set(fused["posterior"]) >= {"unknown"} and 0.0 <= fused["confidence"] <= 1.0
        stored = list(db.query("select * from results where episode = ?", [outcome.episode_id]))
        assert len(stored) == 1 and stored[0]["grasps"] == len(ok) and stored[0]["trial_id"] == ok[-1]


def test_an_episode_stops_once_confident(tmp_path, monkeypatch):
    db = open_db(tmp_path / "h.sqlite")
    spec = resolve_spec(None, {"manipulation.cycles": 1})
    monkeypatch.setattr(episodes, "recognize_episode", lambda *a, **k: {"grasps": 1, "confidence": 0.99})
    outcome = episodes.run_episode(db, "sim", find_builtin("cylinder"), spec, seed=1, grasps=3)
    assert len(outcome.grasps) == 1 and db["trials"].count == 1


def test_recognising_a_missing_episode_or_fusing_with_the_paper_matcher_is_one_line(capsys, tmp_path):
    db = str(tmp_path / "h.sqlite")
    status, _, err = run_cli(capsys, "recognize", "7", "--episode", "--db", db)
    assert status == 1 and err.strip() == "harness: error: no episode 7 in the database"
    status, _, err = run_cli(capsys, "trial", "--object", "cylinder", "--grasps", "2", "--matcher", "paper", "--db", db)
    assert status == 1 and "probabilistic" in err and len(err.strip().splitlines()) == 1
    assert open_db(db)["trials"].count == 0


def test_trial_with_grasps_prints_the_fused_posterior(capsys, tmp_path):
    db = str(tmp_path / "h.sqlite")
    status, out, err = run_cli(capsys, "trial", "--object", "cylinder", "--grasps", "2", "--cycles", "1", "--db", db,
                               "--json")
    assert status == 0, err
    report = json.loads(out)
    assert report["grasps"] in (1, 2) and len(report["trial_ids"]) in (1, 2) and report["episode"] == 1
    assert "unknown" in report["posterior"] and len(report["posterior"]) <= 11
    assert report["confidence"] == (report["posterior"][report["recognized"]] if report["recognized"]
                                    else report["posterior"]["unknown"])
    status, out, _ = run_cli(capsys, "recognize", str(report["episode"]), "--episode", "--db", db, "--json")
    assert status == 0 and json.loads(out)["posterior"] == report["posterior"]
    status, out, err = run_cli(capsys, "recognize", str(report["episode"]), "--episode", "--db", db)
    assert status == 0 and "Traceback" not in err and "recognised" in out  # the table, as --json


def test_the_trial_table_shows_the_confidence_of_a_probabilistic_answer():
    from harness.commands.views import trial_rows

    report = {"object": "cylinder", "status": "ok", "message": "", "steps": 10, "cycles_completed": 1, "reversals": 2,
              "alpha_min_deg": -20.0, "alpha_max_deg": 20.0, "wall_s": 1.0, "hand_s": 2.0, "trial_id": 3,
              "recognized": None, "score": 0.4, "r2": None, "confidence": 0.71, "grasps": 2,
              "reconstruction_rms_mm": None, "method": "paper"}
    rows = dict(trial_rows(report, "db.sqlite"))
    assert rows["recognised"] == "unknown (confidence 0.71, 2 grasps)"
    rows = dict(trial_rows({**report, "posterior": {"box": 0.2, "disc": 0.09, "unknown": 0.71}}, "db.sqlite"))
    assert rows["recognised"] == "unknown (confidence 0.71; box next at 0.20; 2 grasps)"
    # unknown at 0.06 is a model leading short of the confidence asked, and the row says so
    rows = dict(trial_rows({**report, "confidence": 0.06, "posterior": {"box": 0.93, "unknown": 0.06}}, "db.sqlite"))
    assert rows["recognised"] == "unknown (box leads at 0.93, below match.confidence; 2 grasps)"
    rows = dict(trial_rows({**report, "recognized": "box", "confidence": 0.97,
                            "posterior": {"box": 0.97, "unknown": 0.02}}, "db.sqlite"))
    assert rows["recognised"] == "box (confidence 0.97, 2 grasps)"


def test_a_single_grasp_left_unknown_while_a_model_leads_says_how_to_look_again():
    from harness.commands.run import look_again_hint

    leading = {"status": "ok", "recognized": None, "confidence": 0.06, "posterior": {"box": 0.93, "unknown": 0.06}}
    hint = look_again_hint(leading, 1)
    assert hint.startswith("box leads") and "--grasps 3" in hint
    assert look_again_hint(leading, 3) is None  # more grasps were asked for already
    assert look_again_hint({**leading, "confidence": 0.9, "posterior": {"box": 0.05, "unknown": 0.9}}, 1) is None
    assert look_again_hint({**leading, "recognized": "box", "confidence": 0.97}, 1) is None
    assert look_again_hint({**leading, "status": "dropped"}, 1) is None
