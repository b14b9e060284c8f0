"""Issue 10: a grasp that fits the object as presented, contact kept or re-established, coverage."""

from types import SimpleNamespace

import numpy as np
import pytest

from harness import sdh2
from harness.coverage import MAX_GAP_MM, contour_coverage
from harness.errors import ObjectError
from harness.grasp import run_grasp
from harness.recognition.models import model_from_spec
from harness.recognition.shapes import build_shape
from harness.sim.placement import (MAX_LOPSIDED_DEG, RETRY_TURNS_DEG, cradle_phi_deg, opening_mm,
                                   plan_placement, plan_presented)
from harness.spec import PlacementSpec, TrialSpec
from harness.trial import CCW, Controller, TrialRecord

from test_trial import _contacts


def _preshape(spec: TrialSpec) -> np.ndarray:
    proximal, distal = spec.grasp.preshape_deg()
    return np.array([90.0, proximal, distal, -90.0, 0.0, proximal, distal])


def _cylinder(r: float):
    return model_from_spec({"name": f"cyl{r:g}", "kind": "cylinder", "params": {"r": r}})


@pytest.mark.parametrize("r", [8.0, 68.0])
def test_a_small_and_a_large_cylinder_are_grasped_from_the_same_preshape(spec, r):
    from harness.sim.hand import SimHand

    with SimHand(spec, seed=1) as hand:
        result = run_grasp(hand, _cylinder(r), spec)
        assert result.contacts.force_n >= spec.grasp.force_desired_n
        assert result.contacts.force_n < 1.5 * spec.grasp.force_desired_n
        assert result.contacts.p1.pad.name == "finger0_distal" and result.contacts.p2.pad.name == "finger2_distal"
        # the fingertips' gap at first contact is the object's width, whatever its size
        gap = result.contacts.p2.point[0] - result.contacts.p1.point[0]
        assert gap * 1000.0 == pytest.approx(2 * r, abs=6.0)


def test_the_grasp_closes_fast_until_a_pad_touches_then_by_delta_theta(spec):
    from harness.sim.hand import SimHand

    with SimHand(spec, seed=2) as hand:
        hand.prepare_two_finger_grasp(spec.grasp)
        hand.present_object(_cylinder(20.0))
        moves = []
        original = hand.move
        hand.move = lambda target, *a: moves.append(np.array(target)) or original(target, *a)
        hand.close_until(spec.grasp)
    steps = np.abs(np.diff(np.array(moves)[:, 1]))
    fast, fine = spec.grasp.fast_delta_theta_deg, spec.grasp.delta_theta_deg
    assert steps[0] == pytest.approx(fast) and steps[-1] in (pytest.approx(fine), 0.0)
    assert np.count_nonzero(np.isclose(steps, fast)) > 10  # most of the long way from wide open
    assert set(np.round(steps, 6)) <= {0.0, fine, fast}


def test_a_cradle_is_as_steep_as_its_contacts_are_uneven():
    gamma = np.radians(PlacementSpec().cradle_deg)
    d0, d2 = np.array([-np.cos(gamma), -np.sin(gamma)]), np.array([np.cos(gamma), -np.sin(gamma)])
    level = cradle_phi_deg(np.array([-0.04, 0.0]), np.array([0.04, 0.0]), d0, d2)
    assert level == pytest.approx(PlacementSpec().cradle_deg)
    uneven = cradle_phi_deg(np.array([-0.04, -0.02]), np.array([0.04, 0.0]), d0, d2)
    assert uneven == pytest.approx(PlacementSpec().cradle_deg + np.degrees(np.arctan2(0.02, 0.08)))


