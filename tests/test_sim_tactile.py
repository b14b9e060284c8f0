"""The ray-cast pads: which cells light, the force they report, the noise model, determinism."""

import numpy as np
import pybullet as pb
import pytest

from harness import sdh2
from harness.pads import PAD_BY_NAME, PADS
from harness.recognition.shapes import make_contour
from harness.sim.objects import PlanarPose, SimObject, prism_geometry
from harness.spec import SensorSpec, TrialSpec

PAD = PAD_BY_NAME["finger0_proximal"]
BOX_ALONG_MM, BOX_ACROSS_MM = 15.0, 30.0  # the box's face on the pad, and its depth away from it


def _press_box(hand, depth_mm: float, settle: int = 240):
    """Finger 0 straight; a static 15 x 30 mm box (100 mm long) sunk ``depth_mm`` into its proximal pad.

    The world steps without ``World.balance_contacts`` here: the box's face meets the proximal
    pad's box at two points of a third of the pad stiffness each (``SimSpec.points_per_contact``),
    softer than the pad, hence the millimetres.
    """
    q = np.array([90.0, 0.0, 0.0, -90.0, 0.0, 0.0, 0.0])
    hand.world.reset_joints(q)
    w, h = BOX_ACROSS_MM, BOX_ALONG_MM
    contour = make_contour(np.array([[0, 0], [w, 0], [w, h], [0, h]], float))
    geometry = prism_geometry(contour, 100.0, 0.2, 64)
    centre_z = sdh2.L1 / 2
    pose = PlanarPose(sdh2.HALF_THICKNESS + (w / 2 - depth_mm) / 1000.0, centre_z, 0.0)
    hand.object = SimObject(hand.world, geometry, pose, 0.0, 1.0)  # mass 0: fixed in place
    hand.world.step(settle)
    return centre_z


def _engine_force_on(hand, link_name: str) -> float:
    link = hand.world.link_index[link_name]
    contacts = pb.getContactPoints(hand.world.hand, hand.object.body, physicsClientId=hand.world.client)
    return sum(c[9] for c in contacts if c[3] == link)


@pytest.mark.parametrize("depth_mm", [3.5, 4.5, 5.5])
def test_a_flat_box_lights_the_cells_under_it_and_reports_the_contact_force(sim_hand, depth_mm):
    centre_z = _press_box(sim_hand, depth_mm)
    frame = sim_hand.read_tactile()
    reading = frame.pad("finger0_proximal")
    lit = {tuple(rc) for rc in np.argwhere(reading.values > 0)}
    row_z = PAD.cell_points[:, 2].reshape(PAD.rows, PAD.cols)[:, 0]
    half = BOX_ALONG_MM / 2000.0 - 0.001  # the hull's 1 mm rounded edge
    expected = {(r, c) for r in range(PAD.rows) for c in range(PAD.cols) if abs(row_z[r] - centre_z) < half}
    assert lit == expected
    engine = _engine_force_on(sim_hand, sdh2.FINGER0.urdf_proximal_link)
    assert engine > 0.2
    assert reading.force_n == pytest.approx(engine, rel=0.20)
    others = [r for r in frame.pads if r.name != "finger0_proximal"]
    assert all(r.force_n == 0.0 for r in others)


@pytest.mark.parametrize("depth_mm", [3.5, 4.5])
def test_balanced_contacts_give_the_pad_its_stiffness_whatever_the_point_count(sim_hand, depth_mm):
    """Bullet's soft contact is a spring per manifold point; the box's face makes two of them on
    the proximal pad, the default share assumes three. Balanced every substep, force over the
    engine's penetration is the pad's stiffness; unbalanced it is two thirds of it."""
    _press_box(sim_hand, depth_mm, settle=0)
    for _ in range(240):
        sim_hand.world.step(1)
        sim_hand.world.balance_contacts(sim_hand.object.body)
    link = sim_hand.world.link_index[sdh2.FINGER0.urdf_proximal_link]
    points = [c for c in pb.getContactPoints(sim_hand.world.hand, sim_hand.object.body,
                                             physicsClientId=sim_hand.world.client) if c[3] == link]
    assert len(points) != TrialSpec().sim.points_per_contact  # else the default share would pass
    penetration = np.mean([-c[8] for c in points])
    assert sum(c[9] for c in points) / penetration == pytest.approx(SensorSpec().stiffness_n_per_m, rel=0.05)


