"""Several grasps of one object, recognised together: the library call behind
``harness trial --grasps N``.

One grasp sees two stretches of the boundary; a stretch that is nearly straight, or that two
models share, cannot tell them apart. An experimenter would turn the object and present it
again, so an episode does that: grasp k > 0 presents the object at another orientation (sim:
an angle drawn from the episode's seed; real: the experimenter is asked to turn it), runs
Algorithm 1 as one trial, stores it as its own trial row linked to the episode, and the
evidence of every grasp is fused (``harness.recognize.recognize_episode``: each grasp its own
placement, log-likelihoods summed per model). The episode stops early once the fused answer is
confident. Grasp 0 is exactly today's trial, so ``--grasps 1`` changes nothing.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from datetime import datetime, timezone
from typing import Any, Callable

import sqlite_utils

from harness.errors import ConfigError, ObjectError
from harness.recognize import recognize_episode
from harness.runner import TrialInterrupted, TrialOutcome, run_and_store, store_outcome
from harness.session import open_hand
from harness.spec import TrialSpec
from harness.trial import StepRecord, TrialRecord, run_trial

#: Grasp k of an episode of seed s runs with seed s + k * GRASP_SEED_STRIDE (its own sensor
#: noise and placement jitter), so any grasp can be rerun alone with ``harness trial --seed``.
GRASP_SEED_STRIDE = 1000
#: The turns (degrees, from the first grasp's orientation) an experimenter tries when presenting
#: grasp k again, in order: the first that fits the preshape is used. A quarter turn shows the
#: fingers two sides they have not felt (half a turn would show a symmetric object's same ones);
#: the third grasp takes a diagonal, the fourth the other one, and the fifth to eighth the
#: directions between those. The fingers close from opposite sides, so a turn t and t + 180
#: press the same two stretches: every grasp up to the eighth faces a new direction (mod 180).
#: The presentation's own seeded jitter spreads each.
PRESENTATIONS: tuple[tuple[float, ...], ...] = (
    (0.0,),
    (90.0, 60.0, 120.0, 45.0, 135.0, 30.0, 150.0, 0.0),
    (45.0, 135.0, 30.0, 150.0, 60.0, 120.0, 0.0),
    (135.0, 150.0, 120.0, 30.0, 60.0, 0.0),
    (22.5, 157.5, 30.0, 150.0, 0.0),
    (112.5, 67.5, 120.0, 60.0, 0.0),
    (67.5, 112.5, 60.0, 120.0, 0.0),
    (157.5, 22.5, 150.0, 30.0, 0.0),
)


def presentations(grasp: int) -> tuple[float, ...]:
    """The turns tried for grasp ``grasp`` (after the eighth, the pattern again shifted by
    180 deg: the same stretches, pressed by the other finger)."""
    if grasp < len(PRESENTATIONS):
        return PRESENTATIONS[grasp]
    return tuple((t + 180.0) % 360.0 for t in PRESENTATIONS[1 + (grasp - 1) % (len(PRESENTATIONS) - 1)])


def grasp_seed(seed: int, grasp: int) -> int:
    return seed + grasp * GRASP_SEED_STRIDE


def grasp_spec(spec: TrialSpec, grasp: int, attempt: int = 0) -> TrialSpec:
    """The spec of grasp ``grasp`` presented the ``attempt``-th way of ``presentations``; grasp 0
    is the spec itself."""
    if grasp == 0:
        return spec
    turn = presentations(grasp)[attempt]
    placement = dataclasses.replace(spec.placement, orientation_deg=(spec.placement.orientation_deg + turn) % 360.0)
    return dataclasses.replace(spec, placement=placement)


def run_grasp(backend: str, model, spec: TrialSpec, seed: int, grasp: int,
              on_step: Callable[[StepRecord], None] | None = None, **options: Any) -> TrialRecord:
    """Grasp ``grasp`` of an episode of ``seed``: presented each way of ``presentations`` until
    one fits the preshape (the simulated experimenter refuses one that does not with an
    ``ObjectError`` before anything moves; a person would turn the object further)."""
    turns = presentations(grasp)
    for attempt in range(len(turns)):
        g_spec = grasp_spec(spec, grasp, attempt)
        try:
            with open_hand(backend, g_spec, grasp_seed(seed, grasp), **options) as hand:
                return run_trial(hand, model, g_spec, grasp_seed(seed, grasp), on_step)
        except ObjectError:
            if attempt == len(turns) - 1:
                raise
    raise AssertionError("unreachable")


@dataclass(frozen=True)
class EpisodeOutcome:
    episode_id: int
    grasps: tuple[TrialOutcome, ...]
    report: dict[str, Any]  # the fused recognition, plus the grasps' trial ids and statuses


def new_episode(db: sqlite_utils.Database, object_name: str, backend: str, seed: int, grasps: int) -> int:
    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    with db.conn:
        return int(db["episodes"].insert({"object": object_name, "backend": backend, "seed": seed,
                                          "grasps_planned": grasps, "created": now}).last_pk)


def run_episode(db: sqlite_utils.Database, backend: str, model, spec: TrialSpec, seed: int, grasps: int,
                on_step: Callable[[StepRecord], None] | None = None,
                before_grasp: Callable[[int], None] | None = None, **options: Any) -> EpisodeOutcome:
    """Up to ``grasps`` grasps, stopping once the fused answer reaches ``spec.match.confidence``.
    ``before_grasp(k)`` is called before each grasp after the first (the CLI asks the
    experimenter to turn the object)."""
    episode = new_episode(db, model.name, backend, seed, grasps)
    done: list[TrialOutcome] = []
    fused: dict[str, Any] = {}
    for k in range(grasps):
        if k and before_grasp is not None:
            before_grasp(k)
        record = run_grasp(backend, model, spec, seed, k, on_step, **options)
        outcome = store_outcome(db, record, model, record.spec, episode=episode, grasp=k)
        done.append(outcome)
        if record.interrupted:
            raise TrialInterrupted(outcome)
        fused = recognize_episode(db, episode, spec.match)
        if fused["grasps"] and fused["confidence"] is not None and fused["confidence"] >= spec.match.confidence:
            break
    report = {"episode": episode, "trial_ids": [o.trial_id for o in done],
              "statuses": [o.record.status for o in done], **fused}
    return EpisodeOutcome(episode, tuple(done), report)


def run_grasps(db: sqlite_utils.Database, backend: str, model, spec: TrialSpec, seed: int, grasps: int = 1,
               on_step: Callable[[StepRecord], None] | None = None,
               before_grasp: Callable[[int], None] | None = None, **options: Any) -> TrialOutcome:
    """``harness trial``: one trial exactly as before when ``grasps`` is 1, else an episode. The
    outcome is the last grasp's, its report carrying the fused recognition."""
    if grasps < 1:
        raise ConfigError("--grasps must be at least 1")
    if grasps == 1:
        return run_and_store(db, backend, model, spec, seed, on_step, **options)
    if spec.match.matcher != "probabilistic":
        raise ConfigError("several grasps are fused by the probabilistic matcher; use --matcher probabilistic")
    episode = run_episode(db, backend, model, spec, seed, grasps, on_step, before_grasp, **options)
    last = episode.grasps[-1]
    return TrialOutcome(last.trial_id, last.record, {**last.report, **episode.report})
