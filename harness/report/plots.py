"""The report's figures, as a researcher would put them in a paper.

Each ``*_figure`` function builds and returns a ``Figure`` (so tests and notebooks can look at
its artists), and ``plot(figure, value, path)`` saves one as a 300 dpi PNG with SVG and PDF
copies beside it (``style.save``) and returns the PNG's path. They read only
``harness.report.data`` values. Accuracy, confusion and errors count ok trials only, like
``summary.summarise``, and use its headline method unless a chart compares methods; every
title says which. An empty input still gives a figure, one that says "no data", so a nightly
whose trials all failed still has a complete report.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from harness.report import style
from harness.report.data import METHODS, AlphaTrack, ReportData, ShapeFigure
from harness.report.summary import confusion, primary_method, summarise

ERROR_LABEL = "Reconstruction error, RMS (mm)"
#: Fewer values than this get points and a median bar, not a box.
MIN_BOX = 5
_MEDIAN = Line2D([], [], color="black", linewidth=1.6, label="median")


def accuracy_figure(data: ReportData) -> Figure:
    """Bars of per-object accuracy (%), each labelled correct/ok, ticks giving n and the not-ok."""
    summary = summarise(data)
    objects, colours = summary["objects"], style.object_colours(data.objects)
    with style.styled():
        fig = style.new_figure(max(4.5, 1.2 * len(objects) + 2.2), 4.0)
        ax = fig.add_subplot()
        _title(fig, ax, "Recognition accuracy per object", f"{summary['method']} reconstruction, ok trials")
        if not objects:
            style.no_data(ax)
            return fig
        for i, (name, block) in enumerate(objects.items()):
            if block["accuracy"] is None:  # no bar at all: a placeholder bar would read as a value
                ax.text(i, 2, "no ok\ntrials", ha="center", va="bottom", color="#777777")
                continue
            height = 100 * block["accuracy"]
            ax.bar(i, height, width=0.6, color=colours[name], zorder=2)
            inside = height >= 15  # the count sits inside a tall bar, above a short one
            ax.text(i, height - 2 if inside else height + 1.5, f"{block['correct']}/{block['ok']}", ha="center",
                    va="top" if inside else "bottom", color="white" if inside else "black", fontweight="bold",
                    zorder=3)
        overall = summary["totals"]["accuracy"]
        if overall is not None:
            ax.axhline(100 * overall, color="#444444", linestyle="--", linewidth=1, zorder=1)
            ax.text(1.01, 100 * overall, f"all\n{overall:.0%}", ha="left", va="center", color="#444444", fontsize=9,
                    transform=ax.get_yaxis_transform())  # beside the axes, where no bar can hide it
        _object_ticks(ax, [_count_label(name, b) for name, b in objects.items()])
        ax.set_ylim(0, 112)
        ax.set_yticks(range(0, 101, 20))
        ax.set_ylabel("Recognition accuracy (%)")
        ax.grid(axis="x", visible=False)
    return fig


def confusion_figure(data: ReportData) -> Figure:
    """True object x recognised label: counts in the cells, colour the fraction of the row."""
    method = primary_method(data.trials)
    true, recognised, counts = confusion(data.trials, method)
    counts = np.array(counts, dtype=int).reshape(len(true), len(recognised))
    with style.styled():
        fig = style.new_figure(max(4.8, 1.05 * len(recognised) + 3.0), max(3.2, 0.75 * len(true) + 2.0))
        ax = fig.add_subplot()
        _title(fig, ax, "Confusion matrix", f"{method} reconstruction, ok trials")
        if not true:
            style.no_data(ax)
            return fig
        totals = counts.sum(axis=1, keepdims=True)
        share = np.divide(counts, totals, out=np.zeros(counts.shape), where=totals > 0)
        empty = np.broadcast_to(totals == 0, counts.shape)  # an object with no ok trial: a grey row
        cmap = mpl.colormaps["Blues"].with_extremes(bad="#EEEEEE")
        image = ax.imshow(np.ma.masked_array(share, empty), cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto")
        for (i, j), count in np.ndenumerate(counts):
            colour = "white" if share[i, j] > 0.55 else ("#000000" if count else "#AAAAAA")
            ax.text(j, i, "–" if empty[i, j] else str(count), ha="center", va="center", color=colour, fontsize=11)
        ax.set_xticks(range(len(recognised)), recognised, rotation=30 if max(map(len, recognised)) > 7 else 0,
                      ha="right" if max(map(len, recognised)) > 7 else "center")
        ax.set_yticks(range(len(true)), [f"{t}\n(n = {n})" for t, n in zip(true, totals[:, 0])])
        ax.set_xticks(np.arange(len(recognised) + 1) - 0.5, minor=True)
        ax.set_yticks(np.arange(len(true) + 1) - 0.5, minor=True)
        ax.grid(which="major", visible=False)
        ax.grid(which="minor", color="white", linewidth=2)
        ax.tick_params(which="both", length=0)
        for spine in ax.spines.values():
            spine.set_visible(False)
        ax.set_xlabel("Recognised as")
        ax.set_ylabel("True object")
        fig.colorbar(image, ax=ax, label="Fraction of the row's trials", shrink=0.9)
    return fig


def error_by_object_figure(data: ReportData) -> Figure:
    """A box per object of its trials' reconstruction RMS error, every trial drawn as a point
    (under ``MIN_BOX`` trials, only the points and their median)."""
    method = primary_method(data.trials)
    names, colours = data.objects, style.object_colours(data.objects)
    values = [_errors(data, name, method) for name in names]
    with style.styled():
        fig = style.new_figure(max(4.5, 1.2 * len(names) + 2.2), 4.0)
        ax = fig.add_subplot()
        _title(fig, ax, "Reconstruction error per object", f"{method} reconstruction, ok trials")
        if not any(values):
            style.no_data(ax, "no reconstruction error measured")
        rng = np.random.default_rng(0)  # only spreads the points sideways; fixed so reruns match
        for i, (name, vals) in enumerate(zip(names, values)):
            _box(ax, i, vals, colours[name], 0.55, rng)
        _object_ticks(ax, [f"{name}\n(n = {len(v)})" for name, v in zip(names, values)])
        if any(values):  # above the axes: inside, it covers a box whichever corner it takes
            ax.legend(handles=[_MEDIAN], loc="lower right", bbox_to_anchor=(1.0, 1.0), borderaxespad=0.2)
        _error_axis(ax)
    return fig


def error_by_method_figure(data: ReportData) -> Figure:
    """Per object, every reconstruction method's errors side by side (``METHODS``' order)."""
    names = data.objects
    methods = [m for m in METHODS if any(r.method == m for r in data.trials)]
    with style.styled():
        fig = style.new_figure(max(5.0, 1.5 * len(names) + 2.2), 4.0)
        ax = fig.add_subplot()
        _title(fig, ax, "Reconstruction error by method", f"{', '.join(methods) or 'no'} reconstruction, ok trials")
        if not any(_errors(data, name, m) for name in names for m in methods):
            style.no_data(ax, "no reconstruction error measured")
        rng = np.random.default_rng(0)
        width = 0.8 / max(len(methods), 1)
        for i, name in enumerate(names):
            for k, method in enumerate(methods):
                offset = (k - (len(methods) - 1) / 2) * width
                _box(ax, i + offset, _errors(data, name, method), style.METHOD_COLOURS[method], 0.85 * width, rng)
        _object_ticks(ax, names)
        handles = [Line2D([], [], marker="o", linestyle="none", markersize=6, color=style.METHOD_COLOURS[m],
                          label=f"{m} (n = {sum(len(_errors(data, n, m)) for n in names)})") for m in methods]
        if handles:
            ax.legend(handles=[*handles, _MEDIAN], title="method", loc="upper left", bbox_to_anchor=(1.0, 1.0))
        _error_axis(ax)
    return fig


def shape_figure(shape: ShapeFigure) -> Figure:
    """Fig. 9 for one trial: the model (light blue line), the f1 (red) and f2 (dark blue) points,
    the extremes P1..P4 and, dashed, the recognised model where the matcher placed it."""
    with style.styled():
        fig = style.new_figure(5.6, 5.6)
        ax = fig.add_subplot()
        if shape.model_contour_mm is not None and len(shape.model_contour_mm):
            closed = _closed(shape.model_contour_mm)
            ax.plot(closed[:, 0], closed[:, 1], color=style.MODEL, linewidth=style.MODEL_LINEWIDTH,
                    solid_capstyle="round", label=f"model: {shape.object}", zorder=style.MODEL_ZORDER)
        if shape.matched_contour_mm is not None and len(shape.matched_contour_mm):
            closed = _closed(shape.matched_contour_mm)
            ax.plot(closed[:, 0], closed[:, 1], color=style.MATCHED, linestyle="--", linewidth=1.2,
                    label=f"matched: {shape.recognized or 'unknown'}", zorder=style.MATCHED_ZORDER)
        for points, colour, finger in ((shape.f1_mm, style.F1, "f1"), (shape.f2_mm, style.F2, "f2")):
            ax.scatter(points[:, 0], points[:, 1], s=style.POINT_SIZE, color=colour, edgecolors="white",
                       linewidths=0.3, label=f"reconstructed, {finger} ({len(points)})", zorder=style.POINTS_ZORDER)
        _extremes(ax, shape)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("z (mm)")
        verdict = shape.recognized or "unknown"
        mark = "correct" if shape.correct else "wrong"
        _title(fig, ax, f"Trial {shape.trial_id}: {shape.object}", f"recognised as {verdict} ({mark})")
        fig.legend(loc="outside lower center", ncols=2, markerscale=1.6)
    return fig


def alpha_figure(track: AlphaTrack) -> Figure:
    """The object's orientation over the steps: truth (black), the trial's estimate (blue), the
    eq. 8 estimate (grey, dashed); below, each estimate's error when the truth is known. One
    legend above the plot serves both panels (same colours), with each estimate's RMS error:
    inside, any corner would cover a sweep of the curves."""
    truth = track.true_alpha_deg
    with style.styled():
        fig = style.new_figure(6.4, 4.8 if truth is not None else 3.6)
        if truth is not None:
            ax, err = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
        else:
            ax, err = fig.add_subplot(), None
        suffix = "" if truth is not None else " (no ground truth)"
        fig.suptitle(f"Trial {track.trial_id} ({track.object}): object orientation α{suffix}", fontweight="bold",
                     fontsize=11)
        if not track.step.size:
            style.no_data(ax)
        if truth is not None:
            ax.plot(track.step, truth, color=style.TRUE_ALPHA, linewidth=2.2, label="true (simulator)")
        paper = track.reported == "paper"
        for values, colour, dash, name in ((track.alpha_deg, style.ESTIMATE, "--" if paper else "-",
                                            "rolling estimate" if paper else "estimate"),
                                           (track.alpha_paper_deg, style.PAPER_ESTIMATE, "-" if paper else "--",
                                            "eq. 8 estimate (reported)" if paper else "eq. 8 estimate")):
            label = name
            if truth is not None:
                diff = values - truth
                label += f", RMS error {float(np.sqrt(np.mean(diff ** 2))):.2f}°" if diff.size else ""
                err.plot(track.step, diff, color=colour, linestyle=dash, linewidth=1.2)
            ax.plot(track.step, values, color=colour, linestyle=dash, linewidth=1.4 if dash == "-" else 1.2,
                    label=label)
        ax.set_ylabel("α (deg)")
        ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.01), ncols=3 if truth is None else 2, borderaxespad=0.0,
                  handlelength=2.2, columnspacing=1.2)
        bottom = ax if err is None else err
        bottom.set_xlabel("Manipulation step")
        if err is not None:
            err.axhline(0.0, color="#555555", linewidth=0.8)
            err.set_ylabel("estimate − true (deg)")
    return fig


def reliability_figure(data: ReportData) -> Figure:
    """The reliability diagram: per confidence bin, the share of answers that were right,
    against the diagonal a calibrated matcher follows; each bin's count is written on it."""
    rec = summarise(data)["recognition"]["calibration"]
    with style.styled():
        fig = style.new_figure(4.8, 4.4)
        ax = fig.add_subplot()
        ece = "–" if rec["ece"] is None else f"{rec['ece']:.3f}"
        _title(fig, ax, "Reliability of the stated confidence", f"ok trials with a confidence, ECE {ece}")
        ax.plot([0, 1], [0, 1], color="#888888", linestyle="--", linewidth=1, label="calibrated")
        if not rec["bins"]:
            style.no_data(ax, "no confidence stated (paper matcher)")
        for b in rec["bins"]:
            ax.bar((b["low"] + b["high"]) / 2, b["share_right"], width=(b["high"] - b["low"]) * 0.9,
                   color="#4c72b0", alpha=0.8, zorder=2)
            ax.plot(b["mean_confidence"], b["share_right"], "o", color="black", markersize=4, zorder=3)
            ax.text((b["low"] + b["high"]) / 2, min(b["share_right"] + 0.02, 1.02), str(b["count"]), ha="center",
                    va="bottom", fontsize=8)
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.1)
        ax.set_xlabel("Stated confidence")
        ax.set_ylabel("Share right")
    return fig


