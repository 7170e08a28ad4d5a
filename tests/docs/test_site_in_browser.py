"""The built documentation site, opened in a real browser: headless Chromium driven by Playwright.

Skipped only where no Chromium is installed (Debian: ``apt-get install chromium``; Playwright's own
browser downloads are not used). The site is ``$ROLLBOT_DOCS_HTML`` where that names a built one
(``.ci/run`` points it at what ``scripts/docs.sh`` just built), else it is built here, warnings as
errors, in about half a minute. Python's ``http.server`` serves it on 127.0.0.1. The checks: the
home page, an env page, a tutorial and a theory page render; every image loads; the search finds
"VSSLocking"; MathJax, served by the site itself, typesets the equations; nothing is fetched from
another host; the console shows no errors; at 1280 px no table of any page is wider than the page.
Screenshots go to ``$ROLLBOT_DOCS_SCREENS`` (default ``/tmp/docs_screens``).
"""

from __future__ import annotations

import functools
import http.server
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path
from urllib.parse import urlsplit

import pytest
from doc_pages import DOCS, environment

CANDIDATES = (
    os.environ.get("ROLLBOT_CHROMIUM"),
    shutil.which("chromium"),
    shutil.which("chromium-browser"),
    "/usr/bin/chromium",
)
CHROMIUM = next((path for path in CANDIDATES if path and Path(path).is_file()), None)
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
SCREENS = Path(os.environ.get("ROLLBOT_DOCS_SCREENS", "/tmp/docs_screens"))

pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (apt-get install chromium)")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    given = os.environ.get("ROLLBOT_DOCS_HTML")
    if given:
        assert (Path(given) / "index.html").is_file(), f"ROLLBOT_DOCS_HTML={given} holds no built site"
        return Path(given)
    out = tmp_path_factory.mktemp("html")
    done = subprocess.run(
        [sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q", str(DOCS), str(out)],
        env=environment(),
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, f"the documentation does not build:\n{done.stderr[-6000:]}"
    return out


@pytest.fixture(scope="module")
def server(site):
    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(site)))
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    thread.join()


class Watch:
    """What a page did: console errors, uncaught exceptions, failed requests, requests to other hosts."""

    def __init__(self, page):
        self.errors: list[str] = []
        self.requests: list[str] = []
        page.on(
            "console",
            lambda message: self.errors.append(f"console: {message.text}") if message.type == "error" else None,
        )
        page.on("pageerror", lambda error: self.errors.append(f"exception: {error}"))
        page.on("requestfailed", lambda request: self.errors.append(f"request failed: {request.url}"))
        page.on(
            "response",
            lambda response: (
                self.errors.append(f"HTTP {response.status}: {response.url}") if response.status >= 400 else None
            ),
        )
        page.on("request", lambda request: self.requests.append(request.url))


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    try:
        from playwright.sync_api import sync_playwright
    except ModuleNotFoundError:
        pytest.fail("Chromium is installed but Playwright is not: pip install 'rollbot-gym[docs]'")
    profile = tmp_path_factory.mktemp("chromium-profile")  # a fresh --user-data-dir
    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(profile), executable_path=CHROMIUM, headless=True, args=FLAGS, viewport={"width": 1280, "height": 900}
        )
        yield context
        context.close()


@pytest.fixture
def page(browser, server):
    tab = browser.new_page()
    tab.watch = Watch(tab)
    yield tab
    foreign = [
        url
        for url in tab.watch.requests
        if urlsplit(url).hostname not in ("127.0.0.1", None) and not url.startswith(("data:", "blob:"))
    ]
    tab.close()
    assert not tab.watch.errors, "the page logged errors:\n" + "\n".join(tab.watch.errors)
    assert not foreign, "the page fetched from other hosts (the site must work offline):\n" + "\n".join(foreign)


def visit(page, server: str, path: str, screenshot: str | None = None) -> None:
    page.goto(f"{server}/{path}", wait_until="load")
    page.wait_for_load_state("networkidle")
    images = page.eval_on_selector_all(
        "img", "imgs => imgs.map(i => [i.getAttribute('src'), i.complete, i.naturalWidth])"
    )
    unloaded = [src for src, complete, width in images if not (complete and width > 0)]
    assert not unloaded, f"{path}: images that did not load: {unloaded}"
    if screenshot:
        SCREENS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SCREENS / screenshot))


def test_the_home_page_renders_with_its_gif(page, server):
    visit(page, server, "index.html", "home.png")
    assert page.title().startswith("rollbot_gym")
    assert page.locator("h1").first.inner_text().strip() == "rollbot_gym"
    gifs = page.eval_on_selector_all("img", "imgs => imgs.filter(i => i.src.endsWith('.gif')).map(i => i.naturalWidth)")
    assert gifs and all(width > 0 for width in gifs)
    assert page.locator("a[href='environments/RollbotVSSLocking-v2.html']").count() >= 1
    nav = page.locator(".sidebar-tree").inner_text()
    for entry in ("Getting started", "Environments", "Tutorials", "Guides", "Theory", "API reference"):
        assert entry in nav


