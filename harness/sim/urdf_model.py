"""Writes ``urdf/sdh2.urdf`` from the facts in ``harness.sdh2``.

The URDF is committed (any URDF tool can read it); this module is how it was made, so that the
model and the pad geometry cannot drift apart: a test renders it again and compares.
Run ``python -m harness.sim.urdf_model`` after changing a constant.

Collision shapes are primitives: a cylinder palm, boxes for the finger links and a cylinder for
the rounded fingertip, whose surfaces are exactly where ``harness.pads`` puts the sensor cells.
Inertias are those of the same solids at uniform density with the facts sheet's masses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from harness import sdh2

URDF_PATH = Path(__file__).resolve().parents[2] / "urdf" / "sdh2.urdf"
#: The variant PyBullet loads: the same model, the distal pad's columns as capsules
#: (``_distal_collision``), a shape plain URDF parsers such as yourdfpy do not know.
SIM_URDF_PATH = URDF_PATH.with_name("sdh2_pybullet.urdf")
#: Across-finger positions (m) of the distal pad's collision columns.
TIP_SPHERES_Y = (-0.010, 0.0, 0.010)


@dataclass(frozen=True)
class Solid:
    """A primitive with its placement along the link's z axis; ``kind`` is 'box' or 'cylinder'."""

    kind: str
    size: tuple[float, ...]  # box: (x, y, z); cylinder: (radius, length)
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def volume(self) -> float:
        if self.kind == "box":
            return self.size[0] * self.size[1] * self.size[2]
        return math.pi * self.size[0] ** 2 * self.size[1]

    def inertia_about_own_centre(self, mass: float) -> tuple[float, float, float]:
        """Principal moments in the link's axes (a cylinder may be turned to lie along y)."""
        if self.kind == "box":
            x, y, z = self.size
            return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)
        r, h = self.size
        across, along = mass * (3 * r * r + h * h) / 12, mass * r * r / 2
        if self.rpy[0] != 0.0:  # turned about x: its axis lies along y
            return (across, along, across)
        return (across, across, along)

    def geometry_xml(self) -> str:
        if self.kind == "sphere":
            return '<sphere radius="{:.6g}"/>'.format(*self.size)
        if self.kind == "capsule":
            return '<capsule radius="{:.6g}" length="{:.6g}"/>'.format(*self.size)
        if self.kind == "box":
            return '<box size="{:.6g} {:.6g} {:.6g}"/>'.format(*self.size)
        return '<cylinder radius="{:.6g}" length="{:.6g}"/>'.format(*self.size)


