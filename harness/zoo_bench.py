"""Measuring recognition on the shape zoo: build the trials once, then score matchers offline.

``python -m harness.zoo_bench build --db zoo.sqlite --seeds 2 --grasps 3 --workers 2`` enrols the
zoo's enrolled shapes (``objects_db/zoo``) in a fresh database and runs every zoo shape (the
unknowns too) x seeds x grasps as episodes of stored trials (the nightly's executors; no
recognition, that is the offline part). ``--only cylinder,ellipse,object-1`` restricts the shapes
(Table II seeds 1-20: ``--only ... --seeds 20 --grasps 1``). ``--check`` runs the check set
instead (``zoo.CHECK_MESHES``: sections of meshes no zoo number was measured or tuned on), against
the zoo's catalogue with the check set's enrolled shapes added: whether the zoo's figures hold
for shapes it has not seen.

``python -m harness.zoo_bench evaluate --db zoo.sqlite --grasps 1,3`` re-runs reconstruction and
matching of every stored episode (no physics): the probabilistic matcher fusing the ok grasps
among the first N (stopping once confident, as ``harness trial --grasps N``) and the paper's on
the first grasp, and prints the table the issue asks for as JSON: top-1 on ok trials of enrolled
shapes, unknowns rejected, knowns wrongly unknown, the calibration gap, ECE and the reliability
bins, over all episodes and apart for the mesh sections and the rest (``..._by_source``), and
how much each grasp of the enrolled shapes gave to go on (``coverage_by_grasp``).
``--enrolled table2`` scores against the Table II models only, ``--models zoo.sqlite`` against
another database's catalogue. ``--oracle`` scores the same grasps on perfect points (each moved
onto the true contour, ``on_true_contour``): a diagnostic of whether sensing or coverage limits
recognition, never an estimate. After a physics change, rebuild and evaluate again.

``python -m harness.zoo_bench frontier --db zoo.sqlite --grasps 3`` weighs the same placements
under 1,800 settings of the decision (``decision_frontier``): whether any reaches a target on
top-1 and unknowns rejected at once, and the best trade-offs.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, fields, replace
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from harness.decision_frontier import Grid, placed_episodes, summary, sweep
from harness.episode import grasp_seed, new_episode, run_grasp
from harness.errors import HarnessError
from harness.nightly.executors import run_local
from harness.nightly.jobs import TrialJob
from harness.recognition import probabilistic
from harness.recognition.calibration import calibration_gap, expected_calibration_error, reliability
from harness.recognition.match import ModelIndex, match
from harness.recognition.posterior import UNKNOWN, best_margin
from harness.recognition.reconstruct import Reconstruction, TrialSteps, nearest_on_polygon, true_contour_in_start_frame
from harness.recognition.signature import signature
from harness.recognition.zoo import check_models, load_zoo, mesh_names
from harness.recognize import MIN_STEPS
from harness.session import resolve_spec
from harness.spec import MatchSpec
from harness.storage.catalog import add_model, all_contours, model_names
from harness.storage.db import open_db
from harness.storage.store import load_trial, save_trial
from harness.trial import TrialRecord

TABLE_II = ("cylinder", "ellipse", "object-1")


@dataclass(frozen=True)
class GraspJob(TrialJob):
    """A nightly job that is grasp ``grasp`` of an episode of ``episode_seed``."""

    grasp: int = 0
    episode_seed: int = 1


def run_grasp_job(job: GraspJob) -> TrialRecord:
    """The worker's function: the grasp presented as ``harness.episode.run_grasp`` does."""
    return run_grasp(job.backend, job.model, job.spec, job.episode_seed, job.grasp)


