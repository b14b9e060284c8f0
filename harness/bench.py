"""``harness bench``: timings live here, never in tests.

Each benchmark is a function returning a dict of figures; ``run`` merges them into the one JSON
object ``harness bench --json`` prints. Everything runs in this process on one thread (the ray
cast is asked for one thread), so the figures are one core's; except ``nightly``, which times
the same nightly with one worker process and with two.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from harness.recognition.models import find_builtin
from harness.spec import TrialSpec


def _rates(fns: tuple[Callable[[], object], ...], n: int, repeats: int = 3) -> list[float]:
    """Best-of-``repeats`` calls per second of each of ``fns`` over ``n`` calls, the functions
    taking turns within each repeat so a VM whose speed drifts slows them alike."""
    best = [float("inf")] * len(fns)
    for _ in range(repeats):
        for k, fn in enumerate(fns):
            start = time.perf_counter()
            for _ in range(n):
                fn()
            best[k] = min(best[k], time.perf_counter() - start)
    return [n / b for b in best]


def bench_tactile(frames: int = 2000) -> dict[str, float]:
    """Tactile reads and physics steps per second, on the cylinder held by the grasp:
    ``tactile_values_per_s`` the ray cast and contact model alone (six value matrices),
    ``tactile_frames_per_s`` a whole ``Hand.read_tactile`` as a trial calls it (the sim's wait for
    the next frame, 1/30 s of physics, then the values plus each pad's centroid, force and
    kinematics), ``physics_steps_per_s`` one PyBullet step."""
    from harness.grasp import run_grasp
    from harness.sim.hand import SimHand

    spec = TrialSpec()
    with SimHand(spec, seed=0) as hand:
        run_grasp(hand, find_builtin("cylinder"), spec)
        hand.let_go()
        values, full = _rates((lambda: hand.tactile.read(hand.object), hand.read_tactile), frames)
        rays = hand.tactile.rays_cast
        (steps,) = _rates((lambda: hand.world.step(1),), frames)
    return {
        "tactile_values_per_s": round(values, 1),
        "tactile_frames_per_s": round(full, 1),
        "tactile_rays_per_frame": int(rays),
        "tactile_live_cells": int(hand.tactile.n_rays),
        "physics_steps_per_s": round(steps, 1),
        "physics_step_us": round(1e6 / steps, 2),
    }


def bench_trial(seed: int = 1, runs: int = 3) -> dict[str, float]:
    """A whole default trial on the cylinder (grasp, 3 cycles, release), not stored, run ``runs``
    times (the same trial bit for bit): wall and CPU time, the simulated hand time (the joints
    at the hand's speed) and the controller model's, and their ratios, of the fastest run (as
    timeit takes the best: the others measure this VM's neighbours) and of the median run; and
    the fastest run split into PyBullet's physics steps and the rest (our Python: tactile reads,
    planning, the speed cap and the stiffness share per substep)."""
    from harness.sim.hand import SimHand
    from harness.trial import run_trial

    spec = TrialSpec()
    timed = []
    for _ in range(runs):
        cpu = time.process_time()
        with SimHand(spec, seed=seed) as hand:
            record = run_trial(hand, find_builtin("cylinder"), spec, seed)
            physics_s, substeps = hand.world.physics_s, hand.substeps
        timed.append((record.wall_s, time.process_time() - cpu, physics_s, substeps, record))
    wall, cpu, physics_s, substeps, record = min(timed, key=lambda t: t[0])
    median_wall = float(np.median([t[0] for t in timed]))
    return {
        "trial_status": record.status,
        "trial_steps": record.moves,
        "trial_runs": runs,
        "trial_wall_s": round(wall, 3),
        "trial_cpu_s": round(cpu, 3),
        "trial_hand_s": round(record.hand_s, 3),
        "trial_hand_model_s": round(record.hand_model_s, 3),
        "trial_hand_over_wall": round(record.hand_s / wall, 2),
        "trial_hand_over_wall_median": round(record.hand_s / median_wall, 2),
        "trial_hand_over_cpu": round(record.hand_s / cpu, 2),
        "trial_step_ms": round(1000 * wall / max(1, record.moves + record.grasp_steps), 3),
        "trial_substeps": int(substeps),
        "trial_physics_s": round(physics_s, 3),
        "trial_physics_step_us": round(1e6 * physics_s / max(1, substeps), 1),
        "trial_other_s": round(wall - physics_s, 3),
    }


#: Random members of every family, for a catalogue of many models (parameter ranges in mm).
FAMILIES = (("cylinder", {"r": (25, 50)}), ("ellipse", {"a": (25, 45), "b": (15, 40)}),
            ("object-1", {"r1": (30, 48), "r2": (12, 28), "c": (25, 45)}),
            ("superellipse", {"a": (25, 45), "b": (20, 40), "n": (2.5, 6.0)}),
            ("rounded-rect", {"w": (40, 90), "h": (30, 70), "r": (6, 15)}),
            ("polygon", {"n": (3, 8), "r": (30, 50), "fillet": (4, 12)}), ("bean", {"r": (30, 45), "dent": (0.08, 0.25)}))


def random_models(count: int, seed: int = 0) -> dict[str, np.ndarray]:
    """``count`` contours: the Table II objects and seeded random members of every family."""
    from harness.errors import ObjectError
    from harness.recognition.models import builtin_models
    from harness.recognition.shapes import build_shape

    rng = np.random.default_rng(seed)
    models = {name: m.contour.points for name, m in builtin_models().items()}
    while len(models) < count:
        kind, ranges = FAMILIES[rng.integers(len(FAMILIES))]
        params = {k: float(rng.integers(lo, hi + 1)) if k == "n" else float(rng.uniform(lo, hi)) for k, (lo, hi) in ranges.items()}
        try:
            models[f"{kind}-{len(models)}"] = build_shape(kind, params)[0].points
        except ObjectError:
            continue
    return models


def bench_match(repeats: int = 5, counts: tuple[int, ...] = (10, 100, 1000, 10000)) -> dict[str, float]:
    """Median query time of recognising a trial's reconstruction against 10 to 10,000 models:
    ``match_N_models_ms`` by the default matcher (signature, per-point scales, placements and
    posterior), ``match_paper_N_models_ms`` by the paper's."""
    from dataclasses import replace

    from harness.recognition import probabilistic
    from harness.recognition.match import ModelIndex, match
    from harness.recognition.reconstruct import TrialSteps, reconstruct
    from harness.recognition.signature import signature
    from harness.recognize import grasp_evidence
    from harness.sim.hand import SimHand
    from harness.trial import run_trial

    spec = TrialSpec()
    recons = []
    for name in ("cylinder", "ellipse", "object-1"):
        with SimHand(spec, seed=1) as hand:
            record = run_trial(hand, find_builtin(name), spec, 1)
        steps = TrialSteps.from_steps(record.steps)
        recons.append((reconstruct(steps, spec.match.method), steps))

    def probabilistic_query(recon, index):
        grasp = grasp_evidence(*recon, signature(recon[0]), index, spec.match, spec.sensor)
        return probabilistic.decide([grasp], index, spec.match)

    paper = replace(spec.match, matcher="paper")
    queries = {"probabilistic": probabilistic_query, "paper": lambda recon, index: match(signature(recon[0]), index, paper)}
    catalogue = random_models(max(counts))
    out: dict[str, float] = {}
    for count in counts:
        subset = dict(list(catalogue.items())[:count])
        start = time.perf_counter()
        index = ModelIndex.build(subset, spec.match.spacing_mm)
        out[f"index_{count}_models_build_s"] = round(time.perf_counter() - start, 3)
        for matcher, query in queries.items():
            times = []
            for recon in recons:
                for _ in range(repeats):
                    start = time.perf_counter()
                    query(recon, index)
                    times.append(time.perf_counter() - start)
            key = f"match_{count}_models_ms" if matcher == spec.match.matcher else f"match_{matcher}_{count}_models_ms"
            out[key] = round(1000 * float(np.median(times)), 2)
        del index
    return out


def bench_nightly(seeds: int = 2) -> dict[str, float]:
    """The nightly of the Table II objects x ``seeds`` with 1 and with 2 local workers: wall time
    of the whole run (trials, storage, recognition; not the report), in a scratch database."""
    import tempfile
    from pathlib import Path

    from harness.nightly.executors import execute
    from harness.nightly.jobs import plan
    from harness.recognition.models import builtin_models
    from harness.runner import store_outcome
    from harness.storage.db import open_db

    spec = TrialSpec()
    jobs = plan([builtin_models()[n] for n in ("cylinder", "ellipse", "object-1")], seeds, ["default"], spec)
    out: dict[str, float] = {"nightly_trials": len(jobs)}
    with tempfile.TemporaryDirectory() as scratch:
        for workers in (1, 2):
            db = open_db(Path(scratch) / f"w{workers}.sqlite")
            start = time.perf_counter()
            for job, record in execute(jobs, "local", workers):
                store_outcome(db, record, job.model, job.spec)
            out[f"nightly_{workers}_worker_s"] = round(time.perf_counter() - start, 2)
            db.conn.close()
    out["nightly_speedup_2_workers"] = round(out["nightly_1_worker_s"] / out["nightly_2_worker_s"], 2)
    return out


def bench_sensing() -> dict[str, float]:
    """Contact localisation: the pads' object-surface contact against the engine's, over grasps
    from five preshapes and 120 manipulation steps each, on shapes the calibration never saw; and
    both against the exact contour's deepest point into the pad (contact_error_exact_*: the
    estimate's, engine_error_exact_*: the engine's own, from its collision hull's facets;
    contact_off_contour_*: the estimate's distance from the exact contour anywhere along it).
    The same apart on shapes with flats and 2-3 mm corners (``corners_*``), which the figures on
    smooth shapes alone would hide."""
    from harness.sim.sensing import CORNER_SHAPES, collect, corner_figures, figures

    return {**figures(collect()), **corner_figures(collect(CORNER_SHAPES))}


def bench_methods() -> dict:
    """The four reconstruction methods on the same trials (``harness.method_bench``)."""
    from harness.method_bench import bench_methods as run_methods

    return run_methods()


BENCHES: dict[str, Callable[[], dict]] = {"tactile": bench_tactile, "trial": bench_trial, "match": bench_match,
                                          "nightly": bench_nightly, "sensing": bench_sensing, "methods": bench_methods}


def what_it_times(name: str) -> str:
    """A benchmark's docstring as one line: what ``bench --help`` says it times."""
    return " ".join((BENCHES[name].__doc__ or "").replace("``", "").split())


def reference_workload(rounds: int = 300) -> None:
    """A fixed piece of work none of the harness's code is in: small NumPy operations in a
    Python loop (a nearest-neighbour query, a few reductions), the kind the matcher and the trial's
    Python are made of. Its time says how fast the machine is this hour."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(0)
    tree = cKDTree(rng.normal(size=(400, 2)))
    points = rng.normal(size=(150, 2))
    for k in range(rounds):
        c, s = np.cos(k * 1e-3), np.sin(k * 1e-3)
        turned = points @ np.array([[c, -s], [s, c]])
        dist, nearest = tree.query(turned)
        weights = 1.0 / (1.0 + dist * dist)
        _ = (weights / weights.sum()) @ turned, np.clip(dist, 0.0, 1.0).mean(), nearest.max()


def machine_reference_ms(repeats: int = 5) -> float:
    """Best-of-``repeats`` milliseconds of ``reference_workload``. The VM's speed drifts by a
    factor of two or more between hours (the same physics step 200 us one hour, 520 another):
    a figure read beside this one can be compared across hours and sessions, a figure alone
    cannot."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        reference_workload()
        best = min(best, time.perf_counter() - start)
    return round(1000 * best, 2)


def run(only: tuple[str, ...] = (), benches: dict[str, Callable[[], dict]] | None = None) -> dict[str, float]:
    """The benchmarks ``only`` (all when empty), with the machine's reference timed before
    (``machine_reference_ms``) and after them (``machine_reference_end_ms``): a bench that took
    minutes may have run in a faster or slower stretch than it began in."""
    benches = BENCHES if benches is None else benches
    results: dict[str, float] = {"machine_reference_ms": machine_reference_ms()}
    for name in only or tuple(benches):
        results.update(benches[name]())
    results["machine_reference_end_ms"] = machine_reference_ms()
    return results


def describe(results: dict[str, float]) -> list[tuple[str, str]]:
    """Rows for the human-readable table."""
    return [(key, f"{value:,.2f}" if isinstance(value, float) and not np.isnan(value) else str(value))
            for key, value in results.items()]