def test_the_recommended_robots_page_renders(page, server):
    visit(page, server, "environments/RollbotVSSLocking-v2.html", "env_page.png")
    body = page.locator("article").inner_text()
    assert "The recommended robot" in body
    assert 'gym.make("rollbot_gym/RollbotVSSLocking-v2")' in body
    for section in (
        "Registered arguments",
        "Description",
        "Action space",
        "Observation space",
        "Rewards",
        "Starting state",
        "Version history",
        "Episode end",
        "Info",
        "Arguments",
    ):
        assert page.locator("h2", has_text=section).count() >= 1, f"no section {section}"
    assert page.locator("table").count() >= 5  # spaces, kwargs, actions, observations, rewards, ...
    # the docstring's roles became links into the API reference
    assert page.locator("a[href*='api/_autosummary/rollbot_gym.sim.servo']").count() >= 1


def test_the_tutorial_renders(page, server):
    visit(page, server, "tutorials/train-an-energy-saving-agent.html", "tutorial.png")
    assert "Train an energy-saving agent" in page.locator("h1").first.inner_text()
    code = page.locator("div.highlight-python pre").all_inner_texts()
    assert len(code) >= 5 and any("from rollbot_gym.training import Experiment, train" in block for block in code)


@pytest.mark.parametrize(
    "path", ["theory/model.html", "theory/controller.html", "theory/validation.html", "guides/energy-and-metrics.html"]
)
def test_the_equations_are_typeset_by_the_sites_own_mathjax(page, server, path):
    visit(page, server, path)
    page.wait_for_function(
        "() => window.MathJax && MathJax.Hub && MathJax.Hub.queue.pending === 0 && "
        "document.querySelectorAll('.MathJax_CHTML').length > 0",
        timeout=60_000,
    )
    scripts = page.eval_on_selector_all("script[src*='MathJax']", "s => s.map(e => e.src)")
    assert scripts and all("/_static/mathjax/" in src for src in scripts), scripts
    display = page.locator("div.math").count()
    typeset = page.locator("div.math .MathJax_CHTML, div.math .MathJax_Display").count()
    assert display >= 1 and typeset >= display, f"{typeset} of {display} display equations typeset"
    # a TeX error shows its source in a box (MathJax's noErrors) or as an merror, not as a formula
    failed = page.locator(".mjx-noError, .mjx-merror, .MathJax_Error").count()
    assert failed == 0, f"{failed} equations MathJax could not typeset"
    assert page.locator(".MathJax_CHTML").first.is_visible()
    assert page.locator("span.eqno").count() == 0, "Sphinx numbered an equation: the pages number by the report's \\tag"
    if path == "theory/model.html":
        SCREENS.mkdir(parents=True, exist_ok=True)
        page.locator("div.math").nth(1).scroll_into_view_if_needed()
        page.screenshot(path=str(SCREENS / "theory_model.png"))


def test_the_search_finds_vsslocking(page, server):
    visit(page, server, "search.html?q=VSSLocking")
    page.wait_for_selector("#search-results ul.search li", timeout=60_000)
    results = page.locator("#search-results ul.search li a").evaluate_all("links => links.map(a => a.href)")
    assert any(url.endswith("environments/RollbotVSSLocking-v2.html") for url in results), results
    assert any(url.endswith("environments/RollbotVSSLocking-v1.html") for url in results), results


def _pages(site: Path) -> list[str]:
    """Every page of the site but the API reference's generated ones, relative to it."""
    pages = [path.relative_to(site).as_posix() for path in site.rglob("*.html")]
    return sorted(p for p in pages if not p.startswith(("_", "api/_autosummary/", "genindex", "search", "py-modindex")))


WIDER_THAN_THE_PAGE = """() => {
    const article = document.querySelector('article');
    return Array.from(article.querySelectorAll('table')).map((table, index) => [
        index, Math.ceil(table.getBoundingClientRect().width), article.clientWidth,
        (table.rows[0] ? table.rows[0].innerText : '').replace(/\\s+/g, ' ').slice(0, 60)])
      .filter(([, width, page]) => width > page);
}"""


def test_no_table_is_wider_than_its_page(browser, server, site):
    """At 1280 px, every table of every page fits the article: no column is cut off or scrolled."""
    tab = browser.new_page()
    wide = []
    for path in _pages(site):
        tab.goto(f"{server}/{path}", wait_until="load")
        wide += [
            f"{path}: table {i} ({width} px > {page} px): {head}"
            for i, width, page, head in tab.evaluate(WIDER_THAN_THE_PAGE)
        ]
    tab.close()
    assert not wide, "tables wider than their page:\n" + "\n".join(wide)
