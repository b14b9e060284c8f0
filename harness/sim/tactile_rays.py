"""Simulated DSA pads: one ray per live cell, all six pads in one ``rayTestBatch`` call.

Each ray runs along its cell's outward normal from ``ray_depth_in_m`` below the undeformed pad
surface to ``ray_depth_out_m`` above it, and is cast in the world's ray client, which holds only
the object's exact mesh. Where it hits, the object's signed penetration into the pad at that cell is
``s = depth_in - fraction * (depth_in + depth_out)``; the contact model of ``SensorSpec`` turns
penetrations and the pad's contact force into 12-bit values. Rays whose segment lies outside the
object's bounding box cannot hit it and are not cast, which changes no value and makes a frame
several times cheaper.

The pad's load is the normal force PyBullet's solver applies at the contact points that fall on
the pad's sensing area: between its outer cell edges, plus one pitch of skin beyond them. Soft contact (``contactStiffness``) gives
the penetration the rays measure, so indentation and force agree with what a compliant pad
would show.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from harness import sdh2
from harness.pads import PADS
from harness.sim.objects import HULL_MARGIN, SimObject
from harness.sim.world import World
from harness.spec import SensorSpec

#: URDF link carrying each pad, in matrix order.
PAD_LINKS = (
    sdh2.FINGER0.urdf_proximal_link, sdh2.FINGER0.urdf_distal_link,
    sdh2.THUMB_PROXIMAL_LINK, sdh2.THUMB_DISTAL_LINK,
    sdh2.FINGER2.urdf_proximal_link, sdh2.FINGER2.urdf_distal_link,
)


class RayTactile:
    """Reads all live cells of the six pads from a ``World`` with one ray cast."""

    def __init__(self, world: World, spec: SensorSpec, rng: np.random.Generator):
        self.world = world
        self.spec = spec
        self.rng = rng
        self.links = [world.link_index[name] for name in PAD_LINKS]
        self.pad_of_link = {link: i for i, link in enumerate(self.links)}
        self.points = np.concatenate([pad.cell_points for pad in PADS])
        self.normals = np.concatenate([pad.cell_normals for pad in PADS])
        counts = [pad.live_cells for pad in PADS]
        self.pad_of_ray = np.repeat(np.arange(len(PADS)), counts)
        self.texel = np.concatenate([pad.cell_rc[:, 0] * pad.cols + pad.cell_rc[:, 1] for pad in PADS])
        self.n_rays = len(self.points)
        self.dead = rng.random(self.n_rays) < spec.dead_cell_fraction
        self.rays_cast = 0  # of the last frame, for the benchmark
        # where each ray's value goes in one buffer holding all six matrices, and each matrix's slice
        offsets = np.cumsum([0] + [pad.rows * pad.cols for pad in PADS])
        self.slot = self.texel + offsets[:-1][self.pad_of_ray]
        self.matrix_slices = [(slice(a, b), (pad.rows, pad.cols)) for a, b, pad in zip(offsets[:-1], offsets[1:], PADS)]

    # -- geometry -----------------------------------------------------------------------------
    def ray_segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """World (palm) start and end points of every ray, plus link rotations and origins."""
        rotations, origins = self.world.link_poses(self.links)
        r = rotations[self.pad_of_ray]
        points = np.einsum("nij,nj->ni", r, self.points) + origins[self.pad_of_ray]
        normals = np.einsum("nij,nj->ni", r, self.normals)
        start = points - self.spec.ray_depth_in_m * normals
        end = points + self.spec.ray_depth_out_m * normals
        return start, end, rotations, origins

    def penetrations(self, obj: SimObject | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed penetration per ray (nan where the ray misses), and the link poses."""
        start, end, rotations, origins = self.ray_segments()
        depth = np.full(self.n_rays, np.nan)
        self.rays_cast = 0
        if obj is None:
            return depth, rotations, origins
        obj.sync_proxy()
        lo, hi = obj.aabb()
        lo, hi = lo - HULL_MARGIN, hi + HULL_MARGIN
        keep = np.all((np.minimum(start, end) <= hi) & (np.maximum(start, end) >= lo), axis=1)
        index = np.flatnonzero(keep)
        self.rays_cast = len(index)
        if len(index):
            hits = pb.rayTestBatch(start[index], end[index], numThreads=1, physicsClientId=self.world.ray_client)
            fraction = np.array([h[2] if h[0] == obj.proxy else np.nan for h in hits])
            span = self.spec.ray_depth_in_m + self.spec.ray_depth_out_m
            depth[index] = self.spec.ray_depth_in_m - fraction * span
        return depth, rotations, origins

    def pad_forces(self, obj: SimObject | None, rotations: np.ndarray, origins: np.ndarray) -> np.ndarray:
        """Normal force (N) on each pad's sensing area, from the solver's contact points."""
        forces = np.zeros(len(PADS))
        if obj is None:
            return forces
        contacts = [c for c in pb.getContactPoints(self.world.hand, obj.body, physicsClientId=self.world.client)
                    if c[9] > 0.0 and c[3] in self.pad_of_link]
        if not contacts:
            return forces
        pad_index = np.array([self.pad_of_link[c[3]] for c in contacts])
        position = np.array([c[5] for c in contacts])
        local = np.einsum("nji,nj->ni", rotations[pad_index], position - origins[pad_index])
        for i in np.unique(pad_index):
            mine = pad_index == i
            u = PADS[i].u_of(local[mine][:, [0, 2]])
            lo, hi = PADS[i].u_range
            on_pad = (u >= lo - PADS[i].pitch) & (u <= hi + PADS[i].pitch)
            forces[i] = sum(c[9] for c, keep in zip((c for c, m in zip(contacts, mine) if m), on_pad) if keep)
        return forces

    # -- the frame ----------------------------------------------------------------------------
    def read(self, obj: SimObject | None) -> list[np.ndarray]:
        """Value matrices (rows, cols) of the six pads, uint16, non-live cells 0."""
        depth, rotations, origins = self.penetrations(obj)
        forces = self.pad_forces(obj, rotations, origins)
        return self.values_from(depth, forces)

    def values_from(self, depth: np.ndarray, forces: np.ndarray) -> list[np.ndarray]:
        """The contact model: share each pad's force by the skin-spread penetration weights."""
        spec = self.spec
        hit = ~np.isnan(depth)
        weight = np.zeros(self.n_rays)
        weight[hit] = spec.spread_m * np.logaddexp(0.0, depth[hit] / spec.spread_m)
        totals = np.bincount(self.pad_of_ray, weights=weight, minlength=len(PADS))
        share = np.divide(weight, totals[self.pad_of_ray], out=np.zeros_like(weight), where=totals[self.pad_of_ray] > 0)
        counts = spec.counts_per_newton * forces[self.pad_of_ray] * share
        counts = counts + self.rng.normal(0.0, spec.noise_counts, self.n_rays) if spec.noise_counts > 0 else counts
        counts = np.clip(np.rint(counts), 0, spec.max_value)
        counts[(counts < spec.threshold_counts) | self.dead] = 0
        buffer = np.zeros(self.matrix_slices[-1][0].stop, dtype=np.uint16)
        buffer[self.slot] = counts
        return [buffer[cells].reshape(shape) for cells, shape in self.matrix_slices]
