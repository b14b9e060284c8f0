"""Issue 12's refusals: every bad input gives one line ``harness: error: ...`` and a non-zero exit,
never a traceback, and leaves the database's rows (and a foreign file's bytes) as they were."""

import hashlib
import json
import sqlite3

import numpy as np
import pytest
from conftest import run_cli

from harness.errors import DatabaseError, ObjectError, ProtocolError
from harness.real.ascii import parse_number, parse_reply
from harness.recognition.shapes import make_contour
from harness.storage.db import open_db, resolve_path


def _rows(path) -> dict:
    """Every row of every table: what a refusal must leave alone."""
    conn = sqlite3.connect(path)
    try:
        tables = [r[0] for r in conn.execute("select name from sqlite_master where type = 'table' order by name")]
        return {t: conn.execute(f"select * from [{t}] order by rowid").fetchall() for t in tables}
    finally:
        conn.close()


def _refused(capsys, *argv):
    """Run the CLI; assert it refused in one line; return that line."""
    status, out, err = run_cli(capsys, *argv)
    lines = err.strip().splitlines()
    assert status not in (0, 3, 130), (status, err)
    assert "Traceback" not in err and len(lines) == 1 and lines[0].startswith("harness: error:"), err
    return lines[0]


@pytest.fixture
def stored_trial(capsys):
    """A database with one short stored trial (id 1)."""
    status, _, err = run_cli(capsys, "trial", "--object", "cylinder", "--cycles", "1", "--json")
    assert status == 0, err
    return resolve_path()


