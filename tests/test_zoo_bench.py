"""``harness.zoo_bench build --check``: the check set's episodes against the zoo's catalogue."""

from harness import zoo_bench
from harness.recognition import zoo
from harness.storage.catalog import model_names
from harness.storage.db import open_db


def test_a_check_build_runs_check_shapes_against_the_zoo_and_check_catalogue(tmp_path):
    path = str(tmp_path / "check.sqlite")
    out = zoo_bench.build(path, seeds=1, grasps=1, workers=1, only=["u-check-509"], check=True)
    db = open_db(path)
    assert [r["object"] for r in db.query("select object from episodes")] == ["u-check-509"]
    assert out["trials"] == 1 and sum(out["statuses"].values()) == 1
    enrolled = set(model_names(db))
    assert {m.name for m, e in zoo.load_zoo() if e} <= enrolled
    assert {m.name for m, e in zoo.check_models() if e} <= enrolled
    assert not {m.name for m, e in zoo.load_zoo() + zoo.check_models() if not e} & enrolled
