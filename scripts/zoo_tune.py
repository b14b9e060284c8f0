"""Tune the probabilistic matcher's posterior and novelty settings offline on a zoo database.

    python scripts/zoo_tune.py cache  --db zoo.sqlite --out cache.pkl   # placements once (slow part)
    python scripts/zoo_tune.py sweep  --cache cache.pkl                 # settings x metrics (fast)

The cache keeps each ok trial's best placement per model as raw distances and the per-point
scale parts (bin spread, sensor localisation), so settings that only rescale residuals or
change the posterior are tried without placing again. Tune on the zoo, never on Table II.
"""

from __future__ import annotations

import argparse
import itertools
import json
import pickle
import sys
from dataclasses import replace

import numpy as np

from harness.recognition.likelihood import Placement, best_placements, tempered_log_likelihood
from harness.recognition.match import ModelIndex
from harness.recognition.normals import object_normals
from harness.recognition.posterior import fuse, grasp_evidence
from harness.recognition.signature import signature
from harness.recognition.uncertainty import bin_spread_mm, localisation_mm, point_scales
from harness.recognize import MIN_STEPS, _reconstruction, _sensor
from harness.spec import MatchSpec
from harness.storage.catalog import all_contours
from harness.storage.db import open_db
from harness.storage.store import load_trial
from harness.zoo_bench import score_rows


def cache(db_path: str, out: str, spec: MatchSpec) -> None:
    db = open_db(db_path)
    index = ModelIndex.build(all_contours(db), spec.spacing_mm)
    enrolled = set(index.names)
    objects = {r["id"]: r["object"] for r in db.query("select id, object from episodes")}
    rows = []
    for row in db.query("select id, episode, grasp from trials where episode is not null and status='ok' and steps >= ?"
                        " order by episode, grasp", [MIN_STEPS]):
        trial = load_trial(db, row["id"])
        recon, steps = _reconstruction(trial["steps"], spec.method)
        sig = signature(recon)
        scales = point_scales(recon, spec, _sensor(trial))
        spreads = [bin_spread_mm(p * 1000, a * 1000) for p, a in ((recon.f1, recon.arc1), (recon.f2, recon.arc2))]
        base = localisation_mm(_sensor(trial))
        placed = best_placements(sig, scales, index, spec, object_normals(recon, steps))
        sigma = np.concatenate(scales)
        n1 = len(sig.curve1)
        models = {n: (p.row, p.rotation, p.translation, np.concatenate([p.z1, p.z2]) * sigma,
                      np.concatenate([p.a1, p.a2]) * spec.sigma_normal_deg) for n, p in placed.items()}
        obj = objects[row["episode"]]
        rows.append({"trial": row["id"], "episode": row["episode"], "grasp": row["grasp"], "object": obj,
                     "enrolled": obj in enrolled, "n1": n1, "spreads": spreads, "loc": base, "models": models})
        print(row["id"], obj, len(models), file=sys.stderr, flush=True)
    with open(out, "wb") as f:
        pickle.dump({"rows": rows, "models": index.models}, f)


def evidence_of(row, spec: MatchSpec):
    base = np.hypot(spec.sigma_floor_mm, row["loc"])
    sigma = np.concatenate([np.sqrt(base ** 2 + (spec.spread_weight * s) ** 2) for s in row["spreads"]])
    n1 = row["n1"]
    placements = {}
    for name, (r, rot, tr, dist, angle) in row["models"].items():
        z, a = dist / sigma, angle / spec.sigma_normal_deg
        loglik = tempered_log_likelihood(z, spec) + spec.normal_weight * tempered_log_likelihood(a, spec)
        if spec.normal_weight > 0:
            placements[name] = Placement(name, r, rot, tr, z[:n1], z[n1:], loglik, 0.0, a[:n1], a[n1:])
        else:
            placements[name] = Placement(name, r, rot, tr, z[:n1], z[n1:], loglik, 0.0)
    return grasp_evidence(placements, len(sigma), spec)


def evaluate(data, spec: MatchSpec, max_grasps: int) -> dict:
    by_episode: dict[int, list] = {}
    for row in data["rows"]:
        if row["grasp"] < max_grasps:
            by_episode.setdefault(row["episode"], []).append(row)
    out = []
    for episode, rows in sorted(by_episode.items()):
        evidences = [evidence_of(r, spec) for r in rows]
        for k in range(1, len(evidences) + 1):
            post = fuse(evidences[:k], data["models"], spec)
            if post.confidence >= spec.confidence:
                break
        top, p = post.top
        out.append((rows[0]["object"], rows[0]["enrolled"], post.recognized, post.confidence, top, p, k))
    return score_rows(out)


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("command", choices=["cache", "sweep", "one"])
    parser.add_argument("--db")
    parser.add_argument("--out", default="zoo-cache.pkl")
    parser.add_argument("--cache", default="zoo-cache.pkl")
    parser.add_argument("--grasps", type=int, default=3)
    parser.add_argument("--set", dest="settings", action="append", default=[])
    args = parser.parse_args()
    spec = MatchSpec()
    for item in args.settings:
        key, _, raw = item.partition("=")
        spec = replace(spec, **{key: type(getattr(spec, key))(raw)})
    if args.command == "cache":
        cache(args.db, args.out, spec)
        return 0
    data = pickle.load(open(args.cache, "rb"))
    if args.command == "one":
        for g in (1, args.grasps):
            print(json.dumps({"grasps": g, **evaluate(data, spec, g)}, indent=1))
        return 0
    grid = {"normal_weight": [0.0, 0.5], "points_per_dof": [6.0, 10.0, 15.0], "unknown_z": [2.0, 2.5, 3.0],
            "novelty_max": [8.0, 16.0], "confidence": [0.8, 0.9, 0.95]}
    fixed = {}
    for values in itertools.product(*grid.values()):
        s = replace(spec, **fixed, **dict(zip(grid, values)))
        r1, r3 = evaluate(data, s, 1), evaluate(data, s, args.grasps)
        print(json.dumps({**dict(zip(grid, values)),
                          **{f"g{g}_{k}": r[k] for g, r in ((1, r1), (args.grasps, r3))
                             for k in ("top1_rate", "unknown_rejected_rate", "known_wrongly_unknown_rate")},
                          **{f"g{g}_{k}": r.get("calibration", {}).get(k) for g, r in ((1, r1), (args.grasps, r3))
                             for k in ("gap", "ece")}}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
