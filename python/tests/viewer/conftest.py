"""Fixtures of the viewer tests: the built app, the default avatar, a viewer server on a free
port of 127.0.0.1 (in a thread of this process), and Debian's Chromium driven by Playwright
with software WebGL (SwiftShader).

The app must be built first (``make`` does it: ``npm run build -w viewer``); a missing build
fails with the command to run. Screenshots go to ``out/screenshots/viewer/``.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from viewer_helpers import Watched

from respira.viewer.server import ViewerServer, default_dist

REPO = Path(__file__).resolve().parents[3]
SHOTS = REPO / "out" / "screenshots" / "viewer"
ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="session")
def dist() -> Path:
    d = default_dist()
    if not (d / "index.html").is_file():
        pytest.fail(
            f"the viewer is not built ({d}/index.html is missing): run "
            "`npm ci && npm run build -w js && npm run build -w viewer` (or `make`) first"
        )
    return d


@pytest.fixture(scope="session")
def avatar() -> Path:
    from respira.avatar import default_avatar

    return default_avatar()


@pytest.fixture(scope="session")
def models(tmp_path_factory) -> Path:
    """The folder served under /models/ (tests put files there)."""
    return tmp_path_factory.mktemp("models")


@pytest.fixture(scope="session")
def server(dist, avatar, models):
    with ViewerServer(dist, avatar, "127.0.0.1", 0, models) as s:
        yield s


@pytest.fixture(scope="session")
def shots() -> Path:
    SHOTS.mkdir(parents=True, exist_ok=True)
    return SHOTS


@pytest.fixture(scope="module")
def chromium(chromium_executable):
    # per module, not per session: Playwright's sync API allows one running instance per
    # thread, and other suites (the survey's, the renderer's) start their own after this one
    from playwright.sync_api import sync_playwright

    # launch() gives the browser a fresh temporary profile (user-data-dir), removed on close
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(chromium_executable), headless=True, args=ARGS)
        yield browser
        browser.close()


@pytest.fixture
def open_page(chromium):
    """open_page(url, width, height) -> Watched; contexts are closed after the test."""
    contexts = []

    def open_(url: str, width: int = 1280, height: int = 800) -> Watched:
        context = chromium.new_context(viewport={"width": width, "height": height})
        contexts.append(context)
        page = context.new_page()
        page.set_default_timeout(60_000)
        watched = Watched(page)
        page.goto(url)
        return watched

    yield open_
    for c in contexts:
        c.close()