def composite_inertia(solids: list[Solid], mass: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Centre of mass and diagonal inertia of solids sharing one density (parallel-axis theorem).

    The solids here are all symmetric about the link's x-z and y-z planes, so the products of
    inertia vanish and the diagonal is the full tensor.
    """
    total = sum(s.volume for s in solids)
    masses = [mass * s.volume / total for s in solids]
    com = tuple(sum(m * s.xyz[k] for m, s in zip(masses, solids)) / mass for k in range(3))
    moments = [0.0, 0.0, 0.0]
    for m, s in zip(masses, solids):
        own = s.inertia_about_own_centre(m)
        d = [s.xyz[k] - com[k] for k in range(3)]
        moments[0] += own[0] + m * (d[1] ** 2 + d[2] ** 2)
        moments[1] += own[1] + m * (d[0] ** 2 + d[2] ** 2)
        moments[2] += own[2] + m * (d[0] ** 2 + d[1] ** 2)
    return com, tuple(moments)


def _fmt(values) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def _link(name: str, solids: list[Solid], mass: float, colour: str, com=None,
          collision: list[Solid] | None = None) -> str:
    """A link whose inertia is that of its solids; ``com`` overrides a measured centre of mass.

    The solids are its visual shapes and, unless ``collision`` names others, its collision shapes.
    """
    centre, (ixx, iyy, izz) = composite_inertia(solids, mass)
    com = centre if com is None else com
    shapes = []
    for group, tag in ((solids, "visual"), (solids if collision is None else collision, "collision")):
        for s in group:
            origin = f'<origin xyz="{_fmt(s.xyz)}" rpy="{_fmt(s.rpy)}"/>'
            material = f'<material name="{colour}"/>' if tag == "visual" else ""
            shapes.append(f"    <{tag}>{origin}<geometry>{s.geometry_xml()}</geometry>{material}</{tag}>")
    inertial = (
        f'    <inertial><origin xyz="{_fmt(com)}" rpy="0 0 0"/><mass value="{mass:.6g}"/>'
        f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/></inertial>'
    )
    return "\n".join([f'  <link name="{name}">', inertial, *shapes, "  </link>"])


def _frame(name: str) -> str:
    """A massless frame (the fingertip frames). The zero inertial is explicit because PyBullet
    gives a link without one a mass of 1 kg."""
    return (f'  <link name="{name}"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0"/>'
            '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>')


def _joint(name, kind, parent, child, xyz, rpy=(0, 0, 0), axis=None, limit=None, mimic=None) -> str:
    lines = [f'  <joint name="{name}" type="{kind}">', f'    <parent link="{parent}"/>', f'    <child link="{child}"/>',
             f'    <origin xyz="{_fmt(xyz)}" rpy="{_fmt(rpy)}"/>']
    if axis is not None:
        lines.append(f'    <axis xyz="{_fmt(axis)}"/>')
    if limit is not None:
        lower, upper, effort, velocity = limit
        lines.append(f'    <limit lower="{lower:.9g}" upper="{upper:.9g}" effort="{effort:.6g}" velocity="{velocity:.9g}"/>')
        lines.append('    <dynamics damping="0.02" friction="0.0"/>')
    if mimic is not None:
        lines.append(f'    <mimic joint="{mimic}" multiplier="1" offset="0"/>')
    lines.append("  </joint>")
    return "\n".join(lines)


def _distal_collision(capsules: bool = False) -> list[Solid]:
    """The distal pad as three columns across the finger: each a cylinder along the link (the
    flat part) ending in a sphere on the tip axis (the rounded tip).

    In the finger plane the outline is the pad's exactly: the flat face at the half thickness,
    then the tip's arc. Why not a box and a cylinder: a prism lying across them is a line
    contact, for which Bullet's manifold holds anywhere from 1 to 4 points, each a spring of the
    contact stiffness, so the pad's stiffness would jump as points come and go. Across the
    finger the columns are curved, so a prism meets each column at one point. So a prism across
    the pad meets three springs. Five columns (2.5 mm apart) cost twice the physics time of three
    and located contacts no better (``harness bench --only sensing``: 0.175 against 0.182 mm
    median); a prism lies on the columns' crests, 10 mm apart, whatever the dip between them.

    With ``capsules`` (what PyBullet loads) each column is one capsule of the same outline. A
    cylinder and its sphere are two shapes to Bullet: an object near the end of the flat part
    touched the cylinder's rim and the sphere at once, 3-6 mm apart, and the engine's contact
    sat up to 1.3 mm from where the object touched the pad (``harness.sim.sensing``). A capsule
    gives one contact point where the surfaces meet. Capsules are not in the URDF standard, so
    the published model (``URDF_PATH``) keeps the cylinder and sphere.
    """
    flat = sdh2.L2 - sdh2.TIP_RADIUS
    r = sdh2.TIP_RADIUS
    if capsules:
        return [Solid("capsule", (r, flat), (0.0, y, flat / 2)) for y in TIP_SPHERES_Y]
    return [Solid("cylinder", (r, flat), (0.0, y, flat / 2)) for y in TIP_SPHERES_Y] + [
        Solid("sphere", (r,), (0.0, y, flat)) for y in TIP_SPHERES_Y]


def _finger_solids() -> tuple[list[Solid], list[Solid]]:
    t, w = sdh2.HALF_THICKNESS, sdh2.FINGER_WIDTH
    proximal = [Solid("box", (2 * t, w, sdh2.L1), (0.0, 0.0, sdh2.L1 / 2))]
    flat = sdh2.L2 - sdh2.TIP_RADIUS
    distal = [
        Solid("box", (2 * t, w, flat), (0.0, 0.0, flat / 2)),
        Solid("cylinder", (sdh2.TIP_RADIUS, w), (0.0, 0.0, flat), (math.pi / 2, 0.0, 0.0)),
    ]
    return proximal, distal


def _limit(axis: int, effort: float) -> tuple[float, float, float, float]:
    return (math.radians(sdh2.MIN_DEG[axis]), math.radians(sdh2.MAX_DEG[axis]), effort,
            math.radians(sdh2.VLIM_DEG_S[axis]))


def _chain(prefix: str, parent: str, base_xyz, base_rpy, base_joint, base_axis, axes, base_kind="revolute",
           mimic=None, capsules: bool = False) -> list[str]:
    """Base link (knuckle or fixed thumb base), proximal, distal and tip frame of one finger.

    ROS names them ``<prefix>1_link`` .. ``<prefix>3_tip_link`` (``sdh_finger_11_link``, ``sdh_thumb_2_joint``).
    """
    proximal, distal = _finger_solids()
    knuckle = [Solid("cylinder", (0.012, sdh2.KNUCKLE_TO_PROXIMAL), (0.0, 0.0, sdh2.KNUCKLE_TO_PROXIMAL / 2))]
    base_limit = _limit(0, sdh2.TORQUE_KNUCKLE) if base_kind == "revolute" else None
    prox_axis, dist_axis = axes
    return [
        _link(f"{prefix}1_link", knuckle, sdh2.MASS_KNUCKLE, "grey"),
        _joint(base_joint, base_kind, parent, f"{prefix}1_link", base_xyz, base_rpy,
               base_axis if base_kind == "revolute" else None, base_limit, mimic),
        _link(f"{prefix}2_link", proximal, sdh2.MASS_PROXIMAL, "dark"),
        _joint(f"{prefix}2_joint", "revolute", f"{prefix}1_link", f"{prefix}2_link", (0, 0, sdh2.KNUCKLE_TO_PROXIMAL),
               axis=(0, 1, 0), limit=_limit(prox_axis, sdh2.TORQUE_PROXIMAL)),
        _link(f"{prefix}3_link", distal, sdh2.MASS_DISTAL, "dark", collision=_distal_collision(capsules)),
        _joint(f"{prefix}3_joint", "revolute", f"{prefix}2_link", f"{prefix}3_link", (0, 0, sdh2.L1),
               axis=(0, 1, 0), limit=_limit(dist_axis, sdh2.TORQUE_DISTAL)),
        _frame(f"{prefix}3_tip_link"),
        _joint(f"{prefix}3_tip_joint", "fixed", f"{prefix}3_link", f"{prefix}3_tip_link", (0, 0, sdh2.L2)),
    ]


def render_urdf(capsules: bool = False) -> str:
    """The SDH2 model as URDF text (ROS joint and link names, SDH limits); ``capsules`` for the
    variant PyBullet loads."""
    palm_h = sdh2.KNUCKLE_XYZ[2]
    palm = [Solid("cylinder", (0.048, palm_h), (0.0, 0.0, palm_h / 2))]
    palm_link = _link("sdh_palm_link", palm, sdh2.MASS_PALM, "grey", com=(0.0, 0.0, sdh2.PALM_COM_Z))
    parts = [
        '<?xml version="1.0"?>',
        "<!-- Schunk SDH2, generated by harness/sim/urdf_model.py from harness/sdh2.py; do not edit by hand. -->",
        '<robot name="sdh2">',
        '  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>',
        '  <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>',
        palm_link,
        *_chain("sdh_finger_1", "sdh_palm_link", sdh2.KNUCKLE_XYZ, (0, 0, math.pi), "sdh_knuckle_joint", (0, 0, 1), (5, 6),
                capsules=capsules),
        *_chain("sdh_finger_2", "sdh_palm_link", sdh2.FINGER21_XYZ, (0, 0, math.pi), "sdh_finger_21_joint", (0, 0, -1),
                (1, 2), mimic="sdh_knuckle_joint", capsules=capsules),
        *_chain("sdh_thumb_", "sdh_palm_link", sdh2.THUMB1_XYZ, (0, 0, 0), "sdh_thumb_1_joint", None, (3, 4), base_kind="fixed",
                capsules=capsules),
        "</robot>",
        "",
    ]
    return "\n".join(parts)


def main() -> None:
    for path, capsules in ((URDF_PATH, False), (SIM_URDF_PATH, True)):
        path.write_text(render_urdf(capsules))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
