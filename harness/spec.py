"""Frozen specs: every number that shapes a trial, in values that can be stored and compared.

A trial's resolved spec is stored as JSON with its record, so a result can always be traced back
to the settings that made it. Specs are built from defaults, then a TOML file (``--config``), then
command-line flags; unknown keys and wrong types are refused with a ``ConfigError``.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping, TypeVar

import numpy as np

from harness.errors import ConfigError

S = TypeVar("S")


@dataclass(frozen=True)
class SensorSpec:
    """The tactile sensor model, honoured by the simulator and used to read the real pads.

    Contact model (simulator): a ray per cell gives the signed penetration ``s`` of the object
    into the undeformed pad surface. The elastic skin spreads load to neighbouring cells, so a
    cell's share of the pad's load is ``w = spread * softplus(s / spread)`` normalised over the
    pad; the pad's load is the normal force the physics engine's contact solver applies to that
    pad. A cell's value is ``counts_per_newton * load * w``, then noise, quantisation to 12 bits,
    the threshold and dead cells. A pad's summed value divided by ``counts_per_newton`` is its
    normal force in newtons, which is the calibration both backends use.
    """

    counts_per_newton: float = 350.0
    max_value: int = 4095
    noise_counts: float = 3.0
    dead_cell_fraction: float = 0.0
    threshold_counts: int = 12
    spread_m: float = 0.0004
    ray_depth_in_m: float = 0.006
    ray_depth_out_m: float = 0.0015
    #: Pad stiffness (N per m of indentation): estimates the indentation from the measured force,
    #: and sets the simulator's contact stiffness. A soft skin (1.9 mm at 3 N): one closing step
    #: (0.38 mm) then adds ~0.6 N, and rho = 1 mm changes the grip by ~0.8 N. The simulated distal
    #: pad measures 1,510-1,590 N/m (force over the engine's indentation, ``python -m
    #: harness.sim.sensing --calibrate``) in every 2 mm bin from the flat part's far end to the
    #: tip against curved shapes, so one number serves.
    stiffness_n_per_m: float = 1600.0
    frame_rate_hz: float = 30.0
    #: Locate a contact that reaches the distal pad's rounded tip by fitting this model's
    #: profile (``harness.pad_profile``) rather than a parabola's vertex; off: the vertex only.
    tip_profile_fit: bool = True
    #: The along-pad calibration of the distal pads: the contact estimate's bias (mm, estimate
    #: minus the engine's contact) against its arc coordinate (mm), subtracted after the vertex
    #: fit or the tip's profile fit (``harness.tactile.along_pad_row``). Built with ``python -m harness.sim.sensing
    #: --calibrate`` on shapes that are not the ones ``harness bench --only sensing`` judges.
    distal_u_bias: tuple[tuple[float, float], ...] = (
        (-27.0, 0.172), (-17.0, 0.077), (-15.0, 0.049), (-13.0, -0.08), (-11.0, -0.119), (-9.0, -0.038),
        (-7.0, 0.048), (-5.0, 0.163), (-3.0, 0.084), (-1.0, 0.154), (1.0, 0.101), (3.0, 0.046), (5.0, 0.015),
        (7.0, 0.031), (9.0, 0.036), (11.0, -0.212))

    def corrected_u(self, part: str, u_m: float) -> float:
        """The arc coordinate (m) with the pad's calibrated along-pad bias removed."""
        if part != "distal" or not self.distal_u_bias:
            return u_m
        knots = np.array(self.distal_u_bias)
        return u_m - float(np.interp(u_m * 1000.0, knots[:, 0], knots[:, 1])) / 1000.0

    def validate(self) -> None:
        _positive(self, "counts_per_newton", "spread_m", "ray_depth_in_m", "ray_depth_out_m",
                  "stiffness_n_per_m", "frame_rate_hz")
        _non_negative(self, "noise_counts", "threshold_counts")
        if not 0.0 <= self.dead_cell_fraction < 1.0:
            raise ConfigError.about("sensor.dead_cell_fraction", "must be in [0, 1)")
        if not 0 < self.max_value <= 4095:
            raise ConfigError.about("sensor.max_value", "must be in 1..4095 (12-bit cells)")
        if not MIN_FRAME_RATE_HZ <= self.frame_rate_hz <= MAX_FRAME_RATE_HZ:
            raise ConfigError.about("sensor.frame_rate_hz", f"must be within {MIN_FRAME_RATE_HZ:g}..{MAX_FRAME_RATE_HZ:g} Hz "
                                    "(the DSA pads give about 30)")
        _check_knots(self.distal_u_bias, "sensor.distal_u_bias")


