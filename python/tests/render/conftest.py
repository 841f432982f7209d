"""Fixtures of the renderer's tests.

The browser tests need Debian's Chromium (``/usr/bin/chromium``); under ``CI=true`` a missing
browser fails them, elsewhere it skips them. The tests of the real viewer need its build
(``viewer/dist/index.html``, made by ``make test``): without it they fail, naming the command.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from render_helpers import VIEWER_DIST, make_standin, tmpfs


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "viewer: renders with the real viewer (viewer/dist)")


@pytest.fixture(scope="session")
def chromium(chromium_executable) -> Path:
    return chromium_executable


@pytest.fixture(scope="session")
def standin(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A stand-in viewer build: the fixture page and the curves of every stimulus."""
    return make_standin(tmp_path_factory.mktemp("standin"))


@pytest.fixture(scope="session")
def viewer_dist() -> Path:
    if not (VIEWER_DIST / "index.html").is_file():
        pytest.fail(
            f"the viewer is not built ({VIEWER_DIST}/index.html is missing): run "
            "`npm run build -w viewer` (make test does)"
        )
    return VIEWER_DIST


def _disk(tmp_path: Path, size: str, unavailable):
    with tmpfs(tmp_path, size) as mount:
        if isinstance(mount, str):  # not root: fine on a developer's machine, not on CI
            unavailable(mount)
        yield mount


@pytest.fixture
def tiny_disk(tmp_path, unavailable):
    """A 2 MB file system, to fill while encoding (tmpfs; needs root, as on the CI machine)."""
    yield from _disk(tmp_path, "2m", unavailable)


@pytest.fixture
def small_disk(tmp_path, unavailable):
    """A 4 MB file system, too small for a render (tmpfs; needs root, as on the CI machine)."""
    yield from _disk(tmp_path, "4m", unavailable)
