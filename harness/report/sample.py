"""A synthetic ``ReportData`` with the Table II objects: for tests, demos and looking at figures.

It has every case a report must show: both reconstruction methods, a correct, a wrong and an
'unknown' recognition, trials that did not end ok, Fig. 9 shapes (one with the matcher's
placement) and orientation tracks with and without ground truth. Numbers are made up but of a
plausible size; the random generator is passed in, so the same generator gives the same data.
"""

from __future__ import annotations

import numpy as np

from harness.report.data import AlphaTrack, ReportData, ShapeFigure, TrialRow

OBJECTS = ("cylinder", "ellipse", "object-1")


def contour(name: str, n: int = 240) -> np.ndarray:
    """Table II's shapes (mm), centred on the origin, counter-clockwise."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    if name == "cylinder":
        return 40.0 * np.c_[np.cos(t), np.sin(t)]
    if name == "ellipse":
        return np.c_[37.0 * np.cos(t), 20.0 * np.sin(t)]
    if name == "object-1":  # two circles (r 45 and 20 mm, 40 mm apart) and their common tangents
        both = np.vstack([45.0 * np.c_[np.cos(t), np.sin(t)], [40.0, 0.0] + 20.0 * np.c_[np.cos(t), np.sin(t)]])
        return _hull(both) - [10.0, 0.0]
    raise ValueError(f"no sample contour for {name!r}; known: {', '.join(OBJECTS)}")


def sample_data(rng: np.random.Generator, seeds: int = 3) -> ReportData:
    rows, shapes, tracks = [], [], []
    trial_id = 0
    for k, name in enumerate(OBJECTS):
        for seed in range(seeds):
            trial_id += 1
            status = "dropped" if (name, seed) == ("ellipse", 1) else "ok"
            recognized = {("cylinder", 2): None, ("object-1", 1): "cylinder"}.get((name, seed), name)
            wall = float(rng.uniform(2.0, 4.0))
            for method, scale in (("pose", 0.4), ("paper", 1.1)):
                ok = status == "ok"
                rows.append(TrialRow(
                    id=trial_id, object=name, seed=seed, status=status, recognized=recognized if ok else None,
                    score=float(rng.uniform(0.5, 0.95)) if ok and recognized else None,
                    r2=float(rng.uniform(0.6, 0.9)) if ok and recognized else None,
                    reconstruction_rms_mm=float(scale * (1 + 0.3 * k) * rng.uniform(0.8, 1.2)) if ok else None,
                    method=method, noise="default", wall_s=wall, hand_s=40.0 + 2 * seed,
                    started=f"2026-11-01T03:{trial_id:02d}:00", alpha_error_rms_deg=float(rng.uniform(0.1, 0.5))))
            if seed == 0:
                shapes.append(sample_shape(trial_id, name, recognized, rng, matched=(k == 0)))
                tracks.append(sample_track(trial_id, name, rng, truth=(k != 2)))
    return ReportData(title="Sample report", created="2026-11-01T03:00:00Z", trials=rows, shapes=shapes,
                      tracks=tracks, notes=["harness.report.sample.sample_data(np.random.default_rng(0))"])


def sample_shape(trial_id: int, name: str, recognized: str | None, rng: np.random.Generator,
                 matched: bool = False) -> ShapeFigure:
    """The model put where Fig. 3 puts it (P1_0 at the origin), two noisy arcs around its left and
    right ends as f1 and f2 would sweep them, and their end points as P1..P4."""
    model = contour(name)
    model = model - model[np.argmin(model[:, 0])]
    left, right = np.argmin(model[:, 0]), np.argmax(model[:, 0])
    arcs = []
    for centre in (left, right):
        idx = (centre + np.arange(-10, 11)) % len(model)
        points = np.repeat(model[idx], 6, axis=0)
        arcs.append(points + rng.normal(0.0, 0.3, points.shape))
    f1, f2 = arcs
    extremes = np.array([f1[:6].mean(0), f1[-6:].mean(0), f2[:6].mean(0), f2[-6:].mean(0)])
    placed = model + [0.6, -0.4] if matched else None
    return ShapeFigure(trial_id, name, recognized, model, f1, f2, extremes, placed)


def sample_track(trial_id: int, name: str, rng: np.random.Generator, truth: bool = True) -> AlphaTrack:
    """Three ccw/cw sweeps of +-25 deg, an estimate close to the truth and eq. 8 at about half of it."""
    step = np.arange(300)
    true = 25.0 * (2 / np.pi) * np.arcsin(np.sin(2 * np.pi * step / 100))
    estimate = true + np.cumsum(rng.normal(0.0, 0.05, step.size))
    paper = 0.5 * true + rng.normal(0.0, 0.3, step.size)
    return AlphaTrack(trial_id, name, step, estimate, true if truth else None, paper)


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.round(points, 9)))

    def half(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2 and _turn(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(half(pts) + half(reversed(pts)))


def _turn(o, a, b) -> float:
    """z of the cross product (a - o) x (b - o): positive for a left turn."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
