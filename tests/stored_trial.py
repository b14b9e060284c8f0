"""A short sim trial stored in a database of its own: what export, replay and video tests read."""

from harness.storage.db import open_db
from harness.storage.store import load_trial


def store_short_trial(path, object_name: str, seed: int, cycles: int = 1) -> dict:
    """Run and store one trial of ``cycles`` ccw/cw cycles; returns it as ``load_trial`` does."""
    from harness.recognition.models import find_builtin
    from harness.runner import run_and_store
    from harness.spec import load_trial_spec

    db = open_db(path)
    spec = load_trial_spec(None, {"manipulation.cycles": cycles})
    outcome = run_and_store(db, "sim", find_builtin(object_name), spec, seed)
    return load_trial(db, outcome.trial_id)