def build(db_path: str, seeds: int, grasps: int, workers: int, only: list[str] | None = None,
          first_seed: int = 1, check: bool = False) -> dict:
    """Enrol the enrolled ones of the zoo's shapes (``only``: of those named) and run each shape
    as episodes. ``check``: run the check set's shapes instead (``zoo.check_models``; ``only``
    names among them), against every enrolled zoo shape and check shape."""
    db = open_db(db_path)
    if check:
        extra = check_models()
        catalogue, shapes = load_zoo() + extra, _named(extra, only)
    else:
        catalogue = shapes = _named(load_zoo(), only)
    for model, enrolled in catalogue:
        if enrolled and model.name not in model_names(db):
            add_model(db, model)
    spec = resolve_spec(None)
    jobs, links = [], {}
    for model, _ in shapes:
        for seed in range(first_seed, first_seed + seeds):
            episode = new_episode(db, model.name, "sim", seed, grasps)
            for k in range(grasps):
                job = GraspJob(len(jobs), model, grasp_seed(seed, k), "default", spec, grasp=k, episode_seed=seed)
                links[job.index] = (episode, k)
                jobs.append(job)
    statuses: dict[str, int] = {}
    started = datetime.now(timezone.utc)
    for n, (job, record) in enumerate(run_local(jobs, workers, run_grasp_job), start=1):
        episode, k = links[job.index]
        save_trial(db, record, job.model, episode=episode, grasp=k)
        statuses[record.status] = statuses.get(record.status, 0) + 1
        print(f"[{n}/{len(jobs)}] {job.model.name} seed {job.seed} grasp {k}: {record.status} {record.message}",
              file=sys.stderr, flush=True)
    return {"trials": len(jobs), "statuses": statuses,
            "wall_s": round((datetime.now(timezone.utc) - started).total_seconds(), 1)}


def _named(shapes: list[tuple], only: list[str] | None) -> list[tuple]:
    return [(m, e) for m, e in shapes if not only or m.name in only]


def trial_evidence(db, spec: MatchSpec, index: ModelIndex, oracle: bool = False) -> dict[int, list]:
    """Per episode, the ok grasps in grasp order: (grasp, GraspEvidence, paper MatchResult).
    ``oracle``: each grasp's points moved onto the true contour first (``on_true_contour``)."""
    from harness.recognize import _reconstruction, _sensor, grasp_evidence, presented_turn_deg

    out: dict[int, list] = {}
    for row in db.query("select id, episode, grasp from trials where episode is not null and status = 'ok' "
                        "and steps >= ? order by episode, grasp", [MIN_STEPS]):
        trial = load_trial(db, row["id"])
        recon, trial_steps = _reconstruction(trial["steps"], spec.method)
        if oracle:
            recon = on_true_contour(recon, trial_steps, trial["object_contour"])
        sig = signature(recon)
        grasp = grasp_evidence(recon, trial_steps, sig, index, spec, _sensor(trial), presented_turn_deg(trial))
        out.setdefault(row["episode"], []).append((row["grasp"], grasp, match(sig, index, spec)))
    return out


def on_true_contour(recon: Reconstruction, steps: TrialSteps, contour_mm) -> Reconstruction:
    """An oracle for the bench, never an estimate: each reconstructed point moved to the nearest
    point of the object's true contour, placed by the simulator's true pose at step 0 (as
    ``reconstruction_rms`` scores it). The points keep their arc coordinates, so the grasp shows
    the same stretch of boundary, but without the sensing's and the reconstruction's error:
    what the matcher could do with perfect points at the coverage the grasps had."""
    if steps.truth is None or contour_mm is None:
        raise HarnessError("the oracle needs the simulator's true pose and the object's contour; "
                           "this database holds a trial without them")
    truth = true_contour_in_start_frame(np.asarray(contour_mm, dtype=float), steps)
    return replace(recon, f1=nearest_on_polygon(recon.f1, truth), f2=nearest_on_polygon(recon.f2, truth))


def episode_answer(grasps: list, max_grasps: int, index: ModelIndex, spec: MatchSpec, matcher: str):
    """(answer or None, confidence of the answer, top hypothesis, its probability, grasps used)
    of an episode's first ``max_grasps`` grasps, stopping once confident (as ``run_episode``)."""
    usable = [g for g in grasps if g[0] < max_grasps]
    if not usable:
        return None
    if matcher == "paper":
        found = usable[0][2] if usable[0][0] == 0 else None
        return None if found is None else (found.recognized, None, found.recognized or UNKNOWN, None, 1)
    for k in range(1, len(usable) + 1):
        posterior = probabilistic.decide([g[1] for g in usable[:k]], index, spec)
        if posterior.confidence >= spec.confidence:
            break
    top, p = posterior.top
    return posterior.recognized, posterior.confidence, top, p, k