def grasps_figure(data: ReportData) -> Figure:
    """Accuracy (%) against the number of grasps a result fused, each point labelled
    correct/ok."""
    by_grasps = summarise(data)["recognition"]["by_grasps"]
    with style.styled():
        fig = style.new_figure(4.8, 3.8)
        ax = fig.add_subplot()
        _title(fig, ax, "Accuracy against grasps", "ok trials; an episode's fused result counts once")
        if not by_grasps:
            style.no_data(ax)
            return fig
        n = [int(k) for k in by_grasps]
        acc = [100 * v["accuracy"] for v in by_grasps.values()]
        ax.plot(n, acc, "o-", color="#4c72b0", zorder=2)
        for x, y, v in zip(n, acc, by_grasps.values()):
            ax.text(x, y + 2, f"{v['correct']}/{v['ok']}", ha="center", va="bottom", fontsize=9)
        ax.set_xticks(n)
        ax.set_xlim(min(n) - 0.5, max(n) + 0.5)
        ax.set_ylim(0, 112)
        ax.set_xlabel("Grasps fused")
        ax.set_ylabel("Recognition accuracy (%)")
    return fig


def plot(figure: Callable[[Any], Figure], value, path) -> Path:
    """Draw ``figure(value)`` (one of the ``*_figure`` functions) and write it to ``path`` as PNG."""
    return style.save(figure(value), path)