def test_an_uneven_contour_is_turned_until_the_fingertips_would_hold_it():
    """A public-mesh section presented at seed 2's 12.8 deg: its cradle points sit at different
    heights (32 deg off the line between them) and it fell after the let-go; the experimenter
    turns it until both contacts are within MAX_CRADLE_PHI_DEG."""
    from pathlib import Path

    from harness.recognition.contour_file import model_from_file

    model = model_from_file(Path(__file__).resolve().parents[1] / "objects_db" / "zoo" / "contours" / "mesh-651.csv")
    points, theta = model.contour.points / 1000.0, np.radians(12.79)
    with pytest.raises(ObjectError, match="would not hold"):
        plan_placement(points, theta, _preshape(TrialSpec()), PlacementSpec())
    placement = plan_presented(points, theta, _preshape(TrialSpec()), PlacementSpec())
    assert placement.pose.theta != theta


def test_too_large_says_the_object_width_and_the_hands_range():
    spec = TrialSpec()
    contour, _ = build_shape("cylinder", {"r": 80.0})
    with pytest.raises(ObjectError) as error:
        plan_placement(contour.points / 1000.0, 0.0, _preshape(spec), PlacementSpec())
    message = str(error.value)
    assert "160 mm wide" in message and f"10-{opening_mm(_preshape(spec)):.0f} mm" in message
    assert 140.0 <= opening_mm(_preshape(spec)) <= 160.0


@pytest.mark.parametrize("kind, params", [("cylinder", {"r": 68.0}), ("rounded-rect", {"w": 70, "h": 50, "r": 5}),
                                          ("rounded-rect", {"w": 38, "h": 38, "r": 1})])
def test_objects_the_hand_can_hold_fit_at_every_presented_tilt(kind, params):
    spec = TrialSpec()
    contour, _ = build_shape(kind, params)
    for tilt in np.radians(np.linspace(-15, 15, 13)):
        placement = plan_presented(contour.points / 1000.0, float(tilt), _preshape(spec), PlacementSpec())
        touch = placement.touch_deg
        assert abs(touch[1] - touch[5]) <= MAX_LOPSIDED_DEG  # held near the middle, not off to one side
        assert abs(placement.pose.theta - tilt) <= np.radians(max(RETRY_TURNS_DEG)) + 1e-9


def test_a_lost_contact_is_re_established_by_closing_that_finger(spec):
    from harness.sim.hand import SimHand

    with SimHand(spec, seed=1) as hand:
        run_grasp(hand, _cylinder(30.0), spec)  # the experimenter still holds the object
        target = hand.last_target
        target[sdh2.FINGER0.proximal_axis] -= 3.0  # finger 0 opens away from the object
        target[sdh2.FINGER0.distal_axis] += 3.0
        hand.move(target)
        assert hand.contact_points().p1 is None
        record = TrialRecord("cyl30", "sim", 1, spec, "")
        controller = Controller(hand, spec, record)
        controller.step(0)
        assert record.regrasps == [(0, 0)] and record.reversals == [(0, "contact")]
        assert controller.direction == -CCW and record.status == "running"
        contacts = hand.contact_points()
        assert contacts.complete and contacts.p1.force_n >= 0.5 * spec.grasp.force_desired_n


def _controller_after_a_move(spec: TrialSpec) -> Controller:
    record = TrialRecord("x", "sim", 0, spec, "")
    record.steps.append(SimpleNamespace(event="move", direction=CCW))
    return Controller(None, spec, record)


def test_a_fading_contact_or_a_force_spike_ends_the_direction():
    spec = TrialSpec()
    controller = _controller_after_a_move(spec)
    q = np.array([90.0, -27.0, 50.0, -90.0, 0.0, -27.0, 50.0])
    assert controller.pad_warning(_contacts(q, 3.0)) == ""
    assert controller.pad_warning(_contacts(q, 0.5)) == "weak"
    assert controller.pad_warning(_contacts(q, 12.0)) == "spike"
    controller.direction = -CCW  # just reversed: the move back is allowed
    assert controller.pad_warning(_contacts(q, 0.5)) == ""


