"""Every report figure in all formats: a 300 dpi PNG with SVG and PDF copies beside it (the same
bytes for the same data), written by the one ``style.save``; Fig. 9's points over the model line."""

import json
from pathlib import Path

import numpy as np
from matplotlib.collections import PathCollection

from harness.report import plots, style
from harness.report.sample import sample_data, sample_shape
from conftest import run_cli

SIGNATURES = {".png": b"\x89PNG\r\n\x1a\n", ".svg": b"<?xml", ".pdf": b"%PDF-"}


def test_harness_report_writes_svg_and_pdf_beside_every_png(capsys, tmp_path):
    status, _, err = run_cli(capsys, "trial", "--object", "cylinder", "--cycles", "1", "--json")
    assert status == 0, err
    status, out, err = run_cli(capsys, "report", "--out", str(tmp_path / "r"), "--json")
    assert status == 0, err
    figures = Path(json.loads(out)["folder"]) / "figures"
    pngs = sorted(figures.glob("*.png"))
    assert len(pngs) >= 5  # four charts, and the trial's Fig. 9 or its orientation track
    for png in pngs:
        for suffix, signature in SIGNATURES.items():
            assert png.with_suffix(suffix).read_bytes()[:len(signature)] == signature, png.with_suffix(suffix)
    assert sorted(p.suffix for p in figures.iterdir()) == sorted([".png", ".svg", ".pdf"] * len(pngs))


def test_vector_copies_are_the_same_bytes_for_the_same_data(tmp_path):
    data = sample_data(np.random.default_rng(3))
    a = plots.plot(plots.accuracy_figure, data, tmp_path / "a" / "chart.png")
    b = plots.plot(plots.accuracy_figure, data, tmp_path / "b" / "chart.png")
    for one, other in zip(style.vector_paths(a), style.vector_paths(b)):
        assert one.read_bytes() == other.read_bytes()
    width_in, height_in = plots.accuracy_figure(data).get_size_inches()
    svg = style.vector_paths(a)[0].read_text()
    assert f'width="{width_in * 72:g}pt" height="{height_in * 72:g}pt"' in svg  # the figure's own size, as vectors


def test_fig9_draws_the_reconstructed_points_over_the_model_line_and_wider_than_it():
    shape = sample_shape(2, "cylinder", "cylinder", np.random.default_rng(4), matched=True)
    ax = plots.shape_figure(shape).axes[0]
    model = next(line for line in ax.get_lines() if line.get_label().startswith("model"))
    points = [c for c in ax.collections if isinstance(c, PathCollection)]
    assert len(points) == 2
    for cloud in points:
        assert cloud.get_zorder() > model.get_zorder()
        diameter_pt = np.sqrt(cloud.get_sizes()[0])  # a marker's area is given in points^2
        assert diameter_pt > 2 * model.get_linewidth()
