"""One conformance suite for ``Hand``: the simulator, and the real backend against the emulator.

Like python-can's back-to-back tests on the virtual bus, every test runs on each backend:
``sim`` (``SimHand``), ``real`` (``RealHand`` over python-can's virtual bus and the DSACON32m
protocol on TCP) and ``real-tcp`` (the joint controller's ASCII over TCP through pyserial).
"""

import numpy as np
import pytest

from harness import sdh2
from harness.errors import HandLimitError
from harness.grasp import run_grasp
from harness.pads import PADS
from harness.recognition.models import find_builtin
from harness.spec import TrialSpec

BACKENDS = ["sim", "real", "real-tcp"]


def open_backend(name: str, spec: TrialSpec, seed: int):
    if name == "sim":
        from harness.sim.hand import SimHand

        return SimHand.open(spec, seed)
    from harness.real.backend import RealHand

    options = {"emulate_transport": "tcp"} if name == "real-tcp" else {}
    return RealHand.open(spec, seed, emulate=True, **options)


def powered(hand) -> bool:
    """Whether the (simulated) controllers are powered, read behind the backend's back."""
    return hand.world.powered if hand.backend == "sim" else hand.emulator.powered


@pytest.fixture(params=BACKENDS)
def hand(request):
    h = open_backend(request.param, TrialSpec(), seed=2)
    yield h
    h.close()


def test_the_backend_registers_by_name():
    from harness import backends
    from harness.real.backend import RealHand

    assert backends.load("real") is RealHand and RealHand.backend == "real"


def test_after_a_move_the_angles_are_the_targets(hand):
    target = np.array([30.0, 10.0, -10.0, -20.0, 5.0, -20.0, 15.0])
    reached = hand.move(target, velocity_deg_s=60.0)
    assert np.allclose(reached, target, atol=0.1)
    assert np.allclose(hand.joint_angles(), target, atol=0.1)


def test_limits_are_refused_and_nothing_moves(hand):
    start = hand.joint_angles()
    bad_targets = [np.array([95.0, 0, 0, 0, 0, 0, 0]), np.array([0, -91.0, 0, 0, 0, 0, 0]), np.full(7, np.nan)]
    for target in bad_targets:
        with pytest.raises(HandLimitError):
            hand.move(target)
    with pytest.raises(HandLimitError, match="velocity"):
        hand.move(np.zeros(7), velocity_deg_s=sdh2.VLIM_DEG_S + 5)
    with pytest.raises(HandLimitError, match="current"):
        hand.set_current_limits(1.5)
    hand.set_current_limits(0.5)
    assert np.allclose(hand.joint_angles(), start, atol=1e-6)


def test_a_tactile_frame_has_six_pads_of_the_right_shapes(hand):
    frame = hand.read_tactile()
    values = frame.values()
    assert len(values) == 6 and [v.shape for v in values] == [(p.rows, p.cols) for p in PADS]
    assert all(v.dtype == np.uint16 for v in values)
    assert all(not np.any(v[~p.live_mask]) for v, p in zip(values, PADS))
    assert isinstance(frame.time_s, float) and not any(p.in_contact for p in frame.pads)


def test_the_grasp_on_the_cylinder_reaches_the_desired_force(hand):
    spec = TrialSpec()
    result = run_grasp(hand, find_builtin("cylinder"), spec)
    assert result.contacts.force_n >= spec.grasp.force_desired_n
    assert result.frame.distal(0).in_contact and result.frame.distal(2).in_contact
    hand.let_go()
    assert hand.contact_points().force_n == pytest.approx(spec.grasp.force_desired_n, rel=0.3)


def test_an_exception_in_the_block_powers_the_controllers_off(hand):
    with pytest.raises(RuntimeError, match="boom"):
        with hand:
            hand.move(np.array([10.0, 0, 0, 0, 0, 0, 0]))
            assert powered(hand)
            raise RuntimeError("boom")
    assert not powered(hand)


def test_the_emulated_trial_is_the_simulated_trial_bit_for_bit():
    """The wire loses nothing and the emulator adds nothing: same seed, same grasp, same values."""
    spec, model = TrialSpec(), find_builtin("cylinder")
    results = {}
    for name in ("sim", "real"):
        with open_backend(name, spec, seed=3) as h:
            results[name] = run_grasp(h, model, spec)
    sim, real = results["sim"], results["real"]
    assert real.steps == sim.steps
    assert all(np.array_equal(a, b) for a, b in zip(real.frame.values(), sim.frame.values()))
    assert np.allclose(real.angles_deg, sim.angles_deg, atol=0.001)
