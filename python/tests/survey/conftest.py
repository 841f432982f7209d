"""Fixtures of the survey tests. Every database test runs on SQLite and on PostgreSQL.

PostgreSQL comes from ``$RESPIRA_TEST_PG`` (e.g. the URL ``scripts/start-postgres.sh`` prints);
each test gets a schema of its own there, dropped afterwards. Under ``CI=true`` a missing
``$RESPIRA_TEST_PG`` fails the PostgreSQL tests; elsewhere it skips them.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path
from urllib.parse import quote

import pytest
from survey_helpers import DIST

PG_URL = os.environ.get("RESPIRA_TEST_PG", "").strip()


def pytest_configure(config: pytest.Config) -> None:
    # Starlette's TestClient prefers the httpx2 fork; httpx (pinned) works the same for it.
    config.addinivalue_line("filterwarnings", "ignore:Using `httpx` with `starlette.testclient`")


@pytest.fixture(scope="session")
def stimuli(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """28 placeholder videos of 0.5 s (a rating is accepted 250 ms after the play starts)."""
    from respira.survey.placeholders import make_stimuli

    return make_stimuli(tmp_path_factory.mktemp("stimuli") / "videos", seconds=0.5)


@pytest.fixture(scope="session")
def stimuli_b(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The second preset set's 28 placeholder videos (0.5 s, a manifest naming respira2026;
    they differ from ``stimuli``'s)."""
    from respira.survey.placeholders import make_stimuli

    return make_stimuli(tmp_path_factory.mktemp("stimuli-b") / "videos", seconds=0.5, presets="respira2026")


@pytest.fixture(scope="session")
def dist() -> Path:
    if not (DIST / "index.html").is_file():
        pytest.fail(
            f"the survey's front end is not built ({DIST}/index.html is missing): "
            "run `npm --prefix survey ci && npm --prefix survey run build` first"
        )
    return DIST


@pytest.fixture(params=["sqlite", "postgresql"])
def backend(request: pytest.FixtureRequest, unavailable) -> str:
    if request.param == "postgresql" and not PG_URL:
        unavailable(
            "RESPIRA_TEST_PG is not set: the PostgreSQL tests need a server "
            '(export RESPIRA_TEST_PG="$(scripts/start-postgres.sh)")'
        )
    return request.param


def _pg_admin():
    import psycopg

    return psycopg.connect(PG_URL, autocommit=True, connect_timeout=10)


@pytest.fixture
def db_url(backend: str, tmp_path: Path):
    """A fresh, empty database of the backend: its URL."""
    if backend == "sqlite":
        yield f"sqlite:///{tmp_path / 'survey.sqlite3'}"
        return
    schema = "t_" + secrets.token_hex(6)
    with _pg_admin() as conn:
        conn.execute(f"CREATE SCHEMA {schema}")
    sep = "&" if "?" in PG_URL else "?"
    yield f"{PG_URL}{sep}options={quote(f'-csearch_path={schema}')}"
    with _pg_admin() as conn:
        conn.execute(f"DROP SCHEMA {schema} CASCADE")


@pytest.fixture
def pg_url(unavailable):
    """A fresh, empty PostgreSQL schema (for what only PostgreSQL does: several processes)."""
    if not PG_URL:
        unavailable(
            "RESPIRA_TEST_PG is not set: the PostgreSQL tests need a server "
            '(export RESPIRA_TEST_PG="$(scripts/start-postgres.sh)")'
        )
    schema = "t_" + secrets.token_hex(6)
    with _pg_admin() as conn:
        conn.execute(f"CREATE SCHEMA {schema}")
    sep = "&" if "?" in PG_URL else "?"
    yield f"{PG_URL}{sep}options={quote(f'-csearch_path={schema}')}"
    with _pg_admin() as conn:
        conn.execute(f"DROP SCHEMA {schema} CASCADE")


@pytest.fixture
def make_config(db_url: str, stimuli: Path):
    from survey_helpers import ADMIN_TOKEN

    from respira.survey.config import Config

    def make(**changes):
        fields = {"db_url": db_url, "stimuli_dir": stimuli, "admin_token": ADMIN_TOKEN, "dist_dir": DIST}
        fields.update(changes)
        return Config(**fields)

    return make


class Clock:
    """The server's clock in the in-process tests: real time plus what a test has skipped, so
    "the video has played" needs no sleeping (the subprocess tests use the real clock)."""

    def __init__(self):
        import time

        self._time = time
        self.skipped = 0

    def __call__(self) -> int:
        return int(self._time.time() * 1000) + self.skipped

    def advance(self, ms: int) -> None:
        self.skipped += ms


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> Clock:
    from respira.survey import server

    fake = Clock()
    monkeypatch.setattr(server, "now_ms", fake)
    return fake


@pytest.fixture
def app(make_config, clock):
    """The survey app, in process; ``app.survey.db`` is its database."""
    from respira.survey.server import create_app

    return create_app(make_config())


@pytest.fixture
def client(app, clock):
    """A client of the in-process app; ``client.clock`` is the server's (fake) clock."""
    from starlette.testclient import TestClient

    with TestClient(app, base_url="http://127.0.0.1:8000") as test_client:
        test_client.clock = clock
        yield test_client


@pytest.fixture
def db(app, client):
    return app.survey.db
