"""No command outside the limits ever reaches the bus: a listener records every CAN frame.

The emulated controller reports limits tighter than the facts sheet, so the test also shows
the client adopting them. Random targets, velocities and currents (many outside the limits)
are thrown at the hand; then every command line rebuilt from the recorded id-42 frames is
checked against the reported limits, and the emulated firmware's own refusals must be none.
"""

import can
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from harness import sdh2
from harness.errors import HandLimitError
from harness.real.ascii import parse_command, parse_number
from harness.real.backend import RealHand
from harness.real.emu_sdh import EmulatedLimits
from harness.real.emulator import Emulator
from harness.spec import TrialSpec

TIGHT = EmulatedLimits(p_min=(5.0, -80.0, -90.0, -90.0, -90.0, -60.0, -90.0),
                       p_max=(85.0, 60.0, 90.0, 90.0, 70.0, 90.0, 45.0),
                       vlim=(50.0, 80.0, 120.0, 100.0, 100.0, 30.0, 100.0))  # 120 > the facts' 100


@pytest.fixture(scope="module")
def rig():
    emu = Emulator(TrialSpec(), seed=4, limits=TIGHT).start()
    recorder = can.Bus(interface="virtual", channel=emu.can_channel)
    hand = RealHand.open(TrialSpec(), 4, emulate=emu, reply_timeout_s=0.5)
    yield emu, recorder, hand
    hand.close()
    recorder.shutdown()
    emu.stop()


def sent_lines(recorder) -> list[str]:
    frames = []
    while (msg := recorder.recv(timeout=0.0)) is not None:
        frames.append(msg)
    to_hand = [m for m in frames if m.arbitration_id == 42]
    assert all(not m.is_extended_id and len(m.data) <= 8 for m in to_hand)
    assert {m.arbitration_id for m in frames} <= {42, 43}
    return b"".join(bytes(m.data) for m in to_hand).decode("ascii").split("\r\n")


def test_the_hand_adopts_the_tighter_limits_but_never_looser_ones(rig):
    _, _, hand = rig
    assert hand.limits.min_deg == (5.0, -80.0, -90.0, -90.0, -90.0, -60.0, -90.0)
    assert hand.limits.max_deg == (85.0, 60.0, 90.0, 90.0, 70.0, 90.0, 45.0)
    assert hand.limits.vlim_deg_s == (50.0, 80.0, 100.0, 100.0, 100.0, 30.0, 100.0)
    hand.limits = hand.limits.__class__()  # an attempt to loosen them again is ignored
    assert hand.limits.max_deg[1] == 60.0


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(targets=st.lists(st.floats(-120, 120), min_size=7, max_size=7),
       velocity=st.floats(0.5, 150), current=st.floats(0, 1.5), inside=st.integers(0, 3))
def test_random_commands_never_put_an_out_of_limit_value_on_the_bus(rig, targets, velocity, current, inside):
    _, _, hand = rig
    targets, velocity = np.array(targets), np.full(7, velocity)
    if inside:  # mostly values pushed onto or inside the limits, so that many moves are sent
        targets = np.clip(targets, hand.limits.min_deg, hand.limits.max_deg)
        velocity = np.minimum(velocity, hand.limits.vlim_deg_s)
    try:
        hand.move(targets, velocity_deg_s=velocity)
    except HandLimitError:
        pass
    try:
        hand.set_current_limits(current)
    except HandLimitError:
        pass


def test_every_recorded_command_was_within_the_limits(rig):
    emu, recorder, hand = rig
    lines = [line for line in sent_lines(recorder) if line.strip()]
    lo, hi, vlim = np.array(TIGHT.p_min), np.array(TIGHT.p_max), np.minimum(TIGHT.vlim, sdh2.VLIM_DEG_S)
    checked = {"p": 0, "v": 0, "ilim": 0}
    for line in lines:
        name, axis, text = parse_command(line)
        assert axis is None, f"a single-axis write {line!r} reached the bus"
        if text is None:
            continue
        values = np.array([parse_number(v) for v in text.split(",")])
        assert values.shape == (7,), f"{line!r} does not write all seven axes"
        if name == "p":
            assert np.all(values >= lo) and np.all(values <= hi), line
        elif name == "v":
            assert np.all(values > 0) and np.all(values <= vlim), line
        elif name in ("ilim", "igrip", "ihold"):
            assert np.all(values >= 0) and np.all(values <= sdh2.MAX_CURRENT_A), line
        elif name == "power":
            assert set(values) <= {0.0, 1.0}
        else:
            raise AssertionError(f"an unexpected write {line!r}")
        if name in checked:
            checked[name] += 1
    assert checked["p"] > 5 and checked["v"] > 1 and checked["ilim"] > 1  # the test saw real traffic
    assert emu.sdh.violations == []
