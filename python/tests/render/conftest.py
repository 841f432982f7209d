"""Fixtures of the renderer's tests.

The browser tests need Debian's Chromium (``/usr/bin/chromium``); under ``CI=true`` a missing
browser fails them, elsewhere it skips them. The tests of the real viewer need its build
(``viewer/dist/index.html``, made by ``make test``): without it they fail, naming the command.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from render_helpers import CHROMIUM, CI, VIEWER_DIST, make_standin


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "viewer: renders with the real viewer (viewer/dist)")


@pytest.fixture(scope="session")
def chromium() -> Path:
    if not CHROMIUM.exists():
        message = f"the rendering tests need Debian's chromium at {CHROMIUM} (apt-get install chromium)"
        if CI:
            pytest.fail(message)
        pytest.skip(message)
    return CHROMIUM


@pytest.fixture(scope="session")
def standin(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A stand-in viewer build: the fixture page and the curves of every stimulus."""
    return make_standin(tmp_path_factory.mktemp("standin"))


@pytest.fixture(scope="session")
def viewer_dist() -> Path:
    if not (VIEWER_DIST / "index.html").is_file():
        pytest.fail(f"the viewer is not built ({VIEWER_DIST}/index.html is missing): run "
                    "`npm run build -w viewer` (make test does)")
    return VIEWER_DIST
