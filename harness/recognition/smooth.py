"""``smooth``: the whole trial's pose track and contour in one batch least-squares estimate.

The ``pose`` method maps each contact through the rolling estimator's pose, which integrates
step increments and so drifts; eqs. 9-16 chain the points step to step and drift too. Here the
trial is one problem, as tactile SLAM treats pushing (Yu et al., IROS 2015, iSAM; Suresh et al.,
"Tactile SLAM", ICRA 2021): the object's planar pose at every step and its two touched contour
portions are the unknowns, and every measurement of every step is a residual. The trial sweeps
the same stretch of boundary back and forth, so every revisit of a stretch ties poses steps
apart together (the loop closures that dead reckoning lacks).

Unknowns (millimetres and radians inside, metres out):
* pose_i = (X_i, theta_i), the object frame's origin and rotation in the grasp frame, every step;
* each finger's contour portion, an ``ArcCurve`` (knots every ``knot_mm`` along the surface).

Residuals, each divided by its sigma (the noise model):
* contact on the contour: R(theta_i) gamma_k(a_ki) + X_i - s_ki, split along the pad (sigma
  ``along_mm``: the tactile centroid's error is mostly along the pad) and across it
  (``across_mm``); a_ki is the contact's arc on the object, the cumulated arc it moved on its pad;
* rolling, the normal and no slip: R(theta_i) gamma_k'(a_ki) = t_ki, the pad's unit tangent.
  Across: the contour's normal is the pad's, opposite (``tangent_rad``); along: the contour's arc
  moves 1:1 with the pad's (``slip``);
* smoothness: the third difference of each curve's knots (a change of curvature, ``bend_mm``),
  so circles and straight stretches cost nothing;
* motion: each step's pose change against the rolling estimator's (``step_mm``, ``step_rad``),
  a weak prior that only matters where the contacts say little;
* the frame (Fig. 3), as two stiff residuals: theta_0 = 0, and the origin is the point of the
  object finger 1 touched at step 0, gamma_1(a_10) = 0. Why not simply fix X_0 = P1_0 as
  measured: moving the curve by delta and every X_i by -R(theta_i) delta changes no other
  residual, so step 0's one noisy contact would place the whole contour (a 0.1 mm offset of
  every point for 0.1 mm of noise there). Tied to the curve, the frame uses every step.
  The points are returned as the other methods give them, seen from the measured P1_0.
A robust loss (soft L1) keeps a bad frame from pulling the track. It starts from the ``pose``
method's track and points, uses no ground truth, and is deterministic (an exact sparse Jacobian;
Levenberg-Marquardt with a sparse direct solve, ``harness.recognition.sparse_lm``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix

from harness.recognition import sparse_lm
from harness.recognition.arc_curve import ArcCurve
from harness.recognition.paper import object_frame, turn
from harness.recognition.reconstruct import Reconstruction, TrialSteps

MM = 1000.0
#: The frame's two residuals (rad, mm): stiff, so the frame is the paper's to ~1e-6.
FRAME_SIGMA = 1e-6


@dataclass(frozen=True)
class SmoothSpec:
    """The noise model and the problem's resolution (sigmas in mm, rad, or relative)."""

    knot_mm: float = 1.0
    along_mm: float = 0.1
    across_mm: float = 0.15
    tangent_rad: float = 0.06
    slip: float = 0.1
    bend_mm: float = 0.02
    step_mm: float = 0.3
    step_rad: float = 0.01
    loss_scale: float = 2.0  # soft L1 turns linear beyond this many sigmas
    max_iterations: int = 30