def test_the_box_centroid_is_under_the_box_and_its_normal_is_the_pad_normal(sim_hand):
    centre_z = _press_box(sim_hand, 4.0)
    reading = sim_hand.read_tactile().pad("finger0_proximal")
    assert reading.centroid_link[2] == pytest.approx(centre_z, abs=0.0005)
    assert reading.centroid_link[1] == pytest.approx(0.0, abs=0.0005)
    # in the hand (palm) frame the pad of finger 0 faces finger 2: +y of the palm at axis 0 = 90 deg
    # (the box presses the finger for the frame period, bending it by microradians)
    assert reading.normal_hand == pytest.approx([0.0, 1.0, 0.0], abs=1e-4)


def test_values_are_12_bit_and_sum_to_the_force_over_the_calibration(sim_hand):
    _press_box(sim_hand, 5.5)
    reading = sim_hand.read_tactile().pad("finger0_proximal")
    assert reading.values.dtype == np.uint16 and reading.values.max() <= 4095
    assert reading.force_n == pytest.approx(reading.values.sum() / sim_hand.sensor.counts_per_newton)


def test_the_same_seed_gives_the_same_frames_bit_for_bit(models):
    from harness.grasp import run_grasp
    from harness.sim.hand import SimHand

    def frames(seed):
        spec = TrialSpec()
        with SimHand(spec, seed=seed) as hand:
            run_grasp(hand, models["ellipse"], spec)
            hand.let_go()
            values = [np.concatenate([v.ravel() for v in hand.tactile.read(hand.object)]) for _ in range(3)]
            return np.stack(values), hand.object.world_pose()[0]

    a, pose_a = frames(7)
    b, pose_b = frames(7)
    c, pose_c = frames(8)
    assert np.array_equal(a, b) and np.array_equal(pose_a, pose_b)
    assert not np.array_equal(a, c)


def test_dead_cells_stay_dark_and_noise_follows_the_spec(spec):
    from harness.sim.hand import SimHand

    noisy = TrialSpec(sensor=SensorSpec(dead_cell_fraction=0.1, noise_counts=20.0, threshold_counts=0,
                                        counts_per_newton=3500.0))
    with SimHand(noisy, seed=3) as hand:
        _press_box(hand, 5.5)
        dead = hand.tactile.dead
        assert 0.05 < dead.mean() < 0.15
        flat = np.stack([_live_cells(hand.tactile.read(hand.object)) for _ in range(40)])
        assert np.all(flat[:, dead] == 0)
        lit = flat[:, ~dead].std(axis=0)
        pressed = flat[:, ~dead].mean(axis=0) > 100  # far from 0 and 4095, where values clip
        assert np.median(lit[pressed]) == pytest.approx(20.0, rel=0.3)


def _live_cells(values):
    """The live cells of all pads in ray order (the order of ``RayTactile.dead``)."""
    return np.concatenate([v[pad.live_mask] for v, pad in zip(values, PADS)])


def test_a_fresh_contact_query_agrees_with_the_solver_on_a_box_at_rest(sim_hand):
    """With nothing rolling there is nothing for the manifold to remember: the diagnostic truth
    of ``harness.sim.sensing --fresh-truth`` and the solver's agree on a box pressed into a pad."""
    from harness.kinematics import grasp_plane
    from harness.sim.contact_truth import fresh_contacts, true_contacts

    _press_box(sim_hand, 4.0)
    solver, fresh = true_contacts(sim_hand), fresh_contacts(sim_hand)
    assert set(solver) == set(fresh) == {(0, "proximal")}
    # in the grasp plane: across the finger the two pick different points of the line contact
    assert np.linalg.norm(grasp_plane(solver[0, "proximal"][0]) - grasp_plane(fresh[0, "proximal"][0])) < 5e-4
    assert fresh[0, "proximal"][1] > 0.0