@pytest.mark.parametrize("argv, says", [
    (("enroll", "x", "--shape", "polygon", "--param", "r=10", "--param", "fillet=20"), "fillet must be below"),
    (("enroll", "x", "--shape", "cylinder", "--height", "nan"), "--height"),
    (("enroll", "x", "--shape", "cylinder", "--height", "inf"), "--height"),
    (("enroll", "x", "--shape", "cylinder", "--height", "-1"), "--height"),
    (("enroll", "x", "--shape", "cylinder", "--height", "0"), "--height"),
    (("enroll", "x", "--shape", "cylinder", "--param", "r=nan"), "--param"),
    (("trial", "--object", "cylinder", "--seed", "-1"), "--seed"),
    (("trial", "--object", "cylinder", "--seed", "1180591620717411303424"), "--seed"),
    (("show", "1180591620717411303424"), "TRIAL_ID"),
    (("recognize", "1180591620717411303424"), "TRIAL_ID"),
    (("enroll", "x", "--from-trial", "1180591620717411303424"), "--from-trial"),
    (("trial", "--object", "cylinder", "--set", "sim.contour_points=2"), "--set sim.contour_points must be at least"),
    (("trial", "--object", "cylinder", "--set", "sim.timestep_s=1"), "--set sim.timestep_s must be at most 0.01 s"),
    (("trial", "--object", "cylinder", "--set", "placement.settle_steps=240"),
     "--set placement.settle_steps is not a setting; known in placement:"),
    (("trial", "--object", "cylinder", "--set", "placement.settle_s=nan"), "--set placement.settle_s must be a finite"),
    (("trial", "--object", "cylinder", "--cycles", "0"), "--cycles must be positive"),
    (("trial", "--object", "cylinder", "--set", "sim.solver_iterations=100000000000000000000"), "must be at most"),
    (("trial", "--object", "cylinder", "--set", "match.spacing_mm=1e-300"), "--set match.spacing_mm must be within"),
    (("enroll", "x", "--shape", "polygon", "--param", "n=1e300"), "must be within"),
    (("enroll", "x", "--shape", "cylinder", "--param", "r=1e300"), "must be within"),
    (("trial", "--object", "cylinder", "--set", "manipulation.cycle=1"), "--set manipulation.cycle is not a setting"),
    (("emulate", "--sdh-tcp-port", "99999"), "--sdh-tcp-port"),
    (("emulate", "--transport", "can", "--can-interface", "bogus", "--serve-seconds", "0"), "CAN interface 'bogus'"),
    (("trial", "--object", "cylinder", "--backend", "real", "--emulate", "--fault", "no-reply:bogus@1"),
     "no command 'bogus'"),
    (("trial", "--object", "cylinder", "--backend", "real", "--emulate", "--fault", "no-reply:m@99999999999"),
     "would never fire"),
    (("trial", "--object", "cylinder", "--fault", "drop-frame@2"), "--fault goes with"),
    (("hand", "read", "--emulate", "--tactile-port", "socket://127.0.0.1:1"), "takes no --tactile-port"),
    (("enroll", "unknown", "--shape", "cylinder"), "is reserved"),  # the matcher's answer
    (("enroll", "All", "--shape", "cylinder"), "is reserved"),  # the nightly's keyword
    (("enroll", "a,b", "--shape", "cylinder"), "may not contain a comma"),
    (("enroll", "x" * 65, "--shape", "cylinder"), "at most 64"),
    (("enroll", "x", "--shape", "cylinder", "--height", "1e-9"), "height must be 5..1000 mm"),
    (("enroll", "x", "--shape", "cylinder", "--height", "1e308"), "height must be 5..1000 mm"),
    (("trial", "--object", "cylinder", "--cycles", "2", "--set", "manipulation.cycles.x=1"),
     "manipulation.cycles is a value, not a section"),
    (("trial", "--object", "cylinder", "--set", "manipulation=3", "--set", "manipulation.cycles=2"),
     "manipulation is a value, not a section"),
    (("trial", "--object", "cylinder", "--set", 'sensor.distal_u_bias=[["-20","0.1"],["20","0.2"]]'), "pairs of numbers"),
    (("trial", "--object", "cylinder", "--set", "sensor.distal_u_bias=[[-20,true],[20,false]]"), "pairs of numbers"),
    (("trial", "--object", "cylinder", "--set", "sim.timestep_s=1e-300"), "must be at least"),
    (("trial", "--object", "cylinder", "--set", "sensor.frame_rate_hz=1e-300"), "must be within 1..1000 Hz"),
    (("trials", "--limit", "9223372036854775808"), "--limit"),
    (("replay", "1", "--fps", "nan", "--video", "never.gif"), "--fps within"),
    (("replay", "1", "--fps", "1e-9", "--video", "never.gif"), "--fps within"),
    (("replay", "1", "--speed", "nan", "--video", "never.gif"), "--speed must be within"),
    (("nightly", "--objects", ",", "--seeds", "1"), "no object given"),
    (("hand", "move", "1=10", "--velocity", "1e-300", "--emulate"), "--velocity"),  # 0.000 on the wire
    (("trial", "--object", "cylinder", "--set", "match.sigma_normal_deg=1e-300"), "must be at least 0.01 deg"),
    (("trial", "--object", "cylinder", "--set", "match.unknown_z=1e300"), "must be at most 100 scales"),
    (("enroll", "x", "--shape", "cylinder", "--section-z", "40"), "--section-z goes with --mesh"),
    (("enroll", "x", "--shape", "cylinder", "--method", "pose"), "--method goes with --from-trial"),
    (("enroll", "x", "--shape", "polygon", "--param", "n=3.5"), "must be a whole number of at least 3"),
    (("enroll", "x", "--shape", "polygon", "--param", "n=2"), "must be a whole number of at least 3"),
    (("enroll", "x", "--shape", "cylinder", "--param", "r=10", "--param", "r=12"), "r is given twice"),
    (("emulate", "--serve-seconds", "-1"), "--serve-seconds"),
    (("export", "1", "--out", ""), "--out"),
    (("export", "1", "--out", "/dev/null/trial.csv"), "/dev/null is a file, not a folder"),
])
def test_a_bad_input_is_one_line_and_changes_no_row(capsys, stored_trial, argv, says):
    before = _rows(stored_trial)
    line = _refused(capsys, *argv)
    assert says in line
    assert _rows(stored_trial) == before


def test_show_prints_a_stored_trial_as_a_table(capsys, stored_trial):
    status, out, err = run_cli(capsys, "show", "1")
    assert status == 0, err
    assert "77 moves" in out or "moves" in out and "recognised" in out


def test_a_contour_with_too_many_points_is_refused(capsys, tmp_path):
    t = np.linspace(0, 2 * np.pi, 100_000, endpoint=False)
    path = tmp_path / "fine.csv"
    path.write_text("x_mm,y_mm\n" + "\n".join(f"{40 * np.cos(a):.6f},{40 * np.sin(a):.6f}" for a in t) + "\n")
    assert "at most 20,000" in _refused(capsys, "trial", "--object-file", str(path))


