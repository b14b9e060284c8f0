"""The report's figures: each PNG is written, valid, 300 dpi and not blank; the Fig. 9 picture and the
orientation plot hold the artists they promise; an empty report still draws."""

import numpy as np
import pytest
from matplotlib.collections import PathCollection
from PIL import Image

from harness.report import ReportData, plots, style
from harness.report.sample import sample_data, sample_shape, sample_track

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def data():
    return sample_data(np.random.default_rng(7))


def assert_png(path, fig_size_in):
    """A PNG whose pixel size is the figure's size at ``style.DPI``, with something drawn on it."""
    raw = path.read_bytes()
    assert raw[:8] == PNG_SIGNATURE
    with Image.open(path) as image:
        image.verify()
    with Image.open(path) as image:
        width, height = image.size
        colours = image.convert("RGB").getcolors(maxcolors=1 << 20)
    assert np.allclose((width, height), np.asarray(fig_size_in) * style.DPI, atol=1)  # matplotlib truncates
    assert 400 <= width <= 4000 and 300 <= height <= 4000
    assert len(colours) > 20  # white with nothing on it has one colour
    assert 10_000 < len(raw) < 2_000_000


CHARTS = [plots.accuracy_figure, plots.confusion_figure, plots.error_by_object_figure, plots.error_by_method_figure]


@pytest.mark.parametrize("build", CHARTS, ids=lambda f: f.__name__)
def test_every_chart_is_a_valid_png_of_sensible_size(build, data, tmp_path):
    path = plots.plot(build, data, tmp_path / "sub" / "chart.png")
    assert path == tmp_path / "sub" / "chart.png"
    assert_png(path, build(data).get_size_inches())


@pytest.mark.parametrize("build", CHARTS, ids=lambda f: f.__name__)
def test_an_empty_report_still_draws_every_chart(build, tmp_path):
    empty = ReportData("empty", "now", [])
    assert_png(plots.plot(build, empty, tmp_path / "empty.png"), build(empty).get_size_inches())


def test_shape_and_alpha_plots_are_valid_pngs(data, tmp_path):
    for shape in data.shapes:
        path = plots.plot(plots.shape_figure, shape, tmp_path / f"s{shape.trial_id}.png")
        assert_png(path, plots.shape_figure(shape).get_size_inches())
    for track in data.tracks:
        path = plots.plot(plots.alpha_figure, track, tmp_path / f"a{track.trial_id}.png")
        assert_png(path, plots.alpha_figure(track).get_size_inches())


def test_the_same_data_gives_the_same_bytes(data, tmp_path):
    a = plots.plot(plots.confusion_figure, data, tmp_path / "a.png").read_bytes()
    b = plots.plot(plots.confusion_figure, data, tmp_path / "b.png").read_bytes()
    assert a == b


def test_fig9_has_the_model_the_two_fingers_the_extremes_and_the_match():
    shape = sample_shape(3, "ellipse", "ellipse", np.random.default_rng(1), matched=True)
    fig = plots.shape_figure(shape)
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    model = lines["model: ellipse"]
    assert model.get_color() == style.MODEL and model.get_linestyle() == "-"
    assert len(model.get_xdata()) == len(shape.model_contour_mm) + 1  # drawn closed
    assert lines["matched: ellipse"].get_linestyle() == "--"
    scatters = [c for c in ax.collections if isinstance(c, PathCollection)]
    by_label = {c.get_label(): c for c in scatters}
    f1 = by_label[f"reconstructed, f1 ({len(shape.f1_mm)})"]
    f2 = by_label[f"reconstructed, f2 ({len(shape.f2_mm)})"]
    np.testing.assert_allclose(f1.get_offsets(), shape.f1_mm)
    np.testing.assert_allclose(f2.get_offsets(), shape.f2_mm)
    assert tuple(f1.get_facecolor()[0][:3]) != tuple(f2.get_facecolor()[0][:3])
    labels = {t.get_text(): t for t in ax.texts}
    for k in range(4):
        np.testing.assert_allclose(labels[f"P{k + 1}"].xy, shape.extremes_mm[k])
    assert ax.get_aspect() == 1.0
    assert "mm" in ax.get_xlabel() and "mm" in ax.get_ylabel()
    legend_texts = {t.get_text() for t in fig.legends[0].get_texts()}
    assert {"model: ellipse", "matched: ellipse", "extreme points P1..P4"} <= legend_texts


def test_fig9_without_a_model_or_a_match_draws_only_the_points():
    shape = sample_shape(3, "ellipse", None, np.random.default_rng(1))
    bare = type(shape)(shape.trial_id, shape.object, None, None, shape.f1_mm, shape.f2_mm, shape.extremes_mm)
    ax = plots.shape_figure(bare).axes[0]
    assert not [line for line in ax.get_lines() if line.get_label().startswith(("model", "matched"))]
    assert len([c for c in ax.collections if isinstance(c, PathCollection)]) == 2


def test_alpha_plot_shows_truth_estimate_and_eq8_and_their_errors():
    track = sample_track(1, "cylinder", np.random.default_rng(2))
    fig = plots.alpha_figure(track)
    top, bottom = fig.axes
    labels = [line.get_label() for line in top.get_lines()]
    rms = np.sqrt(np.mean((track.alpha_deg - track.true_alpha_deg) ** 2))
    assert labels[0] == "true (simulator)" and labels[1] == f"estimate, RMS error {rms:.2f}°"
    assert labels[2].startswith("eq. 8 estimate, RMS error ")
    assert top.get_lines()[2].get_color() == style.PAPER_ESTIMATE
    np.testing.assert_allclose(top.get_lines()[0].get_ydata(), track.true_alpha_deg)
    np.testing.assert_allclose(bottom.get_lines()[0].get_ydata(), track.alpha_deg - track.true_alpha_deg)
    assert "deg" in top.get_ylabel() and "step" in bottom.get_xlabel().lower()


def test_alpha_plot_without_truth_has_one_panel():
    track = sample_track(1, "cylinder", np.random.default_rng(2), truth=False)
    fig = plots.alpha_figure(track)
    assert len(fig.axes) == 1
    assert [line.get_label() for line in fig.axes[0].get_lines()] == ["estimate", "eq. 8 estimate"]


def test_accuracy_bars_and_confusion_cells_carry_the_summary_numbers(data):
    from harness.report import summarise

    s = summarise(data)
    ax = plots.accuracy_figure(data).axes[0]
    heights = [p.get_height() for p in ax.patches]
    assert heights == pytest.approx([100 * b["accuracy"] for b in s["objects"].values()])
    ax = plots.confusion_figure(data).axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()][-1] == "unknown"
    cells = [int(t.get_text()) for t in ax.texts]
    assert cells == [c for r in s["confusion"]["counts"] for c in r]
