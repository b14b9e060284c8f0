"""How well the pads locate the contact: the tactile estimate against the engine's contacts.

Runs the grasp and the manipulation loop on a set of shapes and, at every tactile frame, compares
each finger's estimated object-surface contact (``Contact.surface``: the cell centroid on the
pad, moved in by the indentation) with the engine's (``harness.sim.contact_truth``). The rolling
contacts sweep the pads from the joint end to the tip rows, so the samples cover the whole
pad. Two uses, on disjoint shape sets:

* calibration (``CALIBRATION_SHAPES``): the along-pad bias per arc coordinate, which becomes
  ``SensorSpec.distal_u_bias``, and the pad's stiffness along it, which showed that one number
  (``SensorSpec.stiffness_n_per_m``) serves (``python -m harness.sim.sensing --calibrate``);
* evaluation (``EVALUATION_SHAPES``, ``harness bench --only sensing``): the error figures;
  and apart on ``CORNER_SHAPES`` (flats and 2-3 mm corners, as users' objects have): there a
  flat presses the pad evenly, so where along it the contact lies is not defined, and the
  figure that counts for a reconstruction is how far off the object's surface the estimate
  lies (``off_contour_m``).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace

import numpy as np

from harness import kinematics
from harness.errors import HarnessError
from harness.grasp import run_grasp
from harness.recognition.models import ObjectModel
from harness.recognition.reconstruct import distance_to_polygon
from harness.recognition.shapes import build_shape
from harness.sim.contact_truth import exact_contacts, exact_contour_in_plane, fresh_contacts, true_contacts
from harness.sim.hand import SimHand
from harness.spec import TrialSpec
from harness.trial import Controller, Stop, TrialRecord

#: Shapes the calibration is built on (none of them is judged with it).
CALIBRATION_SHAPES = (("cylinder", {"r": 18.0}), ("cylinder", {"r": 30.0}), ("cylinder", {"r": 55.0}),
                      ("ellipse", {"a": 45.0, "b": 28.0}), ("rounded-rect", {"w": 60.0, "h": 44.0, "r": 14.0}))
#: Shapes the error is judged on: Table II's and two others, none used for calibration.
EVALUATION_SHAPES = (("cylinder", {"r": 40.0}), ("ellipse", {"a": 37.0, "b": 20.0}),
                     ("object-1", {}), ("superellipse", {"a": 34.0, "b": 28.0, "n": 3.0}),
                     ("cylinder", {"r": 24.0}))
#: Shapes with flats and sharp corners, judged apart (the calibration saw none of them; the
#: rounded rectangle's corners are the zoo's sharpest, 2 mm).
CORNER_SHAPES = (("rounded-rect", {"w": 55.0, "h": 35.0, "r": 2.0}), ("polygon", {"n": 5.0, "r": 24.0, "fillet": 3.0}))


@dataclass(frozen=True)
class ContactSample:
    """One finger at one frame: where the pads put the contact and where the engine has it."""

    shape: str
    finger: int
    part: str
    u: float  # the estimate's arc coordinate on its pad (m)
    along_m: float  # error along the pad's tangent (estimate - truth)
    normal_m: float  # error along the pad's normal
    force_n: float
    u_true: float  # the engine's contact, as an arc coordinate on the same pad (m)
    depth_true_m: float  # how deep the engine's contact lies below the undeformed pad surface
    values: np.ndarray  # the pad's cell values, to compare estimators on the same frames
    #: The estimate's distance (m, grasp plane) from the exact contour's deepest point into the
    #: pad (``contact_truth.exact_contacts``), and the engine's contact's from it: NaN where no
    #: reference was asked for, or the exact contour does not reach the pad.
    exact_error_m: float = float("nan")
    engine_exact_m: float = float("nan")
    #: The estimate's distance (m, grasp plane) from the exact contour, anywhere along it: NaN
    #: where no reference was asked for.
    off_contour_m: float = float("nan")

    @property
    def error_m(self) -> float:
        return float(np.hypot(self.along_m, self.normal_m))


def _model(kind: str, params: dict) -> ObjectModel:
    contour, resolved = build_shape(kind, params)
    label = kind + "".join(f"-{v:g}" for v in resolved.values()) if params else kind
    return ObjectModel(label, kind, contour, params=resolved)


#: Preshape tip angles (deg from vertical) the grasps start from: the contact then lands, and
#: rolls, on different parts of the pad, from the flat part's far end (-30) to the tip (30);
#: 22.5 is the default grasp's.
TIP_ANGLES_DEG = (-30.0, -15.0, 0.0, 22.5, 30.0)


def collect(shapes=EVALUATION_SHAPES, seed: int = 1, steps: int = 120, spec: TrialSpec | None = None,
            tip_angles_deg=TIP_ANGLES_DEG, min_force_n: float = 0.5, truth=true_contacts,
            reference=exact_contacts) -> list[ContactSample]:
    """Samples over the grasp and ``steps`` manipulation steps of each shape from each preshape,
    judged against ``truth`` (the solver's contact points, or ``fresh_contacts``), and both the
    estimate and ``truth`` against ``reference`` (the exact contour's contact; None: not)."""
    base = spec or TrialSpec()
    samples: list[ContactSample] = []
    for kind, params in shapes:
        model = _model(kind, params)
        for tip in tip_angles_deg:
            spec = replace(base, grasp=replace(base.grasp, tip_angle_deg=float(tip))).validate()
            with SimHand(spec, seed=seed) as hand:
                _watch(hand, model.name, samples, min_force_n, truth, reference)
                try:
                    run_grasp(hand, model, spec)
                    hand.let_go()
                    controller = Controller(hand, spec, TrialRecord(model.name, "sim", seed, spec, ""))
                    for index in range(steps):
                        controller.step(index)
                except (Stop, HarnessError):
                    pass
    return samples


def _watch(hand: SimHand, shape: str, samples: list[ContactSample], min_force_n: float, truth,
           reference=None) -> None:
    """Compare every frame the hand reads with the engine's contacts at that instant (and both
    with ``reference``'s)."""
    read = hand.read_tactile

    def read_and_compare():
        frame = read()
        engine = truth(hand)
        exact = reference(hand) if reference is not None else {}
        outline = exact_contour_in_plane(hand) if reference is not None else None
        pair = hand.contact_points(frame)
        for finger, contact in ((0, pair.p1), (2, pair.p2)):
            if contact is None or contact.pad.force_n < min_force_n:
                continue
            layout = contact.pad.layout
            if (finger, layout.part) not in engine:
                continue
            point = engine[finger, layout.part][0]
            in_plane = kinematics.grasp_plane(point)
            error = contact.surface - in_plane
            pose = kinematics.pad_link_poses(hand.joint_angles())[layout.matrix_index]
            local = pose[:3, :3].T @ (point - pose[:3, 3])
            u_true = float(layout.u_of(local[[0, 2]]))
            surface, normal = (a.ravel() for a in layout.surface(u_true))
            gaps = _gaps(contact.surface, in_plane, exact.get((finger, layout.part)))
            off = float("nan") if outline is None else float(distance_to_polygon(contact.surface[None], outline)[0])
            samples.append(ContactSample(shape, finger, layout.part, contact.u, float(error @ contact.tangent),
                                         float(error @ contact.normal), contact.pad.force_n, u_true,
                                         float((surface - local[[0, 2]]) @ normal), contact.pad.values.copy(), *gaps,
                                         off))
        return frame

    hand.read_tactile = read_and_compare


def _gaps(estimate: np.ndarray, engine: np.ndarray, exact) -> tuple[float, float]:
    """(estimate, engine) distances from the exact contact in the grasp plane (m); NaN without one."""
    if exact is None:
        return float("nan"), float("nan")
    reference = kinematics.grasp_plane(exact[0])
    return float(np.linalg.norm(estimate - reference)), float(np.linalg.norm(engine - reference))


def figures(samples: list[ContactSample]) -> dict[str, float]:
    """The error figures ``harness bench --only sensing`` prints (mm)."""
    if not samples:
        return {"contact_samples": 0}
    error = np.array([s.error_m for s in samples]) * 1000.0
    along = np.abs([s.along_m for s in samples]) * 1000.0
    normal = np.abs([s.normal_m for s in samples]) * 1000.0
    return {
        "contact_samples": len(samples),
        "contact_error_median_mm": round(float(np.median(error)), 3),
        "contact_error_p95_mm": round(float(np.percentile(error, 95)), 3),
        "contact_error_along_median_mm": round(float(np.median(along)), 3),
        "contact_error_normal_median_mm": round(float(np.median(normal)), 3),
        "contact_u_span_mm": round(1000.0 * (max(s.u for s in samples) - min(s.u for s in samples)), 1),
        **_exact_figures(samples),
    }


def corner_figures(samples: list[ContactSample]) -> dict[str, float]:
    """``figures`` of samples on ``CORNER_SHAPES``, their names prefixed ``corners_``."""
    return {f"corners_{key}": value for key, value in figures(samples).items()}


def _exact_figures(samples: list[ContactSample]) -> dict[str, float]:
    """Against the exact contour's contact: the estimate's error, and the engine's own (its hull's
    facets), over the samples that have one."""
    paired = [s for s in samples if np.isfinite(s.exact_error_m)]
    if not paired:
        return {}
    out: dict[str, float] = {"contact_exact_samples": len(paired)}
    for name, values in (("contact_error_exact", [s.exact_error_m for s in paired]),
                         ("engine_error_exact", [s.engine_exact_m for s in paired]),
                         ("contact_off_contour", [s.off_contour_m for s in paired])):
        mm = np.array(values) * 1000.0
        out[f"{name}_median_mm"] = round(float(np.median(mm)), 3)
        out[f"{name}_p95_mm"] = round(float(np.percentile(mm, 95)), 3)
    return out


def bias_table(samples: list[ContactSample], part: str = "distal", bin_mm: float = 2.0,
               min_samples: int = 10) -> tuple[tuple[float, float], ...]:
    """Median along-pad error (mm) per ``bin_mm`` of arc coordinate: the calibration's knots."""
    mine = [s for s in samples if s.part == part]
    return _binned_medians([s.u for s in mine], [s.along_m * 1000.0 for s in mine], bin_mm, min_samples, 3)


def stiffness_table(samples: list[ContactSample], part: str = "distal", bin_mm: float = 2.0,
                    min_samples: int = 5, min_depth_m: float = 3e-4) -> tuple[tuple[float, float], ...]:
    """Median pad stiffness (N/m: force over the engine's indentation) per bin of arc coordinate."""
    mine = [s for s in samples if s.part == part and s.depth_true_m > min_depth_m]
    return _binned_medians([s.u_true for s in mine], [s.force_n / s.depth_true_m for s in mine], bin_mm,
                           min_samples, -1)


def _binned_medians(u_m, values, bin_mm: float, min_samples: int, digits: int) -> tuple[tuple[float, float], ...]:
    """(bin centre in mm, median value) for every ``bin_mm`` bin of arc coordinate with enough samples."""
    if not len(u_m):
        return ()
    u, values = np.asarray(u_m) * 1000.0, np.asarray(values)
    knots = []
    for centre in np.arange(np.floor(u.min() / bin_mm) * bin_mm + bin_mm / 2, u.max() + bin_mm, bin_mm):
        inside = np.abs(u - centre) <= bin_mm / 2
        if inside.sum() >= min_samples:
            knots.append((round(float(centre), 2), round(float(np.median(values[inside])), digits)))
    return tuple(knots)


def calibrate(shapes=CALIBRATION_SHAPES) -> dict[str, tuple[tuple[float, float], ...]]:
    """The distal pads' two maps, measured without any along-pad correction applied."""
    base = TrialSpec()
    spec = replace(base, sensor=replace(base.sensor, distal_u_bias=())).validate()
    samples = collect(shapes, spec=spec)
    return {"distal_u_bias": bias_table(samples), "stiffness (N/m) per arc coordinate": stiffness_table(samples)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calibrate", action="store_true", help="measure the maps on the calibration shapes")
    parser.add_argument("--fresh-truth", action="store_true",
                        help="judge against a fresh contact query instead of the solver's points (a diagnostic)")
    args = parser.parse_args(argv)
    if args.calibrate:
        for key, knots in calibrate().items():
            print(f"{key} = {knots}")
        return
    truth = fresh_contacts if args.fresh_truth else true_contacts
    for key, value in {**figures(collect(truth=truth)), **corner_figures(collect(CORNER_SHAPES, truth=truth))}.items():
        print(f"{key:42s} {value}")


if __name__ == "__main__":
    main()