#: The longest physics substep accepted (s): beyond it the pads' springs and the servos are
#: integrated too coarsely to hold an object.
MAX_TIMESTEP_S = 0.01
#: The shortest substep accepted (s): 55 times as many substeps as the default (a trial then
#: takes minutes); shorter only hangs a trial (at 1e-300 s the step count overflowed).
MIN_TIMESTEP_S = 1e-4
#: The tactile frame rates accepted (Hz): below one frame a second a trial waits minutes a move
#: (at 1e-300 Hz it hung), above 1 kHz more frames than substeps.
MIN_FRAME_RATE_HZ, MAX_FRAME_RATE_HZ = 1.0, 1000.0
#: The fewest hull points of a simulated prism: fewer is not a solid the simulator can build.
MIN_CONTOUR_POINTS = 8


@dataclass(frozen=True)
class SimSpec:
    """PyBullet settings; the values follow ``shared/sim-notes.md`` and our own measurements."""

    #: One physics substep. 1/180 s: against 1/240 a quarter fewer substeps a trial, as many
    #: zoo trials ok, and the zoo's recognition within two episodes either way over two pairs
    #: of seeds (docs/measurements.md, "Recognition on the shape zoo"); at 1/120 s the zoo's grasps dropped
    #: objects.
    timestep_s: float = 1.0 / 180.0
    solver_iterations: int = 100
    #: PyBullet's ``contactBreakingThreshold``: Bullet's "contact breaking and merging
    #: threshold", within which a new contact point replaces a cached one of the link's manifold
    #: and beyond which a cached point is dropped. At Bullet's 0.02 a contact rolling along a
    #: pad's flat part kept points that still pressed where it had been (2 mm of indentation on
    #: a 40 mm circle presses ~25 mm of pad): the solver's force stayed 1.5-2.9 mm behind where
    #: the object pressed, at the flat part's join with the tip (``harness.sim.sensing``; the
    #: pads' p95 error against the solver's points 1.87 mm). At 0.05 the solver's points agree
    #: with a fresh contact query, and from 0.05 to 1.0 that p95 is 0.73-0.80 mm (each with its
    #: own bias map); 0.05 is the smallest of them.
    contact_breaking_threshold: float = 0.05
    #: Physics steps after a move's profile has ended before the hand reports it done (then
    #: more until the joints are still): the servo closing its last error.
    settle_substeps: int = 0
    contact_damping: float = 20.0
    #: Bullet's soft contact is a spring per contact point. A prism lying across the distal pad
    #: touches each of its collision capsules (``urdf_model.TIP_SPHERES_Y``) at one point at
    #: first, so a link starts with the pad stiffness divided by this; from then on the world
    #: divides it by the points the link really has (``World.balance_contacts``).
    points_per_contact: int = 3
    friction: float = 1.0
    object_mass_kg: float = 0.2
    position_gain: float = 0.1
    gravity: float = 9.81
    #: Contour points of the simulated prism's hull (the ray target uses the exact contour). Not
    #: the facets' depth (0.09 mm at 48 points on a 40 mm circle) but their normals matter: a
    #: facet turns the contact on a 12 mm fingertip by up to half its angle, which moved the
    #: engine's contact point 0.6 mm (median) from the exact contour's at 48 points and 0.15 mm
    #: at 160 (``harness.sim.sensing``). On a pad's flat part the engine's contact hops from one
    #: facet to the next (1.6 mm apart on a 40 mm circle at 160 points): the sensing bench's p95
    #: against the engine was 0.63 mm at 160, 0.46 at 320 (the engine 0.54 and 0.34 mm p95 from
    #: the exact contour), for a trial's physics a fifth slower (docs/measurements.md).
    contour_points: int = 320

    def validate(self) -> None:
        _non_negative(self, "settle_substeps")
        _positive(self, "timestep_s", "solver_iterations", "object_mass_kg", "contact_breaking_threshold",
                  "position_gain", "contour_points", "points_per_contact")
        _non_negative(self, "contact_damping", "friction", "gravity")
        _at_most(self, solver_iterations=10_000, settle_substeps=10_000, contour_points=4096, points_per_contact=1000)
        if self.timestep_s < MIN_TIMESTEP_S:
            raise ConfigError.about("sim.timestep_s", f"must be at least {MIN_TIMESTEP_S:g} s (a trial at the default "
                                    "1/180 s already takes about 6,000 substeps)")
        if self.timestep_s > MAX_TIMESTEP_S:
            raise ConfigError.about("sim.timestep_s", f"must be at most {MAX_TIMESTEP_S} s (the grasp was "
                                    "measured up to 1/120 s, where the zoo's grasps already dropped objects)")
        if self.contour_points < MIN_CONTOUR_POINTS:
            raise ConfigError.about("sim.contour_points", f"must be at least {MIN_CONTOUR_POINTS} (a prism needs a hull)")


