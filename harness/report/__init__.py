"""Recognition-accuracy reports: plain data in (``data``), numbers, figures and documents out.

``data`` and ``summary`` need numpy only. ``plots`` and ``document`` (and so ``write_report``)
import matplotlib, which is loaded only when one of them is first used, so the rest of the
package (and a nightly that only compares summaries) does not pay for it.

    from harness.report import ReportData, TrialRow, write_report
    paths = write_report(ReportData(title="Nightly", created=now, trials=rows), "reports/x")
"""

from __future__ import annotations

from harness.report.data import (
    DEFAULT_METHOD,
    METHODS,
    STATUSES,
    UNKNOWN,
    AlphaTrack,
    ReportData,
    ShapeFigure,
    TrialRow,
)
from harness.report.summary import RegressionThresholds, compare, summarise

__all__ = ["DEFAULT_METHOD", "METHODS", "STATUSES", "UNKNOWN", "AlphaTrack", "RegressionThresholds", "ReportData",
           "ShapeFigure", "TrialRow", "compare", "summarise", "write_report"]


def __getattr__(name: str):
    if name == "write_report":
        from harness.report.document import write_report

        return write_report
    raise AttributeError(f"module 'harness.report' has no attribute {name!r}")
