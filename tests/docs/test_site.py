"""The built documentation site as a reader's browser shows it (headless Chromium, Debian's).

Needs the built site (python -m sphinx -W --keep-going -n -b html docs docs/_build/html, or the
directory in $SKYREACH_DOCS_SITE), Debian's chromium and chromium-driver, and selenium (the docs
extra). It is not part of the default ``pytest`` run (tests/conftest.py leaves tests/docs out unless
it is named): .ci/run builds the site after the test suite and then runs ``pytest tests/docs``.

For the landing page and one tutorial it saves a full-page screenshot under the build directory
(``<site>/../screenshots``) and fails on an image that did not load, an internal link whose file
or anchor is missing, and any SEVERE entry of the browser's console (a JavaScript error, a resource
that failed to load). Every other page's internal links are checked from the HTML files.
"""

from __future__ import annotations

import functools
import http.server
import os
import re
import shutil
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service

ROOT = Path(__file__).resolve().parents[2]
SITE = Path(os.environ.get("SKYREACH_DOCS_SITE", ROOT / "docs" / "_build" / "html")).resolve()
PAGES = ["index.html", "tutorials/method.html"]
CHROMIUM = ("chromium", "chromium-browser")
CHROMEDRIVER = "chromedriver"
_ID = re.compile(r"""\b(?:id|name)\s*=\s*["']([^"']+)["']""")
_HREF = re.compile(r"""<a\b[^>]*?\bhref\s*=\s*["']([^"']*)["']""", re.I)


def _site() -> Path:
    if not (SITE / "index.html").is_file():
        pytest.fail(
            f"no built site at {SITE}: build it first with\n"
            "  python -m sphinx -W --keep-going -n -b html docs docs/_build/html",
            pytrace=False,
        )
    return SITE


@functools.cache
def _anchors(page: Path) -> frozenset[str]:
    return frozenset(_ID.findall(page.read_text(encoding="utf-8", errors="replace")))


def broken_links(page: Path, hrefs: list[str], site: Path) -> list[str]:
    """The internal hrefs of `page` whose target file, or anchor in it, does not exist in `site`."""
    broken = []
    for href in hrefs:
        parts = urlsplit(href)
        if parts.scheme or parts.netloc or href.startswith(("mailto:", "javascript:")):
            continue  # external: not this site's to check (and no network here)
        target = page if not parts.path else (page.parent / unquote(parts.path)).resolve()
        if target.is_dir():
            target = target / "index.html"
        if site not in target.parents and target != site:
            broken.append(f"{href} (outside the site)")
        elif not target.is_file():
            broken.append(f"{href} (no file {target.relative_to(site)})")
        elif parts.fragment and target.suffix == ".html" and unquote(parts.fragment) not in _anchors(target):
            broken.append(f"{href} (no anchor #{parts.fragment} in {target.relative_to(site)})")
    return broken


def test_every_internal_link_of_every_page_resolves() -> None:
    site = _site()
    problems = []
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 30, f"only {len(pages)} pages in {site}"
    for page in pages:
        hrefs = _HREF.findall(page.read_text(encoding="utf-8", errors="replace"))
        problems += [f"{page.relative_to(site)}: {b}" for b in broken_links(page, hrefs, site)]
    assert not problems, "broken internal links:\n" + "\n".join(problems[:50])


def test_every_public_name_is_in_the_api_reference() -> None:
    """Each name of skyreach.__all__ is in the site's inventory (objects.inv), where it is defined or
    under a package that re-exports it (the build itself also refuses a reference without one)."""
    from sphinx.util.inventory import InventoryFile

    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    from skyreach_docs import undocumented_public_names  # type: ignore[import-not-found]  # the build's check

    with open(_site() / "objects.inv", "rb") as f:
        inventory = InventoryFile.load(f, "", lambda base, uri: uri)
    documented = {name for kind, entries in inventory.items() if kind.startswith("py:") for name in entries}
    missing = undocumented_public_names(documented)
    assert not missing, f"not in the API reference: {missing}"


@pytest.fixture(scope="module")
def server() -> Iterator[str]:
    handler = functools.partial(_QuietHandler, directory=str(_site()))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    finally:
        httpd.shutdown()
        httpd.server_close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 (the base class's name)
        pass


@pytest.fixture(scope="module")
def browser() -> Iterator[webdriver.Chrome]:
    binary = next((found for b in CHROMIUM if (found := shutil.which(b))), None)
    driver_path = shutil.which(CHROMEDRIVER)
    if binary is None or driver_path is None:
        pytest.fail(
            "needs Debian's chromium and chromium-driver (apt-get install chromium chromium-driver)", pytrace=False
        )
    options = webdriver.ChromeOptions()
    options.binary_location = binary  # Debian's browser and driver: nothing is downloaded
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1280,900"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=driver_path), options=options)
    driver.set_page_load_timeout(60)
    try:
        yield driver
    finally:
        driver.quit()


@pytest.mark.parametrize("page", PAGES)
def test_page_in_chromium(page: str, server: str, browser: webdriver.Chrome) -> None:
    site = _site()
    browser.get(server + page)
    # Scroll through the page so that every lazily loaded image is requested, then wait for them.
    height = int(browser.execute_script("return document.documentElement.scrollHeight"))
    for y in range(0, height, 700):
        browser.execute_script("window.scrollTo(0, arguments[0])", y)
    browser.execute_script("window.scrollTo(0, 0)")
    browser.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "Promise.all(Array.from(document.images).map(i => i.complete ? 0 :"
        " new Promise(r => { i.onload = i.onerror = r; }))).then(() => done());"
    )
    images = browser.execute_script(
        "return Array.from(document.images).map(i => [i.getAttribute('src'), i.complete, i.naturalWidth]);"
    )
    assert images, f"{page}: no image at all"
    missing = [src for src, complete, width in images if not complete or width == 0]
    hrefs = browser.execute_script(
        "return Array.from(document.querySelectorAll('a[href]')).map(a => a.getAttribute('href'));"
    )
    broken = broken_links(site / page, list(hrefs), site)
    log: list[dict[str, str]] = browser.get_log("browser")  # type: ignore[no-untyped-call]
    severe = [entry["message"] for entry in log if entry.get("level") == "SEVERE"]

    shots = site.parent / "screenshots"
    shots.mkdir(parents=True, exist_ok=True)
    name = page.replace("/", "_").removesuffix(".html")
    browser.save_screenshot(str(shots / f"{name}-top.png"))  # the first screen, as a reader sees it
    full = min(int(browser.execute_script("return document.documentElement.scrollHeight")), 12000)
    browser.set_window_size(1280, full)
    browser.save_screenshot(str(shots / f"{name}.png"))  # the whole page
    browser.set_window_size(1280, 900)

    assert not missing, f"{page}: images that did not load: {missing}"
    assert not broken, f"{page}: broken internal links: {broken}"
    assert not severe, f"{page}: browser console errors: {severe}"
    print(f"{page}: {len(images)} images, {len(hrefs)} links, screenshot in {shots}")
