"""Whole trials through the real backend's code path (the emulator behind both wire protocols):
a clean one is stored ok and recognised; one that a controller fault ends is stored with its
status, and the emulated controllers end powered off either way."""

import pytest

from harness.real.emulator import Emulator
from harness.recognition.models import find_builtin
from harness.runner import run_and_store
from harness.spec import TrialSpec
from harness.storage.db import open_db
from harness.storage.store import load_trial


def emulated_trial(faults, spec=None):
    spec = spec or TrialSpec()
    db = open_db()
    with Emulator(spec, seed=1, faults=faults) as emu:
        outcome = run_and_store(db, "real", find_builtin("cylinder"), spec, 1, emulate=emu,
                                reply_timeout_s=0.3, tactile_timeout_s=0.3)
        powered = emu.powered
        fired = list(emu.faults.fired)
    return db, outcome, powered, fired


def test_a_default_trial_through_the_wire_protocols_is_stored_ok_and_recognised():
    db, outcome, powered, _ = emulated_trial([])
    report = outcome.report
    assert report["status"] == "ok" and report["backend"] == "real"
    assert report["cycles_completed"] == TrialSpec().manipulation.cycles
    assert report["recognized"] == "cylinder"
    assert not powered
    stored = load_trial(db, outcome.trial_id)
    assert stored["status"] == "ok" and len(stored["steps"]) == len(outcome.record.steps)


@pytest.mark.parametrize("fault, status, says", [("error:p@150=17", "error", "E17"),
                                                 ("no-reply:pos@200+", "error", "no reply to 'pos'")])
def test_a_trial_a_controller_fault_ends_is_stored_with_its_status_and_the_hand_off(fault, status, says):
    """Both faults hit during manipulation, after the grasp (the record has steps)."""
    db, outcome, powered, fired = emulated_trial([fault])
    assert fired, f"{fault} never fired"
    assert outcome.report["status"] == status and says in outcome.report["message"]
    assert outcome.report["recognized"] is None  # a trial that did not end ok is not recognised
    stored = load_trial(db, outcome.trial_id)
    assert stored["status"] == status and stored["message"] == outcome.report["message"]
    assert 0 < len(stored["steps"]) < 250
    assert not powered
