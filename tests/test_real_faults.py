"""Every injected fault ends as a clear typed error or a retried success, and the hand ends off.

Each case runs the real client against the emulator with one fault (``harness.real.faults``),
checks that the fault really fired, and that the emulated controllers were powered off at the
end: by ``close`` after a success, by the emergency stop after an error. Short timeouts keep
the suite quick; a watchdog turns a hang into a failure with a traceback instead of a stuck run.
"""

import faulthandler
import time

import numpy as np
import pytest

from harness.errors import ControllerError, HandError, HandTimeoutError, ProtocolError
from harness.grasp import run_grasp
from harness.real.backend import RealHand
from harness.real.emulator import Emulator
from harness.recognition.models import find_builtin
from harness.spec import TrialSpec

FAST = {"reply_timeout_s": 0.2, "tactile_timeout_s": 0.2, "retries": 2}
MOVE = np.array([20.0, 10.0, 0, 0, 0, 0, 0])


@pytest.fixture(autouse=True)
def watchdog():
    faulthandler.dump_traceback_later(120, exit=True)
    yield
    faulthandler.cancel_dump_traceback_later()


def angles(hand):
    hand.joint_angles()


def move(hand):
    hand.move(MOVE)


def tactile(hand):
    hand.read_tactile()


def grasp(hand):
    result = run_grasp(hand, find_builtin("cylinder"), hand.spec)
    assert result.contacts.force_n >= hand.spec.grasp.force_desired_n


def stream(hand):
    for _ in range(6):
        hand.read_tactile()


CASES = [
    # a retried success
    ("garble:pos@1", angles, None),
    ("drop-can-frame:pos@1", angles, None),
    ("no-reply:pos@1", angles, None),
    ("drop-can-frame:p@1", move, None),
    ("no-reply:m@1", move, None),
    ("garble:state@1", move, None),
    ("drop-frame@1", tactile, None),
    ("corrupt-frame@1", tactile, None),
    ("no-reply:m@12", grasp, None),
    ("stop-streaming@3", stream, None),
    # a clear typed error
    ("error:p@1=17", move, ControllerError),
    ("error:m@1=28", move, ControllerError),
    ("no-reply:pos@1+", angles, HandTimeoutError),
    ("garble:p@1+", move, ProtocolError),
    ("drop-frame@1+", tactile, HandTimeoutError),
    ("error:p@20=24", grasp, ControllerError),
    ("stop-streaming@3+", stream, HandTimeoutError),
]


@pytest.mark.parametrize("fault, action, error", CASES, ids=[c[0] for c in CASES])
def test_a_fault_ends_as_a_retried_success_or_a_typed_error_and_the_hand_off(fault, action, error):
    options = {"tactile_mode": "stream"} if action is stream else {}
    with Emulator(TrialSpec(), seed=1, faults=[fault]) as emu:
        hand = RealHand.open(TrialSpec(), 1, emulate=emu, **FAST, **options)
        if error is None:
            with hand:
                hand.power_on()
                action(hand)
        else:
            with pytest.raises(error):
                with hand:
                    hand.power_on()
                    action(hand)
        assert emu.faults.fired, f"{fault} never fired"
        assert emu.sdh.received[0] == "ver" and any(c.startswith("power=1") for c in emu.sdh.received)
        assert not emu.powered
        assert emu.sdh.violations == []


def test_after_an_error_the_emergency_stop_sequence_reaches_the_controller():
    with Emulator(TrialSpec(), seed=1, faults=["error:p@2=17"]) as emu:
        with pytest.raises(ControllerError) as caught:
            with RealHand.open(TrialSpec(), 1, emulate=emu, **FAST) as hand:
                hand.move(MOVE)
                hand.move(MOVE + 5)
        assert caught.value.code == 17 and caught.value.command.startswith("p=")
        power_off = max(i for i, c in enumerate(emu.sdh.received) if c == "power=0,0,0,0,0,0,0")
        assert emu.sdh.received[power_off + 1:] == ["pos", "p=" + ",".join(f"{a:.3f}" for a in hand.last_estop.angles_deg)]
        assert hand.last_estop.powered_off and not emu.powered


def test_ctrl_c_during_a_move_powers_the_controllers_off(monkeypatch):
    with Emulator(TrialSpec(), seed=1) as emu:
        hand = RealHand.open(TrialSpec(), 1, emulate=emu, **FAST)

        def interrupted(duration):
            raise KeyboardInterrupt

        monkeypatch.setattr(hand.sdh, "wait_until_still", interrupted)
        with pytest.raises(KeyboardInterrupt):
            with hand:
                hand.move(MOVE)
        assert not emu.powered and hand.last_estop.powered_off


def test_an_unconfirmed_power_off_is_reported_not_raised_and_the_rest_of_the_stop_runs():
    with Emulator(TrialSpec(), seed=1, faults=["no-reply:power@2+"]) as emu:
        with pytest.raises(RuntimeError, match="trial failed"):
            with RealHand.open(TrialSpec(), 1, emulate=emu, **FAST) as hand:
                hand.move(MOVE)
                raise RuntimeError("trial failed")
        assert not hand.last_estop.powered_off and "power=0" in hand.last_estop.errors[0]
        assert not emu.powered  # the command arrived; only its reply was lost
        assert emu.sdh.received[-1].startswith("p=")


def test_a_dead_link_ends_in_a_timeout_and_an_emergency_stop_that_does_not_hang():
    with Emulator(TrialSpec(), seed=1) as emu:
        with pytest.raises(HandTimeoutError):
            with RealHand.open(TrialSpec(), 1, emulate=emu, **FAST) as hand:
                hand.move(MOVE)
                emu.sdh_server.stop()  # the joint controller goes silent
                hand.joint_angles()
        assert not hand.last_estop.powered_off and len(hand.last_estop.errors) == 2


def test_a_hand_that_was_emergency_stopped_does_not_move_again_until_powered_on():
    with Emulator(TrialSpec(), seed=1) as emu:
        with RealHand.open(TrialSpec(), 1, emulate=emu, **FAST) as hand:
            hand.move(MOVE)
            hand.power_off()
            with pytest.raises(HandError, match="emergency-stopped"):
                hand.move(MOVE + 1)
            hand.power_on()
            assert np.allclose(hand.move(MOVE + 1), MOVE + 1, atol=0.1)
        assert not emu.powered


def test_a_controller_left_streaming_and_greeting_is_tamed_on_connect():
    with Emulator(TrialSpec(), seed=1, streaming_at_start=True) as emu:
        with RealHand.open(TrialSpec(), 1, emulate=emu, **FAST) as hand:
            assert hand.dsa.reader.greetings == 3
            assert not emu.dsa.streaming and emu.dsa.streamed >= 0
            frame = hand.read_tactile()
            assert len(frame.pads) == 6


def test_streamed_frames_are_drained_to_the_newest():
    with Emulator(TrialSpec(), seed=1) as emu:
        with RealHand.open(TrialSpec(), 1, emulate=emu, tactile_mode="stream", **FAST) as hand:
            first = hand.dsa.latest_frame()
            time.sleep(0.2)  # let a few frames pile up
            newest = hand.dsa.latest_frame(fresh=False)
            assert newest.timestamp_ms > first.timestamp_ms
            later = hand.dsa.drain()
            assert later is None or later.timestamp_ms > newest.timestamp_ms