def _steps_on_circle(arc_deg: np.ndarray, r_mm: float, pose=(0.0, 0.0, 0.0)):
    """Steps whose finger-0 contact runs over ``arc_deg`` of a circle and finger 2 stays put."""
    x, z, theta = pose
    c, s = np.cos(theta), np.sin(theta)

    def world(angle):
        p = r_mm / 1000.0 * np.array([np.cos(angle), np.sin(angle)])
        return np.array([c * p[0] - s * p[1] + x, s * p[0] + c * p[1] + z])

    return [SimpleNamespace(true_pose=pose, s1=world(np.radians(a)), s2=world(0.0)) for a in arc_deg]


def test_coverage_is_the_share_of_the_perimeter_the_contacts_rolled_over():
    contour, _ = build_shape("cylinder", {"r": 10.0})
    quarter = _steps_on_circle(np.linspace(90.0, 180.0, 46), 10.0)
    assert contour_coverage(quarter, contour.points) == pytest.approx(0.25, abs=0.01)
    moved = _steps_on_circle(np.linspace(90.0, 180.0, 46), 10.0, pose=(0.02, 0.1, 0.7))
    assert contour_coverage(moved, contour.points) == pytest.approx(0.25, abs=0.01)
    # jumps longer than MAX_GAP_MM (here 2 pi 10 / 8 = 7.9 mm) were not rolled over
    assert 2 * np.pi * 10.0 / 8 > MAX_GAP_MM
    jumps = _steps_on_circle(np.arange(0.0, 360.0, 45.0), 10.0)
    assert contour_coverage(jumps, contour.points) == pytest.approx(0.0, abs=1e-9)
    assert contour_coverage([SimpleNamespace(true_pose=None, s1=None, s2=None)], contour.points) is None


def test_delta_alpha_adapts_to_the_object_size_within_its_bounds():
    from harness.spec import ManipulationSpec
    from harness.trial import step_angle

    fixed = ManipulationSpec()
    assert np.degrees(step_angle(fixed, 0.016)) == pytest.approx(1.0)
    adaptive = ManipulationSpec(step_arc_mm=0.7)
    assert np.degrees(step_angle(adaptive, 0.080)) == pytest.approx(1.0, rel=0.01)  # Table III at r = 40 mm
    assert np.degrees(step_angle(adaptive, 0.136)) == pytest.approx(0.59, abs=0.01)
    assert np.degrees(step_angle(adaptive, 0.016)) == pytest.approx(adaptive.delta_alpha_max_deg)
    assert np.degrees(step_angle(adaptive, 0.500)) == pytest.approx(adaptive.delta_alpha_min_deg)


def _uneven_contacts(q_deg, force_n, rows):
    """A ContactPair with finger 0's contact at ``rows[0]`` and finger 2's at ``rows[1]``."""
    from harness import kinematics
    from harness.hand import ContactPair, _finger_contact
    from harness.pads import PADS
    from harness.spec import SensorSpec
    from harness.tactile import summarise

    values = [np.zeros((p.rows, p.cols), np.uint16) for p in PADS]
    counts = int(round(force_n * SensorSpec().counts_per_newton))
    for index, row in zip((1, 5), rows):
        values[index][row, 2] = values[index][row, 3] = counts // 2
    frame = summarise(values, SensorSpec(), kinematics.pad_link_poses(q_deg), 0.0)
    return ContactPair(_finger_contact(frame, 0), _finger_contact(frame, 2))


def test_outside_the_friction_cone_only_the_step_back_towards_it_is_taken():
    from dataclasses import replace

    spec = TrialSpec()
    spec = replace(spec, manipulation=replace(spec.manipulation, mu=0.05))  # a 2.9 deg cone
    q = np.array([90.0, -27.0, 50.0, -90.0, 0.0, -27.0, 50.0])
    contacts = _uneven_contacts(q, 3.0, (2, 10))  # the contacts far apart along the pads
    outcomes = {}
    for direction in (CCW, -CCW):
        controller = Controller(None, spec, TrialRecord("x", "sim", 0, spec, ""))
        controller.direction = direction
        target, reason = controller.plan(contacts, q)
        outcomes[direction] = "move" if target is not None else reason
    assert sorted(outcomes.values()) == ["friction", "move"]