@pytest.mark.parametrize("points", [
    [(0, 0), (10, 0), (10, 10), (0, 10), (0, 0)],  # a square, first point repeated
    # the same square with midpoints on three sides: its closing edge is its longest
    [(0, 0), (5, 0), (10, 0), (10, 5), (10, 10), (5, 10), (0, 10), (0, 0)],
])
def test_a_contour_that_repeats_its_first_point_is_closed(points):
    assert make_contour(np.array(points, dtype=float)).area > 0


def test_a_circle_far_from_the_origin_is_closed():
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    circle = np.stack([1e6 + 40 * np.cos(t), 1e6 + 40 * np.sin(t)], -1)
    assert make_contour(circle).area == pytest.approx(np.pi * 40 ** 2, rel=1e-3)


def test_an_open_polyline_is_still_refused():
    with pytest.raises(ObjectError, match="not closed"):
        make_contour(np.array([(0, 0), (10, 0), (10, 10), (0, 10), (0, 40)], dtype=float))


@pytest.mark.parametrize("schema", ["create table customers (id integer primary key, name text)",
                                    "create table models (id integer primary key, colour text)"])
def test_a_foreign_database_is_refused_and_its_bytes_are_unchanged(capsys, tmp_path, schema):
    path = tmp_path / "theirs.sqlite"
    conn = sqlite3.connect(path)
    conn.execute(schema)
    conn.execute("insert into " + schema.split()[2] + " values (1, 'x')")
    conn.commit()
    conn.close()
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    assert "another application's database" in _refused(capsys, "objects", "--db", str(path))
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest
    assert sorted(p.name for p in tmp_path.iterdir()) == ["theirs.sqlite"]


def test_migrations_apply_in_one_transaction(tmp_path):
    """A harness database whose later migration fails keeps none of the pending ones."""
    path = tmp_path / "half.sqlite"
    open_db(path).conn.close()
    conn = sqlite3.connect(path)
    conn.execute("delete from _sqlite_migrations where name in ('m002_step_pose', 'm003_models_and_results')")
    for column in ("est_x", "est_z", "pad1", "pad2"):  # m002 can add them again...
        conn.execute(f"alter table steps drop column {column}")
    conn.commit()  # ... but m003 fails: its tables exist
    before = _rows(path), _schema(path)
    conn.close()
    with pytest.raises(DatabaseError, match="not a usable harness database"):
        open_db(path)
    assert (_rows(path), _schema(path)) == before


def test_a_new_database_interrupted_while_it_is_made_leaves_no_file(tmp_path, monkeypatch):
    """Ctrl-C while a new file's schema is made leaves nothing behind (no empty or half-made
    database for the next command to puzzle over), and the next open makes it whole."""
    from harness.storage import db as storage

    def interrupted(_db):
        raise KeyboardInterrupt

    path = tmp_path / "new.sqlite"
    monkeypatch.setattr(storage.migrations, "apply", interrupted)
    with pytest.raises(KeyboardInterrupt):
        open_db(path)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    assert set(storage.TABLES) <= set(open_db(path).table_names())


def _schema(path) -> list:
    conn = sqlite3.connect(path)
    try:
        return conn.execute("select type, name, sql from sqlite_master order by name").fetchall()
    finally:
        conn.close()


def test_a_dropped_steps_table_is_refused_not_recreated(capsys, tmp_path):
    path = tmp_path / "h.sqlite"
    open_db(path).conn.close()
    conn = sqlite3.connect(path)
    conn.execute("drop table steps")
    conn.commit()
    conn.close()
    assert "lost its 'steps' table" in _refused(capsys, "objects", "--db", str(path))
    assert "steps" not in _rows(path)


@pytest.mark.parametrize("text", ["1e999", "-1e999", "9" * 400])
def test_the_wire_parser_refuses_numbers_that_overflow(text):
    with pytest.raises(ProtocolError):
        parse_number(text)


def test_whole_numbers_out_of_range_are_a_protocol_error():
    with pytest.raises(ProtocolError):
        parse_reply("STATE=1e300,0,0,0,0,0,0").ints(7)
    assert list(parse_reply("STATE=1,0,0,0,0,0,6").ints(7)) == [1, 0, 0, 0, 0, 0, 6]


def test_a_can_timeout_is_one_line_without_verbose(capsys):
    line = _refused(capsys, "hand", "info", "--can-interface", "virtual", "--can-channel", "nobody-answers")
    assert "no reply to 'ver'" in line