def stored_evidence(db_path: str, spec: MatchSpec, oracle: bool = False, enrolled: tuple[str, ...] | None = None,
                    models_db: str | None = None) -> tuple[dict, ModelIndex, dict[int, list], dict[int, str]]:
    """What ``evaluate_db`` and ``frontier_db`` score: the models (the database's, or those of
    ``models_db``, or only ``enrolled``), their index, each episode's ok grasps (``trial_evidence``)
    and each episode's object."""
    db = open_db(db_path)
    catalogue = all_contours(open_db(models_db) if models_db else db)
    contours = {n: c for n, c in catalogue.items() if enrolled is None or n in enrolled}
    index = ModelIndex.build(contours, spec.spacing_mm)
    evidence = trial_evidence(db, spec, index, oracle)
    objects = {row["id"]: row["object"] for row in db.query("select id, object from episodes")}
    return contours, index, evidence, objects


def evaluate_db(db_path: str, spec: MatchSpec, max_grasps: tuple[int, ...] = (1, 3),
                enrolled: tuple[str, ...] | None = None, models_db: str | None = None, oracle: bool = False) -> dict:
    """The issue's table for every stored episode, by both matchers, for each number of grasps in
    ``max_grasps`` (the paper's matcher: one grasp), against the database's models (or those of
    ``models_db``, or only ``enrolled``). Evidence is computed once per trial. ``oracle``: on
    perfect points (``on_true_contour``), to tell what sensing costs from what coverage does."""
    contours, index, evidence, objects = stored_evidence(db_path, spec, oracle, enrolled, models_db)
    out = {"models": len(contours), "episodes": len(objects), "episodes_with_an_ok_grasp": len(evidence),
           "points": "true contour (oracle)" if oracle else "reconstructed"}
    meshes = mesh_names()
    out["coverage_by_grasp"] = coverage_by_grasp(evidence, objects, contours, meshes, spec)
    for matcher, counts in (("probabilistic", max_grasps), ("paper", (1,))):
        for n in counts:
            rows = []
            for episode, grasps in sorted(evidence.items()):
                answer = episode_answer(grasps, n, index, spec, matcher)
                if answer is not None:
                    rows.append((objects[episode], objects[episode] in contours, *answer))
            out[f"{matcher}_grasps_{n}"] = score_rows(rows)
            if matcher == "probabilistic":
                out[f"{matcher}_grasps_{n}_by_source"] = by_source(rows, meshes)
    return out


def frontier_db(db_path: str, spec: MatchSpec, grasps: int = 3, oracle: bool = False, grid: Grid = Grid()) -> dict:
    """``decision_frontier``'s figures for the stored episodes' ok grasps among the first
    ``grasps`` (all of them weighed: no early stop), placed at ``spec`` against the database's
    models; ``oracle``: on perfect points (``on_true_contour``)."""
    contours, index, evidence, objects = stored_evidence(db_path, spec, oracle)
    grouped: dict[str, list] = {}
    for episode, stored in sorted(evidence.items()):
        grouped.setdefault(objects[episode], []).append([g[1] for g in stored if g[0] < grasps])
    episodes = placed_episodes(grouped, set(contours), index, spec)
    rows = sweep(episodes, index.models, spec, grid)
    return {"points": "true contour (oracle)" if oracle else "reconstructed", "grasps": grasps,
            "models": len(contours), **summary(episodes, rows, spec)}