def test_the_objects_weight_ends_a_direction_the_weightless_check_lets_through():
    """Contacts on rows 5 and 7 of the two pads: both ways pass the paper's (weightless) check,
    and with the simulated objects' 1.96 N the way that lowers one contact further warns (mesh
    sections fell there: their contacts 15-24 deg apart in height, the lower one slipping). The
    second warning in a row ends the direction; a clean step between two warnings does not."""
    from dataclasses import replace

    from harness.trial import WEIGHT_WARNING

    q = np.array([90.0, -27.0, 50.0, -90.0, 0.0, -27.0, 50.0])
    contacts = _uneven_contacts(q, 3.0, (5, 7))
    outcomes = {}
    for weight in (0.0, 1.96):
        spec = TrialSpec()
        spec = replace(spec, manipulation=replace(spec.manipulation, weight_n=weight))
        for direction in (CCW, -CCW):
            controller = Controller(None, spec, TrialRecord("x", "sim", 0, spec, ""))
            controller.direction = direction
            target, reason = controller.plan(contacts, q)
            assert target is not None
            outcomes[weight, direction] = reason or "move"
    assert [outcomes[0.0, d] for d in (CCW, -CCW)] == ["move", "move"]
    assert [outcomes[1.96, d] for d in (CCW, -CCW)] == [WEIGHT_WARNING, "move"]
    controller = Controller(None, spec, TrialRecord("x", "sim", 0, spec, ""))
    step = np.zeros(7)
    verdicts = [controller.weigh(step, r)[1] for r in (WEIGHT_WARNING, "", WEIGHT_WARNING, WEIGHT_WARNING)]
    assert verdicts == ["", "", "", "weight"]


def test_when_the_other_way_is_blocked_a_direction_goes_on_into_its_edge_margin():
    """Finger 0's contact on the last row, heading for the tip: past the edge margin, so ccw
    ends, and cw leaves the friction cone. Right after cw ended, the hand goes on ccw into the
    margin's last half instead of being stuck; with a margin whose half the contact is past
    already, it stays stuck."""
    from dataclasses import replace

    from harness.trial import EDGE_MARGIN_SHARE, TREND_MOVES_MIN

    q = np.array([90.0, -27.0, 50.0, -90.0, 0.0, -27.0, 50.0])
    contacts = _uneven_contacts(q, 3.0, (12, 10))
    hi = contacts.p1.pad.layout.u_range[1]
    outcomes = []
    for margin_mm in (2.5, 6.0):
        spec = TrialSpec()
        spec = replace(spec, manipulation=replace(spec.manipulation, edge_margin_m=margin_mm / 1000.0))
        assert hi - contacts.p1.u < spec.manipulation.edge_margin_m
        controller = Controller(None, spec, TrialRecord("x", "sim", 0, spec, ""))
        controller.trend[0][CCW].extend([0.001] * TREND_MOVES_MIN)
        assert controller.plan(contacts, q) == (None, "edge")
        controller.direction = -CCW
        assert controller.plan(contacts, q)[1] == "friction"
        controller.direction = CCW
        controller.record.reversals.append((0, "friction"))
        controller.stuck = 1
        target, reason = controller.into_edge_margin(contacts, q, "edge")
        assert controller.direction == CCW and controller.record.reversals == [(0, "friction")]
        outcomes.append((hi - contacts.p1.u > EDGE_MARGIN_SHARE * spec.manipulation.edge_margin_m,
                         "move" if target is not None else reason))
    assert outcomes == [(True, "move"), (False, "edge")]
