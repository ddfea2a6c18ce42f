"""The report opened in a real browser: headless Chromium (Debian's package) driven by playwright.

Three shipped certificates: one whose theorem_1 is proved, one with a refuted (failed)
Assumption 2, one with an inconclusive Assumption 2. For each, the claim rows and their
verdicts in the DOM must be the checker's (its Python API, run here), every image must
load, the console must stay free of errors, nothing may be fetched from outside the file,
and a full-page screenshot must not be blank.

This test does not skip quietly: without /usr/bin/chromium or playwright it fails with
the way to install them, unless MRVERIFY_SKIP_BROWSER=1 is set.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np
import pytest

from mrverify.check import check_certificate
from mrverify.cli import main
from tests.check._certs import ROOT
from tests.report.test_report import expected_verdicts

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
#: certificate -> (claim, the checker's verdict that makes it the case named)
CASES = {"proved": ("scalar-floor", "theorem_1", "proved"),
         "refuted": ("segway-example1", "assumption_2", "failed"),
         "inconclusive": ("scalar-singular-dynamics", "assumption_2", "inconclusive")}


def _browser():
    if os.environ.get("MRVERIFY_SKIP_BROWSER") == "1":
        pytest.skip("MRVERIFY_SKIP_BROWSER=1: the browser test is skipped")
    if not CHROMIUM.exists():
        pytest.fail(f"{CHROMIUM} is missing: install Debian's Chromium with "
                    "`apt-get install -y chromium` (or set MRVERIFY_SKIP_BROWSER=1)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("playwright is missing: `pip install -e .[test]` (or `pip install "
                    "playwright`; no `playwright install` is needed, the test uses "
                    f"{CHROMIUM}), or set MRVERIFY_SKIP_BROWSER=1")
    return sync_playwright


@pytest.fixture(scope="module")
def browser():
    sync_playwright = _browser()
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """Each case's report file and the checker's report on the certificate."""
    tmp = tmp_path_factory.mktemp("browser")
    out = {}
    for case, (name, _, _) in CASES.items():
        cert = ROOT / "certificates" / f"{name}.json"
        html = tmp / f"{name}.html"
        assert main(["-q", "report", str(cert), "-o", str(html)]) == 0
        out[case] = (html, check_certificate(cert))
    return out


def _colours(png: bytes) -> tuple[int, float]:
    """Distinct colours and the fraction of pixels that are not near white."""
    import matplotlib.image as mpimg

    img = mpimg.imread(io.BytesIO(png), format="png")[..., :3]
    q = np.round(img * 255).astype(np.int32)
    distinct = len(np.unique(q.reshape(-1, 3) @ np.array([65536, 256, 1])))
    dark = float(np.mean(q.min(axis=2) < 235))
    return distinct, dark


@pytest.mark.parametrize("case", list(CASES))
def test_report_in_chromium(browser, pages, case):
    html, report = pages[case]
    _, claim, verdict = CASES[case]
    assert report.rejected is None
    assert {r.id: r.verdict.status for r in report.results}[claim] == verdict
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    errors, outside = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: outside.append(r.url)
            if not r.url.startswith(("file:", "data:")) else None)
    try:
        page.goto(html.as_uri(), wait_until="load")
        rows = page.eval_on_selector_all(
            "tr.claim", "els => els.map(e => [e.dataset.claim, e.dataset.verdict])")
        assert dict(rows) == expected_verdicts(report)
        assert len(rows) == len(report.results)
        theorem = page.eval_on_selector(
            'tr.theorem[data-claim="theorem_1"]', "e => e.dataset.verdict")
        assert theorem == expected_verdicts(report)["theorem_1"]
        widths = page.eval_on_selector_all("img", "els => els.map(e => e.complete ? "
                                                  "e.naturalWidth : 0)")
        assert len(widths) >= 4 and all(w > 0 for w in widths), widths
        heading = page.inner_text("h1")
        assert heading == report.summary()
        shot = page.screenshot(full_page=True)
    finally:
        page.close()
    assert errors == []
    assert outside == []
    distinct, dark = _colours(shot)
    assert distinct > 200, distinct
    assert dark > 0.05, dark