@dataclass(frozen=True)
class PlacementSpec:
    """How the simulated experimenter holds the object before the grasp (``harness.sim.placement``).

    Each fingertip meets the object ``cradle_deg`` below its widest point. The object's
    orientation in the grasp plane is ``orientation_deg`` plus a seeded uniform jitter of
    +-``orientation_jitter_deg``; its height is jittered by +-``height_jitter_mm``.
    """

    cradle_deg: float = 7.5
    orientation_deg: float = 0.0
    orientation_jitter_deg: float = 15.0
    height_jitter_mm: float = 1.0
    #: The experimenter holds the object (gravity on) until the grasp takes it, up to this force.
    hold_force_n: float = 20.0
    #: How long the grasp alone holds the object after the experimenter lets go, before the
    #: trial starts (s of simulated time, whatever the substep).
    settle_s: float = 1.0

    def validate(self) -> None:
        _non_negative(self, "orientation_jitter_deg", "height_jitter_mm", "settle_s", "hold_force_n")
        _at_most(self, settle_s=600.0)


@dataclass(frozen=True)
class GraspSpec:
    """Algorithm 1, lines 1-5: close both fingers by ``delta_theta_deg`` until F_i >= F^d.

    Table III's F^d = 20 uN is not a force the DSA pads can resolve (one count is ~3 mN); we use
    3 N, the middle of the 2.7-4 N range that held objects without slip in ``sim-notes.md``.
    """

    delta_theta_deg: float = 0.25
    #: Until its pad reads a contact a finger closes by this much a step (``Hand.close_until``):
    #: ~1.5 mm of fingertip travel, so the step that meets the object adds at most ~2.4 N on
    #: the 1.6 N/mm pads, below F^d, and the fine steps take over from there.
    fast_delta_theta_deg: float = 1.0
    force_desired_n: float = 3.0
    max_close_steps: int = 400
    #: The preshape: proximal joints of fingers 0 and 2 at ``open_deg``, distal links at
    #: ``tip_angle_deg`` from vertical. -60 deg is as wide as the hand opens with that tip angle
    #: (the distal joint at 82.5 deg of its 90): about 150 mm between the fingertips, so an
    #: object up to ~140 mm fits whatever its size. Closing keeps the tip angle (see
    #: ``distal_ratio``), so a cradle contact (7.5 deg below the object's widest point) lands on
    #: the tip at 30 deg, the middle of its four tactile rows, for any object.
    open_deg: float = -60.0
    tip_angle_deg: float = 22.5
    #: Distal-joint change per step in units of delta-theta. Every joint varies by delta-theta
    #: (Algorithm 1, line 3); with -1 the distal joint turns back as the proximal closes, so the
    #: fingertip moves towards the object without turning (0.38 mm a step instead of 0.9 mm):
    #: the contact lands where the tip was aimed and each step adds less than 25 % of F^d.
    distal_ratio: float = -1.0

    def validate(self) -> None:
        _positive(self, "delta_theta_deg", "fast_delta_theta_deg", "force_desired_n", "max_close_steps")
        _at_most(self, max_close_steps=100_000)
        if not -90.0 <= self.open_deg <= 0.0 or not -90.0 <= self.tip_angle_deg - self.open_deg <= 90.0:
            raise ConfigError("grasp.open_deg and grasp.tip_angle_deg must give a preshape within the joint limits")

    def preshape_deg(self) -> tuple[float, float]:
        """(proximal, distal) joint angles of the preshape."""
        return self.open_deg, self.tip_angle_deg - self.open_deg


