"""The reports in a real browser (headless Chromium): every figure loads, every link resolves,
the page fits a laptop's screen; a screenshot of each page is kept in out/browser/.

`make test` writes the paper's report and the analysis page before the suite (make analyze,
then make report) and installs Chromium when it is missing (make browser)."""

from __future__ import annotations

from urllib.parse import unquote, urldefrag

import pytest

from browser import Chromium
from codegen.paper.report import write_run_report
from codegen.paths import OUT_DIR

LAPTOP = (1366, 768)        # CSS pixels: the most common laptop screen
SMALL_LAPTOP = (1024, 768)
MIN_FIGURE_WIDTH = 600      # px: narrower, the figures' labels are too small to read
SCREENSHOTS = OUT_DIR / "browser"
PAPER_PAGES = {"report": OUT_DIR / "report.html", "analysis": OUT_DIR / "analysis" / "analysis.html"}


@pytest.fixture(scope="module", params=[LAPTOP, SMALL_LAPTOP], ids=["1366px", "1024px"])
def browser(request):
    """Chromium at a laptop's width (and a small laptop's); links are followed at the first."""
    with Chromium(*request.param) as chromium:
        chromium.width, chromium.follow_links = request.param[0], request.param == LAPTOP
        yield chromium


def _check_page(browser, page, name):
    assert page.is_file(), f"{page} does not exist: `make test` writes it (make analyze, then make report)"
    assert browser.open(page.as_uri()) is None
    facts = browser.facts()
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    shot = browser.screenshot(SCREENSHOTS / f"{name}-{browser.width}px.png")
    assert shot.stat().st_size > 10_000
    assert facts["images"], f"{page.name} shows no figure"
    for image in facts["images"]:
        assert image["complete"] and image["natural"] > 0, f"{page.name}: {image['src']} did not load"
        assert image["right"] <= facts["innerWidth"] + 0.5, f"{page.name}: {image['src']} runs off the screen"
        assert image["shown"] >= min(image["natural"], MIN_FIGURE_WIDTH), \
            f"{page.name}: {image['src']} shown {image['shown']:.0f} px wide, too small to read"
    assert facts["scrollWidth"] <= facts["innerWidth"], \
        f"{page.name} is {facts['scrollWidth']} px wide on a {facts['innerWidth']} px screen"
    if browser.follow_links:
        _check_links(browser, page, facts)


def _check_links(browser, page, facts):
    assert facts["links"], f"{page.name} has no link"
    for link in sorted(set(facts["links"])):
        target, fragment = urldefrag(link)
        assert target.startswith("file://"), f"{page.name} links outside the report: {link}"
        if target == page.as_uri():
            assert unquote(fragment) in facts["ids"], f"{page.name}: no element with id {fragment!r}"
            continue
        error = browser.open(target)
        assert error is None, f"{page.name}: the link {link} does not resolve ({error})"


@pytest.mark.parametrize("name", sorted(PAPER_PAGES))
def test_the_paper_pages_load_whole_in_a_browser(browser, name):
    _check_page(browser, PAPER_PAGES[name], name)


def test_the_report_links_the_analysis(browser):
    assert browser.open(PAPER_PAGES["report"].as_uri()) is None
    assert PAPER_PAGES["analysis"].as_uri() in browser.facts()["links"]


def test_a_run_report_of_another_robot_loads_whole_in_a_browser(browser, vendor):
    page = write_run_report([vendor.scenario], out_dir=vendor.root / "out")
    assert page == vendor.root / "out" / "acme6" / "report.html"
    _check_page(browser, page, "acme6-report")
