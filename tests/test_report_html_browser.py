"""report.html in a real browser: headless Chromium (Debian's chromium + chromium-driver)
driven by Selenium (issue 14 item 1).

Opens the report of a quick run and checks that the MathML renders without errors (every
``<math>`` is a MathMLElement with a size, no ``<merror>``), that every image loads
(decoded, with a natural size), and that every table-of-contents link scrolls its section
to the top. A screenshot of the first screen and of the resonance section is written to
``$MOTORLINK_SCREENSHOT_DIR`` (default: the test's temporary folder) for a person to look at.

Chromium is required where CI is set (``.ci/run`` installs it); elsewhere the test says how
to install it and is skipped.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")


def _need_browser() -> None:
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing = "selenium (pip install selenium)"
    else:
        missing = "" if CHROMIUM and DRIVER else "chromium and chromium-driver (apt-get install chromium chromium-driver)"
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"CI is set but {missing} is not installed")
        pytest.skip(f"{missing} is not installed; the test runs, and is required, when CI is set")


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    _need_browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage", "--window-size=1280,1600",
                 f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}"):
        opts.add_argument(flag)
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    driver.set_page_load_timeout(120)
    yield driver
    driver.quit()


@pytest.fixture(scope="module")
def page(browser, paper_quick_analysis):
    html = paper_quick_analysis.report_html
    assert html is not None and html.is_file(), "analyze wrote no report.html"
    browser.get(html.resolve().as_uri())
    browser.execute_script("return document.fonts ? document.fonts.ready : null")
    return browser


def test_mathml_renders_without_errors(page):
    info = page.execute_script("""
        const m = Array.from(document.querySelectorAll('math'));
        return {n: m.length,
                notMathML: m.filter(e => !(e instanceof MathMLElement)).length,
                empty: m.filter(e => { const r = e.getBoundingClientRect(); return !(r.width > 0 && r.height > 0); })
                        .map(e => e.outerHTML.slice(0, 120)),
                merror: document.querySelectorAll('merror').length,
                unconverted: document.querySelectorAll('.math-unconverted').length};""")
    assert info["n"] > 200, info
    assert info["notMathML"] == 0, "the browser does not take <math> as MathML"
    assert info["merror"] == 0 and info["unconverted"] == 0, info
    assert not info["empty"], f"{len(info['empty'])} formulas render with no size, e.g. {info['empty'][:2]}"


def test_every_image_loads(page):
    imgs = page.execute_script("""
        return Array.from(document.images).map(i => ({src: i.src.slice(0, 40), ok: i.complete && i.naturalWidth > 0,
                                                      w: i.naturalWidth, h: i.naturalHeight}));""")
    assert len(imgs) >= 5, imgs
    bad = [i for i in imgs if not i["ok"]]
    assert not bad, bad
    assert all(i["src"].startswith("data:image/svg+xml") for i in imgs), "figures must be inlined SVG"


def test_toc_links_scroll_to_their_sections(page):
    links = page.execute_script("return Array.from(document.querySelectorAll('nav.toc a')).map(a => a.getAttribute('href'));")
    assert len(links) >= 10, links
    for href in links:
        assert href.startswith("#"), href
        top = page.execute_script("""
            const a = document.querySelector('nav.toc a[href="' + arguments[0] + '"]');
            const t = document.getElementById(arguments[0].slice(1));
            if (!t) return null;
            window.scrollTo(0, 0); a.click();
            return t.getBoundingClientRect().top;""", href)
        assert top is not None, f"TOC link {href} has no target"
        assert abs(top) < 5 or page.execute_script(
            "return window.scrollY + window.innerHeight >= document.body.scrollHeight - 2"), (href, top)
    # every other in-page link (\ref) has a target too
    dangling = page.execute_script("""
        return Array.from(document.querySelectorAll('a[href^="#"]')).map(a => a.getAttribute('href'))
               .filter(h => !document.getElementById(h.slice(1)));""")
    assert not dangling, dangling


def test_screenshot(page, tmp_path):
    where = Path(os.environ.get("MOTORLINK_SCREENSHOT_DIR", tmp_path))
    where.mkdir(parents=True, exist_ok=True)
    page.execute_script("window.scrollTo(0, 0)")
    first = where / "report_html_top.png"
    assert page.save_screenshot(str(first))
    page.execute_script("document.getElementById('sec-resonance').scrollIntoView()")
    second = where / "report_html_resonance.png"
    assert page.save_screenshot(str(second))
    for p in (first, second):
        assert p.stat().st_size > 20_000, p  # a rendered page, not a blank one
