"""The SDH2 model: written from the facts sheet, loadable by a plain URDF parser and by PyBullet."""

import math

import numpy as np
import pytest
import yourdfpy

from harness import kinematics, sdh2
from harness.sim.urdf_model import SIM_URDF_PATH, TIP_SPHERES_Y, URDF_PATH, render_urdf

FACT_LIMITS_DEG = {  # shared/sdh2-facts.md, axes table
    "sdh_knuckle_joint": (0, 90), "sdh_finger_22_joint": (-90, 90), "sdh_finger_23_joint": (-90, 90),
    "sdh_thumb_2_joint": (-90, 90), "sdh_thumb_3_joint": (-90, 90), "sdh_finger_12_joint": (-90, 90),
    "sdh_finger_13_joint": (-90, 90),
}


@pytest.fixture(scope="module")
def urdf():
    return yourdfpy.URDF.load(str(URDF_PATH), build_scene_graph=True, load_meshes=False)


def test_committed_urdf_is_what_the_generator_writes():
    assert URDF_PATH.read_text() == render_urdf(), "run python -m harness.sim.urdf_model"
    assert SIM_URDF_PATH.read_text() == render_urdf(capsules=True), "run python -m harness.sim.urdf_model"


def test_the_pybullet_variant_differs_only_in_the_distal_collision_columns():
    plain, sim = render_urdf().splitlines(), render_urdf(capsules=True).splitlines()
    assert [line for line in plain if "capsule" in line] == []
    assert sum("<capsule" in line for line in sim) == 3 * len(TIP_SPHERES_Y)  # the columns of each distal link
    assert [line for line in plain if "<visual" in line or "<inertia" in line] == \
        [line for line in sim if "<visual" in line or "<inertia" in line]


def test_seven_axes_in_sdh_order_with_the_fact_limits(urdf):
    actuated = [j.name for j in urdf.robot.joints if j.type == "revolute" and j.mimic is None]
    assert sorted(actuated) == sorted(sdh2.URDF_JOINTS)
    for name, (lo, hi) in FACT_LIMITS_DEG.items():
        joint = urdf.joint_map[name]
        assert math.degrees(joint.limit.lower) == pytest.approx(lo, abs=1e-4)
        assert math.degrees(joint.limit.upper) == pytest.approx(hi, abs=1e-4)
    velocities = [math.degrees(urdf.joint_map[n].limit.velocity) for n in sdh2.URDF_JOINTS]
    assert velocities == pytest.approx(list(sdh2.VLIM_DEG_S))


def test_finger_21_mimics_the_knuckle_turning_the_other_way(urdf):
    mimic = urdf.joint_map["sdh_finger_21_joint"]
    assert mimic.mimic.joint == "sdh_knuckle_joint"
    assert list(mimic.axis) == [0, 0, -1] and list(urdf.joint_map["sdh_knuckle_joint"].axis) == [0, 0, 1]


def test_masses_are_the_facts_and_inertias_are_physical(urdf):
    masses = {link.name: link.inertial.mass for link in urdf.robot.links if link.inertial is not None}
    assert masses["sdh_palm_link"] == pytest.approx(sdh2.MASS_PALM)
    for stem in ("sdh_finger_1", "sdh_finger_2", "sdh_thumb_"):
        assert masses[f"{stem}2_link"] == pytest.approx(sdh2.MASS_PROXIMAL)
        assert masses[f"{stem}3_link"] == pytest.approx(sdh2.MASS_DISTAL)
    for link in urdf.robot.links:
        if link.inertial is None or link.inertial.mass == 0:
            continue
        moments = np.linalg.eigvalsh(link.inertial.inertia)
        assert np.all(moments > 0), link.name
        a, b, c = moments
        assert a + b >= c * (1 - 1e-9), f"{link.name}: moments violate the triangle inequality"
        # not a placeholder: the radius of gyration is that of a hand-sized part (5..60 mm)
        assert 0.005 < math.sqrt(moments.max() / link.inertial.mass) < 0.06, link.name


@pytest.mark.parametrize("tip, base", [("sdh_finger_13_tip_link", sdh2.KNUCKLE_XYZ),
                                       ("sdh_finger_23_tip_link", sdh2.FINGER21_XYZ),
                                       ("sdh_thumb_3_tip_link", sdh2.THUMB1_XYZ)])
def test_every_fingertip_is_0_246_m_above_the_palm_at_zero(urdf, tip, base):
    urdf.update_cfg(np.zeros(len(urdf.actuated_joint_names)))
    position = urdf.get_transform(tip, "sdh_palm_link")[:3, 3]
    assert position == pytest.approx([base[0], base[1], 0.246], abs=1e-9)


def test_pybullet_loads_the_model_and_agrees_with_the_kinematics():
    from harness.sim.world import World
    from harness.spec import SensorSpec, SimSpec
    import pybullet as pb

    world = World(SimSpec(), SensorSpec())
    try:
        rng = np.random.default_rng(3)
        for _ in range(5):
            q = rng.uniform(sdh2.MIN_DEG, sdh2.MAX_DEG)
            world.reset_joints(q)
            tips = kinematics.fingertip_positions(q)
            for i, name in enumerate(("sdh_finger_23_tip_link", "sdh_thumb_3_tip_link", "sdh_finger_13_tip_link")):
                state = pb.getLinkState(world.hand, world.link_index[name], computeForwardKinematics=1,
                                        physicsClientId=world.client)
                assert np.array(state[4]) == pytest.approx(tips[i], abs=1e-6)
    finally:
        world.close()
