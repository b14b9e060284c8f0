"""The abstract Hand: limits are checked before a backend sees a command; errors power off."""

import numpy as np
import pytest

from harness import sdh2
from harness.errors import HandLimitError
from harness.hand import Hand, HandLimits
from harness.spec import SensorSpec


class RecordingHand(Hand):
    """A backend that records what reaches it."""

    backend = "recording"

    def __init__(self):
        super().__init__(SensorSpec())
        self.sent = []
        self.powered = True
        self.angles = np.zeros(7)

    def _read_angles(self):
        return self.angles

    def _move(self, targets, velocity):
        self.sent.append(("move", targets.copy(), velocity.copy()))
        self.angles = targets

    def _read_tactile_values(self):
        from harness.pads import PADS
        return [np.zeros((p.rows, p.cols), np.uint16) for p in PADS], 0.0

    def _power(self, on):
        self.sent.append(("power", on))
        self.powered = on

    def _set_currents(self, currents):
        self.sent.append(("currents", currents.copy()))


@pytest.mark.parametrize("axis, value", [(0, -1.0), (0, 90.5), (1, 91.0), (6, -120.0)])
def test_targets_outside_the_joint_limits_never_reach_the_backend(axis, value):
    hand = RecordingHand()
    target = np.zeros(7)
    target[axis] = value
    with pytest.raises(HandLimitError, match=f"axis {axis}"):
        hand.move(target)
    assert hand.sent == []


def test_nan_or_short_targets_are_refused():
    hand = RecordingHand()
    for bad in (np.full(7, np.nan), np.zeros(6)):
        with pytest.raises(HandLimitError):
            hand.move(bad)
    assert hand.sent == []


def test_velocities_over_vlim_and_currents_over_the_limit_are_refused():
    hand = RecordingHand()
    with pytest.raises(HandLimitError, match="velocity"):
        hand.move(np.zeros(7), velocity_deg_s=sdh2.VLIM_DEG_S + 1)
    with pytest.raises(HandLimitError, match="current"):
        hand.set_current_limits(1.5)
    with pytest.raises(HandLimitError):
        hand.set_velocity(-1.0)
    assert hand.sent == []
    hand.set_current_limits(0.5)
    assert hand.sent[0][0] == "currents"


def test_a_controller_reported_vlim_tightens_the_check():
    hand = RecordingHand()
    hand.limits = HandLimits(vlim_deg_s=(10.0,) * 7)
    with pytest.raises(HandLimitError):
        hand.move(np.ones(7), velocity_deg_s=20.0)


def test_an_error_inside_the_block_powers_the_hand_off():
    hand = RecordingHand()
    with pytest.raises(RuntimeError):
        with hand:
            hand.move(np.ones(7))
            raise RuntimeError("boom")
    assert hand.sent[-1] == ("power", False) and not hand.powered


def test_hand_time_counts_moves_at_their_limits_and_frames_at_the_sensor_rate():
    from harness.hand import move_time_s

    hand = RecordingHand()
    hand.move(np.array([40.0, 0, 0, 0, 0, 0, 0]), velocity_deg_s=20.0)
    hand.read_tactile()
    # axis 0 accelerates at 5000 deg/s^2: 40 deg at 20 deg/s takes 40/20 + 20/5000 s
    assert hand.clock.hand_s == pytest.approx(40.0 / 20.0 + 20.0 / 5000.0 + 1.0 / 30.0)
    # a short move never reaches its velocity: a triangle, 2 sqrt(d / a)
    assert move_time_s(np.zeros(7), np.array([0, 1.0, 0, 0, 0, 0, 0]), np.full(7, 40.0)) == pytest.approx(0.1)
