"""write_report: the folder's files, report.md's trial table and figure links, and an index.html that
is self-contained (every image inline, nothing fetched) with every piece of text escaped."""

import base64
import html
import json
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from harness.report import ReportData, TrialRow, summarise, write_report
from harness.report.sample import sample_data

FIGURE_KEYS = {"accuracy", "confusion", "error_by_object", "error_by_method", "reliability", "grasps"}


@pytest.fixture(scope="module")
def data():
    return sample_data(np.random.default_rng(3))


@pytest.fixture(scope="module")
def written(data, tmp_path_factory):
    return write_report(data, tmp_path_factory.mktemp("report") / "nightly" / "run")


class Tags(HTMLParser):
    """Every start tag with its attributes, and the text of <style> elements."""

    def __init__(self):
        super().__init__()
        self.tags, self.styles, self._in_style = [], [], False

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        self._in_style = tag == "style"

    def handle_endtag(self, tag):
        self._in_style = False

    def handle_data(self, text):
        if self._in_style:
            self.styles.append(text)


def parse(path: Path) -> Tags:
    tags = Tags()
    tags.feed(path.read_text(encoding="utf-8"))
    return tags


def test_the_folder_has_every_file_and_summary_json_is_summarise(data, written):
    expected = {"summary", "report_md", "index_html", *FIGURE_KEYS, *(f"shape_{s.trial_id}" for s in data.shapes),
                *(f"alpha_{t.trial_id}" for t in data.tracks)}
    assert set(written) == expected
    assert all(path.is_file() and path.stat().st_size > 0 for path in written.values())
    assert json.loads(written["summary"].read_text()) == summarise(data)


def test_report_md_lists_every_trial_and_links_existing_figures(data, written):
    text = written["report_md"].read_text(encoding="utf-8")
    table = text.split("## Trials", 1)[1].split("\n## ", 1)[0]
    rows = [line.split("|")[1:-1] for line in table.splitlines() if line.startswith("| ") and "---" not in line]
    header, body = rows[0], rows[1:]
    assert [c.strip() for c in header][:3] == ["id", "object", "method"]
    listed = sorted((int(r[0]), r[2].strip()) for r in body)
    assert listed == sorted((t.id, t.method) for t in data.trials)
    links = [part.split(")", 1)[0] for part in text.split("](")[1:]]
    assert len(links) == len(written) - 3  # one per PNG
    assert all((written["report_md"].parent / link).is_file() for link in links)
    assert "- Accuracy: " in text


def test_index_html_is_self_contained(written):
    page = parse(written["index_html"])
    images = [attrs for tag, attrs in page.tags if tag == "img"]
    assert len(images) == len(written) - 3
    for attrs in images:
        assert attrs["src"].startswith("data:image/png;base64,")
        assert base64.b64decode(attrs["src"].split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
        assert attrs["alt"]
    assert not [t for t, _ in page.tags if t in ("script", "link", "iframe", "object", "embed")]
    for tag, attrs in page.tags:
        for name in ("src", "href", "srcset", "poster", "data"):
            assert name not in attrs or attrs[name].startswith("data:"), (tag, name)
    assert page.styles and "url(" not in "".join(page.styles) and "@import" not in "".join(page.styles)
    csp = [a for t, a in page.tags if t == "meta" and a.get("http-equiv") == "Content-Security-Policy"]
    assert csp and "default-src 'none'" in csp[0]["content"]


def test_html_and_markdown_show_the_same_trial_table(data, written):
    html_text = written["index_html"].read_text(encoding="utf-8")
    last_table = html_text.rsplit("<table>", 1)[1].split("</table>", 1)[0]
    html_rows = [[html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", tr)]
                 for tr in re.findall(r"<tr[^>]*>(.*?)</tr>", last_table) if "<td" in tr]
    md = written["report_md"].read_text(encoding="utf-8").split("## Trials", 1)[1]
    md_rows = [[re.sub(r"\\(.)", r"\1", c.strip()) for c in line.split(" | ")]
               for line in md.splitlines() if line.startswith("| ") and "---" not in line][1:]
    md_rows = [[r[0].removeprefix("| "), *r[1:-1], r[-1].removesuffix(" |")] for r in md_rows]
    assert html_rows == md_rows
    assert len(html_rows) == len(data.trials)


def test_text_from_users_is_escaped_everywhere(tmp_path):
    nasty = '<img src=x onerror="alert(1)">&co'
    row = TrialRow(id=1, object=nasty, seed=0, status="ok", recognized="a|b", score=None, r2=None,
                   reconstruction_rms_mm=0.5, method="pose", noise="<b>", wall_s=1.0, hand_s=1.0, started="now")
    paths = write_report(ReportData(title="<script>alert('t')</script>", created="now", trials=[row],
                                    notes=["<script>alert(2)</script>", "a | b"]), tmp_path)
    html_text = paths["index_html"].read_text(encoding="utf-8")
    assert "<script" not in html_text and "onerror=\"" not in html_text
    assert "&lt;img src=x onerror=&quot;alert(1)&quot;&gt;&amp;co" in html_text
    assert "&lt;script&gt;alert(2)&lt;/script&gt;" in html_text
    images = [attrs for tag, attrs in parse(paths["index_html"]).tags if tag == "img"]
    assert all(a["src"].startswith("data:") for a in images)
    md = paths["report_md"].read_text(encoding="utf-8")
    assert "\\<script\\>" in md and "a\\|b" in md  # no raw HTML, no broken table cell
    trial_lines = [line for line in md.splitlines() if line.startswith("| 1 |")]
    assert len(trial_lines) == 1 and trial_lines[0].count(" | ") == 11  # 12 cells, the pipe inside escaped


def test_a_report_can_be_rewritten_in_place(data, written):
    again = write_report(data, written["summary"].parent)
    assert again["summary"].read_text() == written["summary"].read_text()
    assert again["accuracy"].read_bytes() == written["accuracy"].read_bytes()