def _count_label(name: str, block: dict) -> str:
    extra = f", {block['not_ok']} not ok" if block["not_ok"] else ""
    return f"{name}\n(n = {block['n']}{extra})"


def _errors(data: ReportData, name: str, method: str) -> list[float]:
    return [r.reconstruction_rms_mm for r in data.trials
            if r.object == name and r.method == method and r.ok and r.reconstruction_rms_mm is not None]


def _box(ax, position: float, values: list[float], colour: str, width: float, rng) -> None:
    if not values:
        ax.text(position, 0.02, "none", ha="center", va="bottom", color="#777777", fontsize=9,
                transform=ax.get_xaxis_transform())
        return
    jitter = rng.uniform(-0.3, 0.3, len(values)) * width
    ax.scatter(position + jitter, values, s=22, color=colour, edgecolors="white", linewidths=0.5, zorder=3)
    if len(values) < MIN_BOX:  # quartiles of two or three values mean nothing: show the median only
        ax.hlines(np.median(values), position - width / 2, position + width / 2, color="black", linewidth=1.6,
                  zorder=4)
        return
    parts = ax.boxplot([values], positions=[position], widths=width, showfliers=False, patch_artist=True,
                       medianprops={"color": "black", "linewidth": 1.6},
                       whiskerprops={"color": colour}, capprops={"color": colour})
    for box in parts["boxes"]:
        box.set(facecolor=colour, alpha=0.3, edgecolor=colour)


