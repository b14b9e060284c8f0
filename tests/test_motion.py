"""The SDH2's velocity profile (``harness.motion``) and the simulated joints that follow it."""

import numpy as np
import pytest

from harness import sdh2
from harness.motion import MoveProfile, move_time_s
from harness.sim.hand import SimHand
from harness.spec import TrialSpec, build


def _sampled(profile: MoveProfile, dt: float = 1e-4):
    t = np.arange(0.0, profile.duration_s + 5 * dt, dt)
    q = np.array([profile.at(x)[0] for x in t])
    qd = np.array([profile.at(x)[1] for x in t])
    return t, q, qd


@pytest.mark.parametrize("distance", [0.3, 1.0, 4.0, 30.0])
def test_each_axis_stays_within_its_velocity_and_acceleration_and_ends_on_target(distance):
    start = np.zeros(sdh2.N_AXES)
    target = start + distance * np.array([1, -1, 1, 0, 0.5, -1, 1])
    v = np.full(sdh2.N_AXES, 40.0)
    profile = MoveProfile.plan(start, target, v)
    t, q, qd = _sampled(profile)
    assert np.abs(qd).max() <= 40.0 + 1e-9
    measured_v = np.diff(q, axis=0) / np.diff(t)[:, None]
    assert np.abs(measured_v).max() <= 40.0 + 1e-6
    accel = np.abs(np.diff(qd, axis=0) / np.diff(t)[:, None])
    assert np.all(accel.max(axis=0) <= sdh2.ALIM_DEG_S2 * (1 + 1e-6))
    np.testing.assert_allclose(q[-1], target, atol=1e-9)
    np.testing.assert_allclose(profile.at(profile.duration_s)[0], target, atol=1e-9)


def test_the_move_time_is_the_slowest_axis_trapezoid_or_triangle():
    # 1 deg on a proximal axis (400 deg/s^2) never reaches 40 deg/s: a triangle of 2 sqrt(d/a)
    assert move_time_s(np.zeros(7), np.array([0, 1.0, 0, 0, 0, 0, 0]), np.full(7, 40.0)) == pytest.approx(0.1)
    # 40 deg at 20 deg/s: cruise, d/v + v/a
    assert move_time_s(np.zeros(7), np.array([0, 40.0, 0, 0, 0, 0, 0]), np.full(7, 20.0)) == \
        pytest.approx(40.0 / 20.0 + 20.0 / 400.0)
    assert move_time_s(np.zeros(7), np.zeros(7), np.full(7, 40.0)) == 0.0


def test_simulated_joints_turn_no_faster_than_commanded_and_take_the_hand_s_time():
    spec = TrialSpec()
    with SimHand(spec, seed=1) as hand:
        start = hand.joint_angles()
        target = start.copy()
        target[1], target[2] = -30.0, 40.0
        t0 = hand.time_s()
        hand.move(target, 40.0)
        elapsed = hand.time_s() - t0
        expected = move_time_s(start, target, np.full(7, 40.0))
        assert hand.max_joint_speed_deg_s <= 1.01 * 40.0
        assert hand.max_joint_speed_deg_s > 0.9 * 40.0  # it did cruise
        assert expected <= elapsed <= expected + 0.1  # then the joints come to rest
        np.testing.assert_allclose(hand.joint_angles()[[1, 2]], target[[1, 2]], atol=0.3)


@pytest.mark.parametrize("timestep_s", [1 / 120, 1 / 180, 1 / 240])
def test_the_servo_never_overshoots_the_commanded_speed_whatever_the_substep(timestep_s):
    # Bullet's position motor, catching up its lag after the knuckle's 5,000 deg/s^2 ramp, ran
    # 42.2 deg/s for 40 at 1/180 s and 42.3 at 1/120 before the servo's speed was capped.
    spec = build(TrialSpec, {"sim": {"timestep_s": timestep_s}})
    with SimHand(spec, seed=1) as hand:
        target = hand.joint_angles()
        target[0], target[1], target[2] = 30.0, -30.0, 40.0
        hand.move(target, 40.0)
        assert 0.9 * 40.0 < hand.max_joint_speed_deg_s <= 1.01 * 40.0
        np.testing.assert_allclose(hand.joint_angles()[[0, 1, 2]], target[[0, 1, 2]], atol=0.3)


def test_a_trial_reports_its_simulated_time_beside_the_hand_model():
    from harness.recognition.models import find_builtin
    from harness.trial import run_trial, summary

    spec = build(TrialSpec, {"manipulation": {"cycles": 1}})
    with SimHand(spec, seed=2) as hand:
        record = run_trial(hand, find_builtin("cylinder"), spec, 2)
    out = summary(record)
    assert out["status"] == "ok"
    assert out["sim_s"] == out["hand_s"] > 0
    assert abs(out["sim_s"] - out["hand_model_s"]) <= 0.1 * out["hand_model_s"]
    assert out["commanded_velocity_deg_s"] == 40.0
    assert out["max_joint_speed_deg_s"] <= 1.01 * out["commanded_velocity_deg_s"]
    times = [s.hand_s for s in record.steps]
    assert times == sorted(times) and times[-1] - times[0] > 0
