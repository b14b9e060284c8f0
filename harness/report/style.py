"""One look for every report figure: fonts, colours, size, and how a figure is saved.

Figures are built as ``matplotlib.figure.Figure`` objects with an Agg canvas attached, never
through pyplot: no window can open, no global figure list grows in a long nightly, and the
caller's own matplotlib backend (a notebook's, say) is left alone.

Colours are fixed by role so that a reader learns them once: each object keeps its colour in
every chart, each method its own, and the Fig. 9 picture follows the paper (model blue,
reconstruction red) with f2's points a dark blue that stands apart from the light blue model,
and the points drawn over the model line, larger than it is wide.
The object palette is Okabe and Ito's, which stays distinct under the common colour blindnesses.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import matplotlib as mpl
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

DPI = 300
#: Written beside every PNG, by ``save``.
VECTOR_FORMATS = ("svg", "pdf")
_NO_STAMPS = {"svg": {"Date": None, "Creator": None}, "pdf": {"CreationDate": None, "Producer": None, "Creator": None}}
#: Okabe-Ito, without its yellow (too pale on white) and black (kept for medians and labels).
OBJECT_COLOURS = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#8C6D31", "#7F7F7F")
METHOD_COLOURS = {"pose": "#0072B2", "paper": "#E69F00", "paper-eq8": "#CC79A7", "smooth": "#009E73"}
MODEL = "#8EC3EA"  # the true model contour: a light blue line
MATCHED = "#333333"  # the recognised model where the matcher placed it: dark grey, dashed
F1 = "#D62728"  # finger f1's reconstructed points: red (paper Figs. 6 and 9)
F2 = "#0B2E6B"  # finger f2's: dark blue markers
#: Fig. 9's drawing order and sizes: the reconstructed points lie over the model line (a higher
#: zorder, markers wider than the line), the extreme points over both.
MODEL_ZORDER, MATCHED_ZORDER, POINTS_ZORDER, EXTREMES_ZORDER = 1, 2, 3, 4
MODEL_LINEWIDTH = 1.8  # points
POINT_SIZE = 20  # marker area, points^2: about 4.5 pt across, 2.5 times the model line's width
TRUE_ALPHA = "#000000"
ESTIMATE = "#0072B2"
PAPER_ESTIMATE = "#8C8C8C"

RC = {
    "font.family": "DejaVu Sans", "font.size": 10, "axes.titlesize": 11, "axes.titleweight": "bold",
    "axes.labelsize": 10, "xtick.labelsize": 9, "ytick.labelsize": 9, "legend.fontsize": 9,
    "legend.frameon": False, "axes.spines.top": False, "axes.spines.right": False,
    "axes.grid": True, "grid.color": "#DDDDDD", "grid.linewidth": 0.6, "axes.axisbelow": True,
    "lines.linewidth": 1.5, "savefig.dpi": DPI, "svg.hashsalt": "harness",
}


def object_colours(names) -> dict[str, str]:
    return {name: OBJECT_COLOURS[i % len(OBJECT_COLOURS)] for i, name in enumerate(names)}


@contextmanager
def styled():
    """Apply ``RC`` while a figure is built and saved (artists read rcParams when created)."""
    with mpl.rc_context(RC):
        yield


def new_figure(width_in: float = 6.4, height_in: float = 4.0) -> Figure:
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def vector_paths(png: Path) -> list[Path]:
    """Where ``save`` puts the vector copies of the figure whose PNG is ``png``."""
    return [Path(png).with_suffix(f".{fmt}") for fmt in VECTOR_FORMATS]


def save(fig: Figure, path) -> Path:
    """Write ``fig`` as a PNG at ``DPI`` to ``path`` and, beside it, as SVG and PDF (same name):
    the PNG for pages, the vector files for papers and slides. The one way every report figure
    is written, so a new figure gets all formats by calling it. No software or date stamps (and
    SVG ids from a fixed salt), so the same data gives the same bytes. Returns the PNG's path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with styled():
        fig.savefig(path, format="png", dpi=DPI, metadata={"Software": None}, facecolor="white")
        for fmt, vector in zip(VECTOR_FORMATS, vector_paths(path)):
            fig.savefig(vector, format=fmt, metadata=_NO_STAMPS[fmt], facecolor="white")
    return path


def no_data(ax, text: str = "no data") -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="#777777", fontsize=11)