ESTIMATORS = ("rolling", "paper")


@dataclass(frozen=True)
class ManipulationSpec:
    """Algorithm 1, lines 6-21, with Table III's values (delta-alpha^d 1 deg, rho 1 mm).

    F_min and F_max bracket F^d = 3 N wider than one rho step changes the grip (~0.8 N on our
    1.6 N/mm pads), so regulation settles instead of hunting. F_min was 2.0 N: a 50 x 30 mm box
    then slid out at 1.9-2.3 N, its 2 N weight carried by the grip's friction; at 2.4 it
    stays (2.5 also did, but F^d = 2.5 must stay configurable). ``mu`` is the friction
    coefficient the controller assumes for its friction check (the simulator's is 1.0; a
    controller should not rely on all of it: the object's weight pulls along the pads too).
    At 0.7 (35 deg) a 90 x 40 mm box squeezed out at phi = 33 deg; 0.65 holds it, and
    Table II's directions end at the pad edge or the workspace either way. ``estimator``
    chooses the alpha the trial reports: ``rolling`` (``harness.rolling``) or ``paper``
    (eq. 8); both are always recorded.
    """

    delta_alpha_deg: float = 1.0
    #: Adapt delta-alpha^d to the object's size (``harness.trial.step_angle``): the contacts move
    #: this far per step, within the two bounds; 0 keeps ``delta_alpha_deg`` for every object.
    step_arc_mm: float = 0.0
    delta_alpha_min_deg: float = 0.5
    delta_alpha_max_deg: float = 3.0
    rho_mm: float = 1.0
    force_min_n: float = 2.4
    force_max_n: float = 4.5
    mu: float = 0.65
    #: The object's weight (N) the friction check loads the contacts with, half each
    #: (``equations.loaded_friction_angles``); 0 is the paper's check. The default is the
    #: simulated objects' (0.2 kg, ``SimSpec.object_mass_kg``): the experimenter knows what the
    #: object weighs, as the controller knows mu. On the real hand set the object's, or a bound.
    weight_n: float = 1.96
    cycles: int = 3
    max_steps: int = 3000
    joint_margin_deg: float = 1.0
    #: A contact this close to the outer edge of its pad's cells ends the direction: beyond,
    #: the pad could no longer measure where it is well enough. Measured on Table II seeds 1-3
    #: with the balanced pad stiffness (``World.balance_contacts``), true span and median
    #: reconstruction RMS of the default method: one cell pitch (3.4 mm) 32-35 deg for the
    #: cylinder and object-1; 2.5 mm 38-58 deg and 0.112 mm; half a cell (1.7 mm) 52-58 deg but
    #: 0.214 mm, as the far contacts then reached the flat part of the pad, where the engine's
    #: contact was spread over several manifold points (``harness.sim.sensing``). Checked beyond
    #: Table II on the zoo and on issue 10's sizes and boxes (docs/measurements.md). Since the
    #: solver's contacts follow the object (``SimSpec.contact_breaking_threshold``) half a cell
    #: names more of the zoo but one model wrong, surely (docs/how-it-works.md): 2.5 mm stays.
    edge_margin_m: float = 0.0025
    #: A finger whose force falls below this after a move is losing its contact (rolling off a
    #: corner or a flat's end): the direction ends before the contact is gone.
    contact_min_n: float = 0.8
    #: F_i above this after a move is a spike (a corner digging in): the direction ends.
    force_spike_n: float = 9.0
    #: A finger that lost its contact anyway closes until F^d for up to this many steps
    #: (``Hand.reestablish``), at most ``max_regrasps`` times a trial.
    regrasp_steps: int = 60
    max_regrasps: int = 12
    estimator: str = "rolling"

    def validate(self) -> None:
        _positive(self, "delta_alpha_deg", "delta_alpha_min_deg", "delta_alpha_max_deg", "rho_mm", "force_min_n", "force_max_n", "mu", "cycles", "max_steps")
        _non_negative(self, "joint_margin_deg", "edge_margin_m", "contact_min_n", "max_regrasps", "step_arc_mm", "weight_n")
        if self.delta_alpha_min_deg > self.delta_alpha_max_deg:
            raise ConfigError("manipulation.delta_alpha_min_deg must not exceed delta_alpha_max_deg")
        _positive(self, "force_spike_n", "regrasp_steps")
        _at_most(self, cycles=10_000, max_steps=1_000_000)
        if self.force_min_n >= self.force_max_n:
            raise ConfigError.about("manipulation.force_min_n", "must be below manipulation.force_max_n")
        if self.estimator not in ESTIMATORS:
            raise ConfigError.about("manipulation.estimator", f"must be one of {', '.join(ESTIMATORS)}")


