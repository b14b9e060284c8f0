"""index.html opened in a real headless Chromium: every image decodes at its PNG's size, nothing is
fetched, and the page breaks no rule of its own Content-Security-Policy.

Playwright (from PyPI) drives the system Chromium (Debian's ``chromium`` package, /usr/bin/chromium,
or the browser named by HARNESS_CHROMIUM); Playwright's own browser download is never used, since
it cannot work here. Without Playwright or a Chromium the test skips and says what to install,
except when HARNESS_REQUIRE_BROWSER is set (``.ci/run`` sets it once it has installed Chromium),
where it fails instead: this is the issue's real-browser check, and CI must not pass it by skipping.
"""

import os
import shutil

import numpy as np
import pytest
from PIL import Image

from harness.report import write_report
from harness.report.sample import sample_data

#: As this machine's own Chromium check starts it: no sandbox as root, no GPU, and no background
#: connections, which the closed network would refuse.
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]

IMAGES_JS = """() => Promise.all(Array.from(document.images).map(async (img) => {
    try { await img.decode(); } catch (e) {}
    return {alt: img.alt, complete: img.complete, width: img.naturalWidth, height: img.naturalHeight,
            shown: img.getBoundingClientRect().width};
}))"""


def chromium_path() -> str | None:
    for name in (os.environ.get("HARNESS_CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name) if name else None
        if found:
            return found
    return None


def missing(reason: str):
    if os.environ.get("HARNESS_REQUIRE_BROWSER"):
        pytest.fail(f"{reason}; HARNESS_REQUIRE_BROWSER is set, so the real-browser check must run")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing("playwright is not installed (pip install playwright; no browser download is needed)")
    executable = chromium_path()
    if executable is None:
        missing("no Chromium found (apt-get install chromium, or set HARNESS_CHROMIUM to a Chromium binary)")
    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=executable, headless=True, args=FLAGS)
        yield chromium
        chromium.close()


def test_index_html_renders_in_chromium_with_every_image_loaded(browser, tmp_path):
    data = sample_data(np.random.default_rng(11))
    paths = write_report(data, tmp_path / "report")
    pngs = {key: path for key, path in paths.items() if path.suffix == ".png"}
    widths = sorted(Image.open(path).size[0] for path in pngs.values())
    page_file = tmp_path / "elsewhere" / "index.html"
    page_file.parent.mkdir()
    shutil.move(paths["index_html"], page_file)
    shutil.rmtree(tmp_path / "report")  # the page alone, with no figures beside it

    page = browser.new_page(viewport={"width": 1280, "height": 900})
    requests, errors = [], []
    page.on("request", lambda request: requests.append(request.url))
    page.on("console", lambda message: errors.append(message.text) if message.type == "error" else None)
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(page_file.as_uri(), wait_until="load")

    images = page.evaluate(IMAGES_JS)
    assert len(images) == len(pngs)
    broken = [i["alt"] for i in images if not (i["complete"] and i["width"] > 0 and i["height"] > 0)]
    assert broken == []
    assert sorted(i["width"] for i in images) == widths  # decoded at the PNGs' own pixel size
    assert all(i["shown"] > 100 for i in images)  # laid out, not collapsed
    assert [url for url in requests if not url.startswith("data:") and url != page_file.as_uri()] == []
    assert errors == []  # a blocked resource would show as a CSP violation here
    assert page.title() == data.title
    assert page.locator("table").last.locator("tbody tr").count() == len(data.trials)

    shot = tmp_path / "page.png"
    page.screenshot(path=str(shot), full_page=True)
    assert Image.open(shot).size[1] > 3000  # the whole report, figures included, was rendered
    page.close()
