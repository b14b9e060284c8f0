"""Property tests of the CLI's refusals: random values of the right type for ``enroll --shape
--param`` and ``trial --set`` either succeed or are refused in one line (exit 1 or 2), never a
traceback, and a refusal leaves the database's rows as they were.

``trial --set`` runs with a backend that is not installed, so a value the spec accepts is refused
a moment later by the backend registry: what is tested is that every spec value is either taken
or refused cleanly, without running a trial per example."""

import dataclasses
import json
import sqlite3

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from harness.cli import main
from harness.recognition.shapes import SHAPES
from harness.spec import TrialSpec
from harness.storage.db import open_db

PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6).map(float),
                    st.floats(-200, 200), st.sampled_from([1e300, -1e300, 1e-300, 0.0, 1e7, 3.0, 64.5]))


def _rows(path):
    conn = sqlite3.connect(path)
    try:
        return {t: conn.execute(f"select * from [{t}] order by rowid").fetchall()
                for (t,) in conn.execute("select name from sqlite_master where type = 'table'")}
    finally:
        conn.close()


def _run(capsys, argv):
    status = main(argv)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def _refused_cleanly(status, err):
    lines = err.strip().splitlines()
    assert status in (1, 2), (status, err)
    assert len(lines) == 1 and lines[0].startswith("harness: error:") and "Traceback" not in err, err


@st.composite
def shape_params(draw):
    kind = draw(st.sampled_from(sorted(SHAPES)))
    names = sorted(SHAPES[kind].defaults) + ["zz"]
    chosen = draw(st.lists(st.sampled_from(names), unique=True, max_size=len(names)))
    return kind, {name: draw(numbers) for name in chosen}


@PROPERTY
@given(shape=shape_params(), height=st.one_of(st.none(), numbers))
def test_enroll_a_shape_with_any_numbers_succeeds_or_refuses_cleanly(capsys, tmp_path, shape, height):
    kind, params = shape
    db = tmp_path / "p.sqlite"
    open_db(db).conn.close()
    before = _rows(db)
    argv = ["enroll", "probe", "--shape", kind, "--db", str(db), "--json"]
    for key, value in params.items():
        argv += ["--param", f"{key}={value!r}"]
    if height is not None:
        argv += ["--height", repr(height)]
    status, out, err = _run(capsys, argv)
    if status == 0:
        model = json.loads(out)
        assert model["name"] == "probe" and model["height_mm"] > 0
        status, out, err = _run(capsys, ["objects", "--db", str(db), "--json"])
        assert status == 0 and "probe" in {m["name"] for m in json.loads(out)}, err
        _run(capsys, ["forget", "probe", "--db", str(db)])
    else:
        _refused_cleanly(status, err)
        assert _rows(db) == before


def _settings():
    """Every scalar spec setting as (dotted key, strategy of values of its type)."""
    out = []
    for part in dataclasses.fields(TrialSpec):
        spec = getattr(TrialSpec(), part.name)
        for f in dataclasses.fields(spec):
            value = getattr(spec, f.name)
            if isinstance(value, bool):
                values = st.booleans().map(lambda v: "true" if v else "false")
            elif isinstance(value, int):
                values = st.integers(-10**20, 10**20).map(str)
            elif isinstance(value, float):
                values = numbers.map(repr)
            elif isinstance(value, str):
                values = st.text(max_size=8).map(json.dumps)
            else:
                continue
            out.append(st.tuples(st.just(f"{part.name}.{f.name}"), values))
    return st.one_of(out)


@PROPERTY
@given(items=st.lists(_settings(), min_size=1, max_size=3))
def test_trial_set_with_any_value_of_its_type_is_taken_or_refused_cleanly(capsys, tmp_path, items):
    db = tmp_path / "p.sqlite"
    open_db(db).conn.close()
    before = _rows(db)
    argv = ["trial", "--object", "cylinder", "--backend", "not-installed", "--db", str(db)]
    for key, value in items:
        argv += ["--set", f"{key}={value}"]
    status, _, err = _run(capsys, argv)
    _refused_cleanly(status, err)
    assert _rows(db) == before