#: The resampling step of contours for matching (mm): finer runs out of memory, coarser loses the shape.
MIN_SPACING_MM, MAX_SPACING_MM = 0.01, 20.0


MATCHERS = ("probabilistic", "paper")
#: Bounds of the noise model's scales (``MatchSpec``): a normal scale of 0.01 deg already calls
#: every measured normal off by hundreds of scales, and unknown 100 scales off never wins.
MIN_SIGMA_NORMAL_DEG = 0.01
MAX_UNKNOWN_Z = 100.0


@dataclass(frozen=True)
class MatchSpec:
    """Recognition tolerances (``harness.recognition.match``); stored with every result."""

    spacing_mm: float = 1.0
    arc_window_mm: float = 4.0
    invariant_tol_mm: float = 2.0
    #: P2's chord from P1 must match |P1P2| this closely at the first, coarse stage.
    chord_tol_mm: float = 1.0
    point_tol_mm: float = 2.0
    r2_min: float = 0.5
    poly_degree: int = 4
    placements_per_model: int = 2
    shortlist_models: int = 10
    shortlist_margin_mm: float = 2.0
    flat_spread_mm: float = 0.3
    fit_sigma_mm: float = 1.0
    method: str = "smooth"
    #: Which matcher decides: ``probabilistic`` (posterior with unknown, ``harness.recognition.
    #: posterior``) or ``paper`` (the R^2 test and score above).
    matcher: str = "probabilistic"
    #: The probabilistic matcher. ``recognized`` needs this posterior (and the novelty test).
    confidence: float = 0.95
    #: Per-point scale: this floor (what all passes share) with the sensor's localisation and
    #: ``spread_weight`` x the spread of the passes in each bin (``uncertainty``). 0.35 since the
    #: solver's contacts follow the object (``SimSpec.contact_breaking_threshold``): the passes
    #: then agree more closely, and at 0.3 right answers of Table II at ``--noise high`` fell
    #: short of the confidence (78 of 88 named, against 81 at 0.35 and 82 at 0.4; the zoo at 3
    #: grasps 57, 59 and 60 of 88 named, 21, 22 and 20 of 22 unknowns rejected).
    sigma_floor_mm: float = 0.35
    spread_weight: float = 2.0
    #: The measured surface normals (``normals``): the floor of their per-bin angle scale (the
    #: passes' spread in a bin widens it), and their weight against the distances in the
    #: log-likelihood (0: positions only).
    sigma_normal_deg: float = 5.0
    normal_weight: float = 0.5
    #: Student-t degrees of freedom of the residuals (heavy tails: a few bad points are allowed).
    t_dof: float = 4.0
    #: Neighbouring 0.5 mm bins per independent observation (the errors are smooth): tempering.
    points_per_dof: float = 15.0
    #: The unknown hypothesis: every point this many scales off.
    unknown_z: float = 2.5
    #: The unknown hypothesis' prior. 0.25, fitted on the zoo's stored trials so that the
    #: confidence means what it says at one grasp too (the default trial): the calibration gap at
    #: 1, 2 and 3 grasps 0.027, 0.009 and 0.042, against 0.057, 0.029 and 0.022 at 0.2; the check
    #: set's at 1 grasp 0.013 (0.057). It costs two of 88 named at 3 grasps (59, 61 at 0.2).
    prior_unknown: float = 0.25
    #: Correlation of the evidence of two grasps of one object (``posterior.grasp_weight``).
    grasp_correlation: float = 0.0
    #: Log-likelihood below unknown's for a model the invariant index did not place in a grasp.
    missing_penalty: float = 3.0
    #: How far (deg) a grasp's presentation may be off the turn the experimenter was asked for,
    #: relative to another grasp's (``probabilistic.turn_consistent``; 0: grasps placed
    #: independently). The simulated experimenter jitters each presentation by +-15 deg
    #: (``PlacementSpec.orientation_jitter_deg``), so two differ by up to 30. On the zoo at 3
    #: grasps, 30 named 59/88 (40: 57, 55: 56; independent placements 53).
    turn_tolerance_deg: float = 30.0
    #: How many leading models an episode of at least ``search_min_grasps`` grasps places again by
    #: an exhaustive search in the turns' windows (``probabilistic.search_leaders``; 0: off), and
    #: by how much (nats) the searched placements must raise a model's total to replace its own.
    #: On the zoo's six-grasp build at 4, 5 and 6 grasps it named 64, 67 and 69 of 88 (1 wrong
    #: each; calibration gap 0.005, 0.004, 0.011) against 61, 61 and 62 (1, 1 and 2 wrong; gap
    #: 0.058, 0.032, 0.034), with 20, 19 and 19 of 22 unknowns rejected against 20 each; at 2
    #: and 3 grasps it named 47 and 60 against 47 and 59 but widened the gap (0.036 -> 0.058,
    #: 0.008 -> 0.043; the check set at 3 grasps 0.022 -> 0.066, 4 of 18 named either way): few
    #: grasps leave the search more room to fit a wrong model than a missing placement costs
    #: the right one. Without the margin (0): 63, 67 and 69 named at 4-6 grasps, none wrong.
    #: From 5 grasps, not 4: on another machine's six-grasp build (stop 32), starting at 4
    #: rejected 18 of 22 unknowns at 4 grasps against 21 without the search, and named no more
    #: (64 of 88 either way; gap 0.038 and 0.046); starting at 5 names 68 and 70 at 5 and 6
    #: grasps against 69 and 71 with the same rejections (18, 17 of 22). 1-3 grasps never search.
    search_models: int = 8
    search_min_grasps: int = 5
    search_margin: float = 1.0
    #: Novelty test: the worst window's mean capped z^2 must stay under ``novelty_max``.
    novelty_window_mm: float = 5.0
    novelty_cap: float = 16.0
    novelty_max: float = 16.0
    #: The invariant filter widens for reconstructions whose median point scale exceeds this,
    #: by at most ``filter_widen_max`` (``likelihood._filter_spec``).
    filter_sigma_mm: float = 0.6
    filter_widen_max: float = 6.0
    prob_shortlist_models: int = 10
    prob_shortlist_margin_mm: float = 3.0
    prob_placements_per_model: int = 2

    def validate(self) -> None:
        _positive(self, "spacing_mm", "arc_window_mm", "invariant_tol_mm", "chord_tol_mm", "point_tol_mm", "poly_degree",
                  "flat_spread_mm", "fit_sigma_mm", "placements_per_model", "shortlist_models", "shortlist_margin_mm",
                  "t_dof", "points_per_dof", "unknown_z", "sigma_normal_deg", "novelty_window_mm", "novelty_cap", "novelty_max",
                  "prob_shortlist_models", "prob_shortlist_margin_mm", "prob_placements_per_model", "filter_sigma_mm",
                  "filter_widen_max")
        _non_negative(self, "sigma_floor_mm", "spread_weight", "missing_penalty", "normal_weight", "grasp_correlation",
                      "turn_tolerance_deg", "search_models", "search_min_grasps",
                      "search_margin")
        if not 0.0 <= self.r2_min <= 1.0:
            raise ConfigError.about("match.r2_min", "must be within 0..1")
        if not MIN_SPACING_MM <= self.spacing_mm <= MAX_SPACING_MM:  # finer: billions of resampled points
            raise ConfigError.about("match.spacing_mm", f"must be within {MIN_SPACING_MM:g}..{MAX_SPACING_MM:g} mm")
        if self.fit_sigma_mm < MIN_SPACING_MM:  # a score of exp(-(fit / 1e-300)^2) overflows
            raise ConfigError.about("match.fit_sigma_mm", f"must be at least {MIN_SPACING_MM:g} mm")
        from harness.recognition.reconstruct import METHODS  # the one list of reconstruction methods

        if self.method not in METHODS:
            raise ConfigError.about("match.method", f"must be one of {', '.join(METHODS)}")
        if self.matcher not in MATCHERS:
            raise ConfigError.about("match.matcher", f"must be one of {', '.join(MATCHERS)}")
        if not 0.0 < self.confidence <= 1.0 or not 0.0 < self.prior_unknown < 1.0:
            raise ConfigError("match.confidence must be in (0, 1] and match.prior_unknown in (0, 1)")
        if self.sigma_floor_mm <= 0 and self.spread_weight <= 0:
            raise ConfigError("match.sigma_floor_mm or match.spread_weight must be positive")
        # Scales beyond these overflow the Student-t log-density (squares of 1e300 z-scores),
        # which then ranked models by NaN and warned from NumPy mid-trial.
        if self.sigma_normal_deg < MIN_SIGMA_NORMAL_DEG:
            raise ConfigError.about("match.sigma_normal_deg", f"must be at least {MIN_SIGMA_NORMAL_DEG:g} deg")
        if self.unknown_z > MAX_UNKNOWN_Z:
            raise ConfigError.about("match.unknown_z", f"must be at most {MAX_UNKNOWN_Z:g} scales")