@pytest.mark.parametrize("argv", [
    ("trial", "--object", "cylinder", "--delta-theta", "1e3", "--json"),
    ("trial", "--object", "cylinder", "--backend", "real", "--emulate", "--fault", "error:p@3=17", "--json"),
])
def test_a_trial_that_does_not_end_ok_exits_3_and_prints_its_record(capsys, argv):
    status, out, err = run_cli(capsys, *argv)
    assert status == 3, err
    record = json.loads(out)
    assert record["status"] in ("error", "dropped", "aborted") and record["trial_id"] >= 1
    stored = open_db()["trials"].get(record["trial_id"])
    assert stored["status"] == record["status"]


def test_a_model_row_an_older_harness_stored_without_height_is_listed_and_refused(capsys, stored_trial):
    conn = sqlite3.connect(stored_trial)
    conn.execute("insert into models (name, kind, params, contour, height_mm, source, created) "
                 "select 'tall', kind, params, contour, NULL, source, created from models where name = 'cylinder'")
    conn.commit()
    conn.close()
    status, out, err = run_cli(capsys, "objects")
    assert status == 0 and "tall" in out, err
    before = _rows(stored_trial)
    assert "no usable height" in _refused(capsys, "trial", "--object", "tall")
    assert _rows(stored_trial) == before


def test_a_contour_far_beyond_the_hands_range_is_refused_and_every_later_trial_still_runs(capsys, tmp_path,
                                                                                          stored_trial):
    """A contour in the wrong units (1e9 mm across) once enrolled and then broke every
    recognition on its database; now it is refused, the catalogue as it was."""
    huge = tmp_path / "huge.csv"
    huge.write_text("x_mm,y_mm\n0,0\n1e9,0\n1e9,1e9\n0,1e9\n")
    before = _rows(stored_trial)
    assert "mm across; at most 4000 mm" in _refused(capsys, "enroll", "big", "--contour", str(huge))
    assert "mm across" in _refused(capsys, "trial", "--object-file", str(huge))
    assert _rows(stored_trial) == before
    with sqlite3.connect(stored_trial) as conn:  # as an older harness, which did not check, stored it
        conn.execute("insert into models (name, kind, params, contour, height_mm, source, created) values "
                     "('big', 'contour', '{}', ?, 100.0, '', '')", [json.dumps([[0, 0], [1e9, 0], [1e9, 1e9], [0, 1e9]])])
    before = _rows(stored_trial)
    assert "'harness forget big' removes it" in _refused(capsys, "recognize", "1")
    assert _rows(stored_trial) == before
    assert run_cli(capsys, "forget", "big")[0] == 0 and run_cli(capsys, "recognize", "1")[0] == 0
    before = _rows(stored_trial)
    named = tmp_path / "unknown.csv"  # a contour file's trial is named for the file
    named.write_text("x_mm,y_mm\n0,0\n40,0\n40,30\n0,30\n")
    assert "is reserved" in _refused(capsys, "trial", "--object-file", str(named))
    assert _rows(stored_trial) == before


def test_a_read_only_database_is_refused_before_the_trial_runs(capsys, stored_trial, monkeypatch):
    """The record is written at the trial's end: a database that cannot be written would lose
    the whole run then, so every writer asks first."""
    import os

    real_access = os.access
    locked = {str(stored_trial), str(stored_trial.parent)}  # as on a read-only mount
    monkeypatch.setattr(os, "access", lambda path, mode, **kw: False if mode == os.W_OK and
                        str(path) in locked else real_access(path, mode, **kw))
    before, digest = _rows(stored_trial), hashlib.sha256(stored_trial.read_bytes()).hexdigest()
    for argv in (("trial", "--object", "cylinder"), ("enroll", "x", "--shape", "cylinder"), ("forget", "ellipse"),
                 ("recognize", "1"), ("nightly", "--objects", "cylinder", "--seeds", "1")):
        assert "is read-only" in _refused(capsys, *argv)
    assert _rows(stored_trial) == before
    # reading still works, through a read-only connection that leaves the file's bytes alone
    for argv in (("objects",), ("trials", "--json"), ("show", "1", "--json")):
        status, out, err = run_cli(capsys, *argv)
        assert status == 0 and "cylinder" in out, err
    exported = stored_trial.parent.parent / "t1.csv"
    assert run_cli(capsys, "export", "1", "--out", str(exported))[0] == 0 and exported.stat().st_size > 0
    assert hashlib.sha256(stored_trial.read_bytes()).hexdigest() == digest


