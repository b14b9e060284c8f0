"""``harness bench``: timings live here, never in tests.

Each benchmark is a function returning a dict of figures; ``run`` merges them into the one JSON
object ``harness bench --json`` prints. Everything runs in this process on one thread (the ray
cast is asked for one thread), so the figures are one core's.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from harness.recognition.models import find_builtin
from harness.spec import TrialSpec


def _rate(fn: Callable[[], object], n: int, repeats: int = 3) -> float:
    """Best-of-``repeats`` calls per second of ``fn`` over ``n`` calls."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, time.perf_counter() - start)
    return n / best


def bench_tactile(frames: int = 2000) -> dict[str, float]:
    """Full six-pad tactile frames and physics steps, on the cylinder held by the grasp."""
    from harness.grasp import run_grasp
    from harness.sim.hand import SimHand

    spec = TrialSpec()
    with SimHand(spec, seed=0) as hand:
        run_grasp(hand, find_builtin("cylinder"), spec)
        hand.let_go()
        raw = _rate(lambda: hand.tactile.read(hand.object), frames)
        full = _rate(hand.read_tactile, frames)
        rays = hand.tactile.rays_cast
        steps = _rate(lambda: hand.world.step(1), frames)
    return {
        "tactile_frames_per_s": round(full, 1),
        "tactile_raw_frames_per_s": round(raw, 1),
        "tactile_rays_per_frame": int(rays),
        "tactile_live_cells": int(hand.tactile.n_rays),
        "physics_steps_per_s": round(steps, 1),
        "physics_step_us": round(1e6 / steps, 2),
    }


def bench_trial(seed: int = 1) -> dict[str, float]:
    """A whole default trial on the cylinder (grasp, 3 cycles, release), not stored."""
    from harness.sim.hand import SimHand
    from harness.trial import run_trial

    spec = TrialSpec()
    with SimHand(spec, seed=seed) as hand:
        record = run_trial(hand, find_builtin("cylinder"), spec, seed)
    return {
        "trial_status": record.status,
        "trial_steps": record.moves,
        "trial_wall_s": round(record.wall_s, 3),
        "trial_hand_s": round(record.hand_s, 3),
        "trial_hand_over_wall": round(record.hand_s / record.wall_s, 2),
        "trial_step_ms": round(1000 * record.wall_s / max(1, record.moves + record.grasp_steps), 3),
    }


BENCHES: dict[str, Callable[[], dict]] = {"tactile": bench_tactile, "trial": bench_trial}


def run(only: tuple[str, ...] = ()) -> dict[str, float]:
    names = only or tuple(BENCHES)
    results: dict[str, float] = {}
    for name in names:
        results.update(BENCHES[name]())
    return results


def describe(results: dict[str, float]) -> list[tuple[str, str]]:
    """Rows for the human-readable table."""
    return [(key, f"{value:,.2f}" if isinstance(value, float) and not np.isnan(value) else str(value))
            for key, value in results.items()]