@dataclass(frozen=True)
class _Problem:
    """The fixed parts: measurements in mm, each finger's curve layout and its spline weights at
    the step's arcs (fixed, since the arcs are measured)."""

    s: tuple[np.ndarray, np.ndarray]  # (n, 2) contacts, mm, grasp frame
    t: tuple[np.ndarray, np.ndarray]  # (n, 2) pad tangents, grasp frame
    arcs: tuple[np.ndarray, np.ndarray]  # (n,) mm
    curves: tuple[ArcCurve, ArcCurve]
    local: tuple  # per finger: ArcCurve.local(arcs) -> (cols, point weights, tangent weights)
    odometry: np.ndarray  # (n - 1, 3) the rolling estimator's pose increments
    origin: tuple  # ArcCurve.local at finger 1's arc at step 0: where the frame's origin is
    spec: SmoothSpec

    @property
    def n(self) -> int:
        return len(self.arcs[0])

    def offsets(self) -> tuple[int, int]:
        """The first column of each curve's knots (after the poses)."""
        m = 3 * self.n
        return m, m + 2 * self.curves[0].knots

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unknowns -> poses (n, 3), knots of curve 1 and 2 (k, 2)."""
        a, b = self.offsets()
        return x[:a].reshape(-1, 3), x[a:b].reshape(-1, 2), x[b:].reshape(-1, 2)


def smooth(steps: TrialSteps, spec: SmoothSpec = SmoothSpec()) -> Reconstruction:
    problem = _problem(steps, spec)
    fit = sparse_lm.solve(lambda x: _residuals(x, problem), lambda x: _jacobian(x, problem),
                          _initial(problem, steps), spec.loss_scale, spec.max_iterations)
    poses, q1, q2 = problem.split(fit.x)
    seen_from_p1 = poses[0, :2] - problem.s[0][0]  # the estimated origin, from the measured P1_0
    f1 = _on_curve(problem.local[0], q1)[0] + seen_from_p1
    f2 = _on_curve(problem.local[1], q2)[0] + seen_from_p1
    track = np.column_stack([poses[:, :2] / MM, poses[:, 2]])
    return Reconstruction("smooth", f1 / MM, f2 / MM, problem.arcs[0] / MM, problem.arcs[1] / MM, pose=track)


def _problem(steps: TrialSteps, spec: SmoothSpec) -> _Problem:
    arcs = (np.cumsum(steps.l1) * MM, np.cumsum(steps.l2) * MM)
    curves = tuple(ArcCurve.covering(a, spec.knot_mm) for a in arcs)
    track = np.column_stack([steps.origin * MM, steps.alpha])
    return _Problem(s=(steps.s1 * MM, steps.s2 * MM), t=(turn(steps.n1, 1), turn(steps.n2, -1)), arcs=arcs,
                    curves=curves, local=tuple(c.local(a) for c, a in zip(curves, arcs)),
                    odometry=np.diff(track, axis=0), origin=curves[0].local(arcs[0][:1]), spec=spec)


def _initial(problem: _Problem, steps: TrialSteps) -> np.ndarray:
    """The ``pose`` method's track, and each curve fitted to the points it maps (linear LSQ)."""
    track = np.column_stack([steps.origin * MM, steps.alpha])
    knots = []
    for k, s in enumerate(problem.s):
        points = object_frame(s - steps.origin * MM, steps.alpha)
        b, _ = problem.curves[k].basis(problem.arcs[k])
        smooth_rows = problem.curves[k].third_differences() * (problem.spec.across_mm / problem.spec.bend_mm)
        a = np.vstack([b, smooth_rows])
        rhs = np.vstack([points, np.zeros((len(smooth_rows), 2))])
        knots.append(np.linalg.lstsq(a, rhs, rcond=None)[0])
    return np.concatenate([track.ravel(), knots[0].ravel(), knots[1].ravel()])


def _on_curve(local, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each step's point and tangent on a curve (n, 2 each)."""
    cols, weights, slopes = local
    near = knots[cols]  # (n, 4, 2)
    return (weights[..., None] * near).sum(1), (slopes[..., None] * near).sum(1)


def _rotate(c: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], -1)