def coverage_by_grasp(evidence: dict[int, list], objects: dict[int, str], contours: dict, meshes: frozenset[str],
                      spec: MatchSpec) -> dict:
    """How much each grasp of the enrolled shapes' episodes gave to go on, per source (mesh
    sections, the rest) and grasp (0, 1, 2, ...: its presentation, ``episode.PRESENTATIONS``):
    how many ok grasps, the median of their signature points (0.5 mm bins, both fingers), how
    often the invariant index placed the object's own model there, and the median of
    ``posterior.best_margin`` (nats). That margin bounds what the grasp can tell: no model,
    however well it fits, gains more over unknown, while unknown starts ``log(prior_unknown /
    model's prior)`` ahead of each model (2.7 nats for the zoo's 44 models at 0.25)."""
    grouped: dict[str, dict[int, list]] = {}
    for episode, grasps in evidence.items():
        name = objects[episode]
        if name not in contours:
            continue
        source = "mesh" if name in meshes else "family"
        for k, grasp, _ in grasps:
            grouped.setdefault(source, {}).setdefault(k, []).append((grasp.points, name in grasp.placements))
    out: dict[str, dict] = {}
    for source, by_grasp in sorted(grouped.items()):
        out[source] = {}
        for k, rows in sorted(by_grasp.items()):
            points = [p for p, _ in rows]
            out[source][str(k)] = {"grasps": len(rows), "median_points": float(np.median(points)),
                                   "own_model_placed": sum(placed for _, placed in rows),
                                   "median_best_margin_nats": round(float(np.median([best_margin(p, spec) for p in points])), 2)}
    return out


def by_source(rows: list[tuple], meshes: frozenset[str]) -> dict:
    """``score_rows`` of the mesh sections' episodes and of the rest's apart, without the
    mistakes: a calibration gap near 0 over all can be two of opposite sign."""
    out = {}
    for source, mine in (("mesh", [r for r in rows if r[0] in meshes]), ("family", [r for r in rows if r[0] not in meshes])):
        if mine:
            out[source] = {k: v for k, v in score_rows(mine).items() if k != "mistakes"}
    return out


def score_rows(rows: list[tuple]) -> dict:
    """rows: (object, enrolled, answer, confidence, top, top probability, grasps used)."""
    known = [r for r in rows if r[1]]
    unknown = [r for r in rows if not r[1]]
    right = lambda r: r[2] == r[0] if r[1] else r[2] is None  # noqa: E731
    out = {
        "ok_known": len(known), "top1": sum(r[2] == r[0] for r in known),
        "known_wrongly_unknown": sum(r[2] is None for r in known),
        "known_wrong_model": sum(r[2] is not None and r[2] != r[0] for r in known),
        "ok_unknown": len(unknown), "unknown_rejected": sum(r[2] is None for r in unknown),
        "mean_grasps_used": round(float(np.mean([r[6] for r in rows])), 3) if rows else None,
        "mistakes": [f"{r[0]} -> {r[2] or UNKNOWN} ({'' if r[3] is None else round(r[3], 3)}; top {r[4]} "
                     f"{'' if r[5] is None else round(r[5], 3)})" for r in rows if not right(r)],
    }
    out["top1_rate"] = round(out["top1"] / max(len(known), 1), 4)
    out["unknown_rejected_rate"] = round(out["unknown_rejected"] / max(len(unknown), 1), 4)
    out["known_wrongly_unknown_rate"] = round(out["known_wrongly_unknown"] / max(len(known), 1), 4)
    if rows and rows[0][5] is not None:
        # of the answer given (the model, or unknown), as harness report counts it; and of the
        # most probable hypothesis (a model below the threshold, or unknown)
        out["calibration"] = _calibration([r[3] for r in rows], [right(r) for r in rows])
        out["calibration_top"] = _calibration([r[5] for r in rows], [r[4] == (r[0] if r[1] else UNKNOWN) for r in rows])
    return out