def _title(fig, ax, main: str, detail: str) -> None:
    """A bold title over the figure and a grey line below it saying what was counted."""
    fig.suptitle(main, fontweight="bold", fontsize=11)
    ax.set_title(detail, fontsize=9, color="#555555", fontweight="normal")


def _object_ticks(ax, labels: list[str]) -> None:
    """One tick per object; long or many names are slanted so they do not run into each other."""
    slant = len(labels) > 6 or max((len(line) for t in labels for line in t.splitlines()), default=0) > 18
    ax.set_xticks(range(len(labels)), labels, rotation=30 if slant else 0, ha="right" if slant else "center")
    ax.set_xlim(-0.6, len(labels) - 0.4)


def _error_axis(ax) -> None:
    ax.set_ylim(bottom=0)
    ax.set_ylabel(ERROR_LABEL)
    ax.grid(axis="x", visible=False)


def _closed(points: np.ndarray) -> np.ndarray:
    return points if np.allclose(points[0], points[-1]) else np.vstack([points, points[:1]])


def _extremes(ax, shape: ShapeFigure) -> None:
    """P1..P4 as ringed markers, each label pushed away from the reconstruction's centre."""
    cloud = np.vstack([shape.f1_mm, shape.f2_mm, shape.extremes_mm])
    centre = cloud.mean(axis=0)
    ax.plot([], [], marker="o", markersize=8, markerfacecolor="white", markeredgecolor="#444444", markeredgewidth=1.8,
            linestyle="none", label="extreme points P1..P4")
    for k, point in enumerate(shape.extremes_mm):
        colour = style.F1 if k < 2 else style.F2
        ax.plot(*point, marker="o", markersize=8, markerfacecolor="white", markeredgecolor=colour,
                markeredgewidth=1.8, linestyle="none", zorder=style.EXTREMES_ZORDER)
        away = point - centre
        away = away / np.linalg.norm(away) if np.linalg.norm(away) > 1e-9 else np.array([0.0, 1.0])
        ax.annotate(f"P{k + 1}", point, xytext=12 * away, textcoords="offset points", ha="center", va="center",
                    fontsize=10, fontweight="bold", color=colour, zorder=style.EXTREMES_ZORDER + 1)


__all__ = ["accuracy_figure", "alpha_figure", "confusion_figure", "error_by_method_figure", "error_by_object_figure",
           "plot", "shape_figure"]