@dataclass(frozen=True)
class TrialSpec:
    """Everything that shapes one trial; stored as JSON with the trial's record."""

    grasp: GraspSpec = field(default_factory=GraspSpec)
    manipulation: ManipulationSpec = field(default_factory=ManipulationSpec)
    sensor: SensorSpec = field(default_factory=SensorSpec)
    sim: SimSpec = field(default_factory=SimSpec)
    placement: PlacementSpec = field(default_factory=PlacementSpec)
    match: MatchSpec = field(default_factory=MatchSpec)

    def validate(self) -> "TrialSpec":
        for part in (self.grasp, self.manipulation, self.sensor, self.sim, self.placement, self.match):
            part.validate()
        m = self.manipulation
        if not m.force_min_n < self.grasp.force_desired_n < m.force_max_n:
            raise ConfigError.about("grasp.force_desired_n", "must lie between manipulation.force_min_n and force_max_n")
        return self

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


#: Named sensor-noise levels (the nightly's --noise): overrides of ``SensorSpec``.
NOISE_LEVELS: dict[str, dict[str, float]] = {
    "none": {"noise_counts": 0.0, "dead_cell_fraction": 0.0},
    "default": {},
    "high": {"noise_counts": 10.0, "dead_cell_fraction": 0.01},
}


