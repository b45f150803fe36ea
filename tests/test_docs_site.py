"""The documentation site: ``mkdocs build --strict`` (a broken link, anchor or API reference
fails it), then the built site in a real headless browser, the system's Chromium driven by
Playwright: the leaderboard renders its table with the expert row and its figures load, the
search finds pages, and no page of the site logs a console error.

Needs the ``docs`` extra and Debian's ``chromium`` (``/usr/bin/chromium``; no browser is
downloaded). Without them the tests skip and say why, unless ``FINDPATH_REQUIRE_BROWSER=1``
(set by CI), which turns a missing piece into a failure.
"""

from __future__ import annotations

import functools
import http.server
import os
import re
import subprocess
import sys
import threading
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = Path(os.environ.get("FINDPATH_CHROMIUM", "/usr/bin/chromium"))
REQUIRED = os.environ.get("FINDPATH_REQUIRE_BROWSER") == "1"
BROWSER_ARGS = ["--no-sandbox", "--headless", "--disable-gpu", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--no-first-run"]


def _missing(reason: str):
    if REQUIRED:
        pytest.fail(f"{reason} (FINDPATH_REQUIRE_BROWSER=1)")
    pytest.skip(reason)


def _need_module(name: str, what: str):
    try:
        return __import__(name)
    except ImportError:
        _missing(f"{what} is not installed: pip install -e '.[docs]'")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built once by ``mkdocs build --strict``."""
    _need_module("mkdocs", "mkdocs")
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(out)], cwd=ROOT, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return out


def test_the_site_builds_strict_with_every_page(site):
    for page in ("index.html", "leaderboard/index.html", "cli/index.html",
                 "reference/environments/index.html", "reference/api/index.html",
                 "research/arm-hard-tier/index.html", "adding-a-system/index.html"):
        assert (site / page).is_file(), page
    cli = (site / "cli" / "index.html").read_text()
    for verb in ("reproduce", "train", "eval", "benchmark", "tune", "leaderboard"):
        assert f"usage: findpath {verb}" in cli, verb
    env_ref = (site / "reference" / "environments" / "index.html").read_text()
    for section in ("Action space", "Observation space", "Episode end", "Info"):
        assert section in env_ref, section  # rendered from the env classes' docstrings


@pytest.fixture(scope="module")
def server(site):
    handler = functools.partial(_QuietHandler, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    thread.join()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def browser():
    _need_module("playwright", "playwright")
    if not CHROMIUM.is_file():
        _missing(f"no Chromium at {CHROMIUM}: apt-get install chromium")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=BROWSER_ARGS)
        yield b
        b.close()


def _pages(site: Path) -> list[str]:
    return sorted(p.parent.relative_to(site).as_posix() + "/" if p.parent != site else ""
                  for p in site.rglob("index.html"))


def test_leaderboard_table_with_the_expert_row_and_its_figures_load(browser, server):
    page = browser.new_page()
    page.goto(f"{server}/leaderboard/", wait_until="load")
    tasks = [h for h in page.locator("article h2").all_inner_texts()
             if re.search(r"-v0(\[[^\]]*\])?, ", h)]  # FindPathNPoint-v0[dim=3,num_objects=4], random
    assert len(tasks) >= 5  # the two-object envs' two tiers and N objects
    assert page.locator("article table").count() >= len(tasks) + 1  # and the aggregate's
    first_cells = page.locator("article table tbody tr td:first-child").all_inner_texts()
    assert sum(c == "expert" for c in first_cells) == len(tasks)  # one expert row per task
    expert_row = page.locator("article table tbody tr", has_text="expert").first
    assert expert_row.is_visible() and "%" in expert_row.inner_text()
    images = page.locator("article img")
    assert images.count() >= 6
    sizes = page.eval_on_selector_all(
        "article img", "imgs => imgs.map(i => [i.getAttribute('src'), i.complete, i.naturalWidth])")
    for src, complete, width in sizes:
        assert complete and width > 0, f"figure {src} did not load"
    page.close()


def test_search_finds_pages(browser, server):
    page = browser.new_page()
    page.goto(f"{server}/", wait_until="load")
    page.locator("label.md-search__icon, .md-search__input").first.click()
    page.locator("input.md-search__input").fill("Liapunov")
    results = page.locator(".md-search-result__item")
    results.first.wait_for(timeout=15000)
    assert results.count() > 0
    page.close()


def test_no_page_logs_a_console_error(browser, server, site):
    errors: list[str] = []
    page = browser.new_page()
    page.on("console", lambda m: errors.append(f"{page.url}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"{page.url}: {e}"))
    pages = _pages(site)
    assert len(pages) > 20
    for path in pages:
        page.goto(f"{server}/{path}", wait_until="load")
    page.close()
    assert not errors, "\n".join(errors[:20])