def _contact_terms(problem: _Problem, k: int, poses: np.ndarray, knots: np.ndarray):
    """Finger k's four residual rows per step (along, across, normal, slip), with, per row kind,
    the derivative by (X_x, X_z, theta) and the object-frame vector that the point or tangent
    weights multiply for the knots' derivative."""
    spec = problem.spec
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    point, tangent = _on_curve(problem.local[k], knots)
    world_p, world_t = _rotate(c, s, point), _rotate(c, s, tangent)
    t = problem.t[k]
    across = turn(t, 1)  # cross(t, v) = across . v
    miss = world_p + poses[:, :2] - problem.s[k]
    kinds = ((miss, t, spec.along_mm, True, 0.0), (miss, across, spec.across_mm, True, 0.0),
             (world_t, across, spec.tangent_rad, False, 0.0), (world_t, t, spec.slip, False, 1.0))
    terms = []
    for vector, direction, sigma, on_point, target in kinds:
        value = (vector * direction).sum(-1) - target
        lever = turn(world_p if on_point else world_t, 1)  # d(R v)/d theta = R v turned +90 deg
        d_origin = direction if on_point else np.zeros_like(direction)
        d_pose = np.column_stack([d_origin, (lever * direction).sum(-1)]) / sigma
        terms.append((value / sigma, d_pose, object_frame(direction, poses[:, 2]) / sigma, on_point))
    return terms


def _residuals(x: np.ndarray, problem: _Problem) -> np.ndarray:
    poses, *knots = problem.split(x)
    out = []
    for k in range(2):
        out += [value for value, *_ in _contact_terms(problem, k, poses, knots[k])]
        out.append((problem.curves[k].third_differences() @ knots[k]).ravel() / problem.spec.bend_mm)
    motion = np.diff(poses, axis=0) - problem.odometry
    out += [motion[:, :2].ravel() / problem.spec.step_mm, motion[:, 2] / problem.spec.step_rad]
    origin = _on_curve(problem.origin, knots[0])[0][0]
    out.append(np.array([poses[0, 2], *origin]) / FRAME_SIGMA)
    return np.concatenate(out)


def _jacobian(x: np.ndarray, problem: _Problem):
    """The residuals' exact Jacobian, sparse, in ``_residuals``' row order."""
    spec = problem.spec
    n = problem.n
    poses, *knots = problem.split(x)
    rows, cols, vals = [], [], []
    row = 0
    steps = np.arange(n)
    for k, offset in enumerate(problem.offsets()):
        knot_cols, weights, slopes = problem.local[k]
        for _, d_pose, vector, uses_point in _contact_terms(problem, k, poses, knots[k]):
            r = row + steps
            for a in range(3):
                rows.append(r), cols.append(3 * steps + a), vals.append(d_pose[:, a])
            coef = weights if uses_point else slopes
            for axis in range(2):
                rows.append(np.repeat(r, 4)), cols.append((offset + 2 * knot_cols + axis).ravel())
                vals.append((coef * vector[:, axis, None]).ravel())
            row += n
        diffs = problem.curves[k].third_differences() / spec.bend_mm
        dr, dc = np.nonzero(diffs)
        for axis in range(2):
            rows.append(row + 2 * dr + axis), cols.append(offset + 2 * dc + axis), vals.append(diffs[dr, dc])
        row += 2 * len(diffs)
    for width, first, sigma in ((2, 0, spec.step_mm), (1, 2, spec.step_rad)):
        for a in range(width):
            r = row + np.arange(n - 1) * width + a
            rows.append(r), cols.append(3 * np.arange(1, n) + first + a), vals.append(np.full(n - 1, 1.0 / sigma))
            rows.append(r), cols.append(3 * np.arange(n - 1) + first + a), vals.append(np.full(n - 1, -1.0 / sigma))
        row += (n - 1) * width
    knot_cols, weights, _ = problem.origin
    rows.append(np.array([row])), cols.append(np.array([2])), vals.append(np.array([1.0 / FRAME_SIGMA]))
    for axis in range(2):
        rows.append(np.full(4, row + 1 + axis)), cols.append(problem.offsets()[0] + 2 * knot_cols[0] + axis)
        vals.append(weights[0] / FRAME_SIGMA)
    row += 3
    shape = (row, len(x))
    return coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=shape).tocsr()