def with_noise(spec: "TrialSpec", level: str) -> "TrialSpec":
    """The spec with the sensor noise of a named level."""
    if level not in NOISE_LEVELS:
        raise ConfigError(f"unknown noise level {level!r}; known: {', '.join(NOISE_LEVELS)}")
    return dataclasses.replace(spec, sensor=dataclasses.replace(spec.sensor, **NOISE_LEVELS[level])).validate()


def noise_level(spec: "TrialSpec") -> str:
    """The name of the spec's noise level ('custom' when it matches none)."""
    for name, overrides in NOISE_LEVELS.items():
        reference = dataclasses.replace(SensorSpec(), **overrides)
        if (spec.sensor.noise_counts, spec.sensor.dead_cell_fraction) == (reference.noise_counts, reference.dead_cell_fraction):
            return name
    return "custom"


def build(cls: type[S], values: Mapping[str, Any], where: str = "") -> S:
    """Make a (nested) spec from a mapping, refusing unknown keys and values of the wrong type."""
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ConfigError.about(f"{where}{unknown[0]}", f"is not a setting; known{' in ' + where.rstrip('.') if where else ' sections'}: "
                                f"{', '.join(sorted(known))}")
    kwargs = {}
    default = cls()
    for name, value in values.items():
        current = getattr(default, name)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, Mapping):
                raise ConfigError.about(f"{where}{name}", "must be a table (a section)")
            kwargs[name] = build(type(current), value, f"{where}{name}.")
        else:
            kwargs[name] = _coerce(value, current, f"{where}{name}")
    return cls(**kwargs)


