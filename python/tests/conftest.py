"""Fixtures every suite shares: what a missing prerequisite means, and the browser.

A prerequisite that is missing (Debian's Chromium, a PostgreSQL server, root for a small tmpfs)
skips the tests that need it on a developer's machine, and fails them under ``CI`` (set and not
0/false/no): CI installs everything, so there a missing piece is a broken setup, never a reason
to stay green.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

CI = os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")
CHROMIUM = Path("/usr/bin/chromium")


def _unavailable(message: str) -> None:
    if CI:
        pytest.fail(message)
    pytest.skip(message)


@pytest.fixture(scope="session")
def unavailable() -> Callable[[str], None]:
    """``unavailable(message)``: skip the test (fail it under CI) because something is missing."""
    return _unavailable


@pytest.fixture(scope="session")
def chromium_executable() -> Path:
    """Debian's Chromium (the browser tests never download one)."""
    if not CHROMIUM.exists():
        _unavailable(f"the browser tests need Debian's chromium at {CHROMIUM} (apt-get install chromium)")
    return CHROMIUM
