"""Measure the simulated distal pad's stiffness along its arc coordinate (its calibration).

Runs manipulation trials on the Table II objects and, at every step, divides each distal pad's
contact force by the deepest penetration its rays see; the median per 2 mm bin of the contact's
arc coordinate is the stiffness map that ``SensorSpec.distal_stiffness_map`` holds.

    python -m harness.sim.calibrate
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from harness.grasp import run_grasp
from harness.pads import PADS
from harness.recognition.models import find_builtin
from harness.sim.hand import SimHand
from harness.spec import TrialSpec
from harness.trial import Controller, Stop, TrialRecord

BIN_MM = 2.0


def measure(objects=("cylinder", "ellipse", "object-1"), seed: int = 2, steps: int = 330,
            min_penetration_m: float = 3e-4) -> dict[float, float]:
    """Bin centre (mm) -> median stiffness (N/m) of the distal pads of fingers 0 and 2."""
    spec = TrialSpec()
    offsets = np.cumsum([0] + [p.live_cells for p in PADS])
    samples: dict[float, list[float]] = defaultdict(list)
    for name in objects:
        with SimHand(spec, seed=seed) as hand:
            run_grasp(hand, find_builtin(name), spec)
            hand.let_go()
            record = TrialRecord(name, "sim", seed, spec, "")
            controller = Controller(hand, spec, record)
            try:
                for index in range(steps):
                    controller.step(index)
                    depth, rotations, origins = hand.tactile.penetrations(hand.object)
                    forces = hand.tactile.pad_forces(hand.object, rotations, origins)
                    step = record.steps[-1]
                    for pad, u in ((1, step.u1), (5, step.u2)):
                        cells = depth[offsets[pad]:offsets[pad + 1]]
                        if np.all(np.isnan(cells)):
                            continue
                        deepest = float(np.nanmax(cells))
                        if deepest > min_penetration_m:
                            centre = (np.floor(u * 1000 / BIN_MM) + 0.5) * BIN_MM
                            samples[float(centre)].append(forces[pad] / deepest)
            except Stop:
                pass
    return {centre: float(np.median(values)) for centre, values in sorted(samples.items()) if len(values) >= 3}


def main() -> None:
    for centre, stiffness in measure().items():
        print(f"u = {centre:+6.1f} mm   {stiffness:7.0f} N/m")


if __name__ == "__main__":
    main()
