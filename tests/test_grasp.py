"""Algorithm 1, lines 1-5, on every Table II object in the simulator."""

import numpy as np
import pytest

from harness.grasp import run_grasp
from harness.hand import GRASP_AXES


@pytest.mark.parametrize("name", ["cylinder", "ellipse", "object-1"])
@pytest.mark.parametrize("seed", [1, 2])
def test_the_grasp_ends_on_both_distal_pads_near_the_desired_force(models, spec, name, seed):
    from harness.sim.hand import SimHand

    with SimHand(spec, seed=seed) as hand:
        result = run_grasp(hand, models[name], spec)
        f_d = spec.grasp.force_desired_n
        assert result.contacts.force_n == pytest.approx(f_d, rel=0.25)
        assert result.contacts.force_n >= f_d
        assert result.frame.distal(0).in_contact and result.frame.distal(2).in_contact
        assert result.contacts.p1.pad.name == "finger0_distal" and result.contacts.p2.pad.name == "finger2_distal"
        # the contacts face each other across the object
        assert result.contacts.p1.point[0] < result.contacts.p2.point[0]
        assert result.angles_deg[0] == pytest.approx(90.0, abs=0.5)


def test_the_grasp_closes_by_delta_theta_per_step_keeping_the_tip_angle(models, spec):
    from harness.sim.hand import SimHand

    with SimHand(spec, seed=1) as hand:
        start = hand.prepare_two_finger_grasp(spec.grasp)
        hand.present_object(models["ellipse"])
        hand.close_until(spec.grasp)
        moved = hand._last_target - np.array([90.0, *spec.grasp.preshape_deg(), -90.0, 0.0, *spec.grasp.preshape_deg()])
        dt = spec.grasp.delta_theta_deg
        for proximal, distal in ((1, 2), (5, 6)):
            steps = moved[proximal] / dt
            assert steps == pytest.approx(round(steps)) and steps > 0
            assert moved[distal] == pytest.approx(spec.grasp.distal_ratio * moved[proximal])
        assert np.all(moved[[0, 3, 4]] == 0) and len(GRASP_AXES) == 4
        assert start[0] == pytest.approx(90.0, abs=0.5)


def test_the_grasp_holds_the_object_once_the_experimenter_lets_go(models, spec):
    from harness.sim.hand import SimHand

    with SimHand(spec, seed=3) as hand:
        run_grasp(hand, models["object-1"], spec)
        placed = hand.object_pose()
        hand.let_go()
        held = hand.object_pose()
        assert abs(held.z - placed.z) < 0.001 and not hand.object_dropped()
        assert hand.contact_points().force_n == pytest.approx(spec.grasp.force_desired_n, rel=0.25)


def test_no_object_means_no_grasp(spec):
    from harness.errors import GraspError
    from harness.sim.hand import SimHand

    with SimHand(spec, seed=1) as hand:
        hand.prepare_two_finger_grasp(spec.grasp)
        with pytest.raises(GraspError):
            hand.close_until(spec.grasp)