def _calibration(confidence: list[float], right: list[bool]) -> dict:
    return {"gap": round(calibration_gap(confidence, right), 4), "ece": round(expected_calibration_error(confidence, right), 4),
            "mean_confidence": round(float(np.mean(confidence)), 4), "share_right": round(float(np.mean(right)), 4),
            "bins": [b.to_dict() for b in reliability(confidence, right) if b.count]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m harness.zoo_bench", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build")
    b.add_argument("--db", required=True)
    b.add_argument("--seeds", type=int, default=2)
    b.add_argument("--first-seed", type=int, default=1)
    b.add_argument("--grasps", type=int, default=3)
    b.add_argument("--workers", type=int, default=2)
    b.add_argument("--only", default=None, help="comma-separated shape names")
    b.add_argument("--check", action="store_true",
                   help="run the check set (meshes no zoo number was tuned on) against the zoo's catalogue")
    e = sub.add_parser("evaluate")
    e.add_argument("--db", required=True)
    e.add_argument("--grasps", default="1,3", help="comma-separated numbers of grasps to score")
    e.add_argument("--enrolled", choices=["all", "table2"], default="all")
    e.add_argument("--models", default=None, help="take the enrolled models from this database")
    e.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="a match spec value, e.g. confidence=0.9")
    e.add_argument("--oracle", action="store_true",
                   help="a diagnostic: score each grasp's points moved onto the object's true contour (the "
                        "simulator's truth), what perfect sensing would give at the same coverage")
    f = sub.add_parser("frontier", help="how far the decision's settings move top-1 against unknowns rejected",
                       description="Place every stored episode's grasps once, decide again under 1,800 settings of "
                                   "the decision (harness.decision_frontier) and print, as JSON, how many reach 90 "
                                   "and 95 %% on top-1 and unknowns rejected together, the Pareto front and the "
                                   "ceiling (known episodes whose own model leads by likelihood).",
                       epilog="example: python -m harness.zoo_bench frontier --db zoo.sqlite --grasps 3 --oracle")
    f.add_argument("--db", required=True)
    f.add_argument("--grasps", type=int, default=3, help="weigh each episode's ok grasps among the first N")
    f.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="a match spec value the placements are found with, e.g. sigma_floor_mm=0.15")
    f.add_argument("--oracle", action="store_true", help="on perfect points, as evaluate --oracle")
    args = parser.parse_args(argv)
    try:
        if args.command == "build":
            only = args.only.split(",") if args.only else None
            out = build(args.db, args.seeds, args.grasps, args.workers, only, args.first_seed, args.check)
        elif args.command == "frontier":
            if args.grasps < 1:
                parser.error(f"--grasps {args.grasps}: at least 1")
            out = frontier_db(args.db, _spec_from(args, parser), args.grasps, args.oracle)
        else:
            out = _evaluate(args, parser)
    except HarnessError as error:
        parser.exit(2, f"{parser.prog}: error: {error}\n")
    print(json.dumps(out, indent=1))
    return 0


def _evaluate(args, parser: argparse.ArgumentParser) -> dict:
    """``evaluate`` from its arguments; a bad one ends with argparse's one-line error, and a
    database that does not exist is refused rather than created empty."""
    spec = _spec_from(args, parser)
    try:
        grasps = tuple(int(g) for g in args.grasps.split(","))
    except ValueError:
        parser.error(f"--grasps {args.grasps}: comma-separated whole numbers, e.g. 1,3")
    return evaluate_db(args.db, spec, grasps, TABLE_II if args.enrolled == "table2" else None, args.models, args.oracle)


def _spec_from(args, parser: argparse.ArgumentParser) -> MatchSpec:
    """The match spec with ``--set`` applied, once the databases named are known to exist."""
    for path in (args.db, getattr(args, "models", None)):
        if path is not None and not Path(path).is_file():
            parser.error(f"no database at {path}")
    spec = resolve_spec(None).match
    overrides = {}
    for item in args.settings:
        key, _, raw = item.partition("=")
        if key not in {f.name for f in fields(spec)}:
            parser.error(f"--set {item}: the match spec has no {key!r}")
        current = getattr(spec, key)
        try:
            overrides[key] = type(current)(raw) if not isinstance(current, str) else raw
        except ValueError:
            parser.error(f"--set {item}: {key} must be a {type(current).__name__}")
    spec = replace(spec, **overrides)
    spec.validate()
    return spec


if __name__ == "__main__":
    sys.exit(main())
