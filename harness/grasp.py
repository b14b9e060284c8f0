"""The grasp phase of Algorithm 1 (lines 1-5) as one library call, and its plain-value report."""

from __future__ import annotations

from typing import Any

import numpy as np

from harness.hand import GraspResult, Hand
from harness.recognition.models import ObjectModel
from harness.spec import TrialSpec


def run_grasp(hand: Hand, model: ObjectModel, spec: TrialSpec) -> GraspResult:
    """Face fingers 0 and 2, have the object presented, close by delta-theta until F_i >= F^d."""
    hand.prepare_two_finger_grasp(spec.grasp)
    hand.present_object(model)
    return hand.close_until(spec.grasp)


def grasp_report(result: GraspResult) -> dict[str, Any]:
    """JSON-ready summary: F_i, per-pad contact cells and force, and P1/P2 (mm, grasp frame)."""
    contacts = {}
    for key, contact in (("p1", result.contacts.p1), ("p2", result.contacts.p2)):
        contacts[key] = None if contact is None else {
            "pad": contact.pad.name,
            "point_mm": _mm(contact.point),
            "surface_mm": _mm(contact.surface),
            "normal": [round(float(v), 4) for v in contact.normal],
            "force_n": round(contact.force_n, 3),
        }
    return {
        "force_n": round(result.contacts.force_n, 3),
        "steps": result.steps,
        "angles_deg": [round(float(a), 3) for a in result.angles_deg],
        "pads": [
            {"name": pad.name, "contact_cells": pad.contact_cells, "force_n": round(pad.force_n, 3)}
            for pad in result.frame.pads
        ],
        "contacts": contacts,
    }


def _mm(point: np.ndarray) -> list[float]:
    return [round(float(v) * 1000.0, 3) for v in point]