def test_a_database_that_fails_under_a_running_command_is_one_line(capsys, stored_trial, monkeypatch):
    import harness.storage.catalog as catalog

    def fails(db, name):
        raise sqlite3.OperationalError("attempt to write a readonly database")

    monkeypatch.setattr(catalog, "forget_model", fails)
    assert "could not be written" in _refused(capsys, "forget", "ellipse")
    monkeypatch.setattr(catalog, "forget_model", lambda db, name: db.execute("select * from no_such_table"))
    with pytest.raises(sqlite3.OperationalError):  # our own wrong query stays a traceback: a bug
        run_cli(capsys, "forget", "ellipse")


def test_a_trial_of_a_contour_file_on_an_empty_catalogue_is_stored_to_enrol_from(capsys, tmp_path):
    db = str(tmp_path / "h.sqlite")
    for name in ("cylinder", "ellipse", "object-1"):
        assert run_cli(capsys, "forget", name, "--db", db)[0] == 0
    oval = tmp_path / "oval.csv"
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    oval.write_text("x_mm,y_mm\n" + "".join(f"{30 * np.cos(a):.4f},{20 * np.sin(a):.4f}\n" for a in t))
    assert "none are enrolled" in _refused(capsys, "trial", "--object-file", str(oval), "--grasps", "2", "--db", db)
    status, out, err = run_cli(capsys, "trial", "--object-file", str(oval), "--cycles", "1", "--db", db, "--json")
    report = json.loads(out)
    assert status == 0 and report["status"] == "ok", err
    assert report["not_recognized"] == "no models are enrolled" and report["recognized"] is None
    assert run_cli(capsys, "enroll", "oval", "--from-trial", str(report["trial_id"]), "--db", db)[0] == 0


def test_a_nightly_whose_object_never_ends_ok_exits_non_zero(capsys, tmp_path):
    db = str(tmp_path / "h.sqlite")
    assert run_cli(capsys, "enroll", "sliver", "--shape", "ellipse", "--param", "a=30", "--param", "b=0.8",
                   "--db", db)[0] == 0  # thinner than the simulator's 2 mm: every trial of it ends in error
    status, _, err = run_cli(capsys, "nightly", "--objects", "sliver", "--seeds", "1", "--workers", "1",
                             "--out", str(tmp_path / "n"), "--db", db)
    assert status == 1 and "no trial of sliver ended ok" in err


def test_a_malformed_hand_config_is_one_line(capsys, tmp_path):
    broken = tmp_path / "hand.ini"
    broken.write_text("[hand\nx\n")
    assert "is not valid INI" in _refused(capsys, "hand", "read", "--hand-config", str(broken), "--emulate")


@pytest.mark.parametrize("text, says", [
    ("x_mm,y_mm,z_mm\n0,0,1\n10,0,1\n10,10,1\n", "expected the header x_mm,y_mm"),
    ("x_mm,y_mm\n0,0\n10,0,5\n10,10\n0,10\n", "line 3: expected two values x_mm,y_mm, got 3"),
])
def test_a_contour_file_with_a_third_column_is_refused_not_cut(capsys, tmp_path, text, says):
    path = tmp_path / "part.csv"
    path.write_text(text)
    db = tmp_path / "d.sqlite"
    assert says in _refused(capsys, "enroll", "part", "--contour", str(path), "--db", str(db))
    assert not db.exists() or all("part" not in row for row in _rows(db).get("models", []))


def test_a_mesh_whose_section_holds_two_bodies_is_refused(capsys, tmp_path):
    import trimesh

    two = trimesh.util.concatenate([trimesh.creation.box((40, 30, 50)),
                                    trimesh.creation.box((20, 20, 50)).apply_translation((50, 0, 0))])
    two.export(tmp_path / "two.stl")
    db = str(tmp_path / "d.sqlite")
    line = _refused(capsys, "enroll", "two", "--mesh", str(tmp_path / "two.stl"), "--db", db)
    assert "2 separate outlines" in line
    sliver = trimesh.util.concatenate([trimesh.creation.box((40, 30, 50)),
                                       trimesh.creation.box((2, 2, 50)).apply_translation((50, 0, 0))])
    sliver.export(tmp_path / "sliver.stl")  # 4 of 1,200 mm^2: a stray loop, not a body
    status, out, err = run_cli(capsys, "enroll", "one", "--mesh", str(tmp_path / "sliver.stl"), "--db", db, "--json")
    assert status == 0, err
    assert json.loads(out)["name"] == "one"