def load_trial_spec(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> TrialSpec:
    """Defaults, then the TOML file at ``path``, then ``overrides`` (dotted keys allowed)."""
    values: dict[str, Any] = {}
    if path is not None:
        try:
            values = tomllib.loads(Path(path).read_text())
        except FileNotFoundError:
            raise ConfigError(f"config file not found: {path}") from None
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"config file {path} is not valid TOML: {exc}") from None
    for key, value in (overrides or {}).items():
        if value is None:
            continue
        node = values
        *parents, leaf = key.split(".")
        for depth, parent in enumerate(parents):
            node = node.setdefault(parent, {})
            if not isinstance(node, dict):  # ``manipulation.cycles.x`` beside a value for ``cycles``
                raise ConfigError.about(key, f"cannot be set: {'.'.join(parents[: depth + 1])} is a value, "
                                        "not a section of settings")
        node[leaf] = value
    return build(TrialSpec, values).validate()


def _coerce(value: Any, current: Any, name: str) -> Any:
    if isinstance(current, bool):
        if not isinstance(value, bool):
            raise ConfigError.about(name, "must be true or false")
        return value
    if isinstance(current, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError.about(name, "must be a whole number")
        return value
    if isinstance(current, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError.about(name, "must be a finite number")
        return float(value)
    if isinstance(current, str):
        if not isinstance(value, str):
            raise ConfigError.about(name, "must be a string")
        return value
    return value


def _check_knots(value: Any, name: str) -> None:
    """A calibration map: (position, value) pairs with increasing positions, all finite (or none).
    A config file's malformed map (a triple, a string) is refused here in one line, not left to
    fail in numpy mid-trial."""
    pairs = value if isinstance(value, (list, tuple)) else [value]
    if not all(isinstance(pair, (list, tuple)) and len(pair) == 2 and all(_is_number(v) for v in pair)
               for pair in pairs):
        raise ConfigError.about(name, "must be a list of [position, value] pairs of numbers")  # not "1", true
    try:
        knots = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError.about(name, "must be a list of [position, value] pairs") from None
    if knots.size == 0:
        return
    if knots.ndim != 2 or knots.shape[1] != 2:
        raise ConfigError.about(name, "must be a list of [position, value] pairs")
    if np.any(np.diff(knots[:, 0]) <= 0) or not np.all(np.isfinite(knots)):
        raise ConfigError.about(name, "needs increasing positions and finite biases")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _positive(spec: Any, *names: str) -> None:
    for name in names:
        if not getattr(spec, name) > 0:
            raise ConfigError.about(f"{_section(spec)}.{name}", "must be positive")


def _non_negative(spec: Any, *names: str) -> None:
    for name in names:
        if getattr(spec, name) < 0:
            raise ConfigError.about(f"{_section(spec)}.{name}", "must not be negative")


def _at_most(spec: Any, **limits: int) -> None:
    """Counts past which a trial would not end in a working day, or the simulator's C ints overflow."""
    for name, limit in limits.items():
        if getattr(spec, name) > limit:
            raise ConfigError.about(f"{_section(spec)}.{name}", f"must be at most {limit:,}")


def _section(spec: Any) -> str:
    """The config section of a spec part (``ManipulationSpec`` -> ``manipulation``), as users write it."""
    for part in fields(TrialSpec):
        if isinstance(spec, type(getattr(TrialSpec(), part.name))):
            return part.name
    return type(spec).__name__
