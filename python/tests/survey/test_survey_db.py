"""The database layer on both backends: transactions, group commit, reopening, versions."""

from __future__ import annotations

import asyncio
import threading

import pytest

from respira.survey import store
from respira.survey.db import SCHEMA_VERSION, DatabaseError, open_database
from respira.survey.store import Refusal


@pytest.fixture
def database(db_url):
    db = open_database(db_url)
    yield db
    db.close()


def _insert(tx, key: str, fail: bool):
    tx.execute("INSERT INTO meta (key, value) VALUES (?, ?)", (key, "v"))
    if fail:
        raise Refusal(409, "nope", f"{key} refused after its insert")
    return key


def _keys(tx):
    return {k for (k,) in tx.all("SELECT key FROM meta WHERE key LIKE 'k%'")}


def test_concurrent_writes_commit_alone_or_not_at_all(database):
    async def main():
        jobs = [database.write(_insert, f"k{i:04d}", i % 3 == 0) for i in range(600)]
        return await asyncio.gather(*jobs, return_exceptions=True)

    results = asyncio.run(main())
    refused = [r for r in results if isinstance(r, Refusal)]
    assert len(refused) == 200 and all(r.code == "nope" for r in refused)
    assert database.run(_keys) == {f"k{i:04d}" for i in range(600) if i % 3}
    assert [r for r in results if isinstance(r, str)] == [f"k{i:04d}" for i in range(600) if i % 3]


def test_a_failing_statement_rolls_back_its_operation_only(database):
    def duplicate(tx):
        tx.execute("INSERT INTO meta (key, value) VALUES ('kdup', 'a')")
        tx.execute("INSERT INTO meta (key, value) VALUES ('kdup', 'b')")  # primary key violation

    async def main():
        return await asyncio.gather(
            database.write(_insert, "kfine", False),
            database.write(duplicate),
            database.write(_insert, "kfine2", False),
            return_exceptions=True,
        )

    fine, failed, fine2 = asyncio.run(main())
    assert (fine, fine2) == ("kfine", "kfine2") and isinstance(failed, Exception)
    assert database.run(_keys) == {"kfine", "kfine2"}


def test_reads_see_committed_writes(database):
    async def main():
        await database.write(_insert, "kread", False)
        return await database.read(_keys)

    assert asyncio.run(main()) == {"kread"}


def test_the_key_survives_reopening(db_url):
    first = open_database(db_url)
    key = first.run(store.code_key)
    first.close()
    second = open_database(db_url)
    try:
        assert second.run(store.code_key) == key and len(key) == 32
    finally:
        second.close()


def test_a_newer_schema_is_refused(db_url):
    db = open_database(db_url)
    db.run(
        lambda tx: tx.execute(
            "UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION + 1),)
        )
    )
    db.close()
    with pytest.raises(DatabaseError, match=f"schema version {SCHEMA_VERSION + 1}"):
        open_database(db_url)


@pytest.mark.parametrize(
    "url,message",
    [
        ("mysql://root@127.0.0.1/x", "unsupported database URL"),
        ("sqlite://relative.db", "bad SQLite URL"),
        ("sqlite:////no/such/folder/survey.sqlite3", "does not exist"),
        ("postgresql://nobody:secret@127.0.0.1:1/none", "cannot open the PostgreSQL database"),
    ],
)
def test_bad_urls(url, message):
    with pytest.raises(DatabaseError, match=message) as error:
        open_database(url)
    assert "secret" not in str(error.value)  # a password in the URL is not repeated


# ----- the writer survives its callers and its operations (issue 12, point 2) ---------------------
def _gated(tx, started: threading.Event, gate: threading.Event, key: str):
    started.set()
    assert gate.wait(20), "the test never opened the gate"
    tx.execute("INSERT INTO meta (key, value) VALUES (?, 'v')", (key,))
    return key


def test_a_cancelled_write_then_a_successful_one(database):
    """A caller that gives up (a timeout, a client gone, shutdown) while its write waits in the
    queue, or while it runs: the next write is served. A write cancelled while queued is not
    applied; one cancelled while it runs is applied whole (its transaction had begun)."""

    async def main():
        started, gate = threading.Event(), threading.Event()
        running = asyncio.ensure_future(database.write(_gated, started, gate, "krunning"))
        assert await asyncio.to_thread(started.wait, 10)
        queued = asyncio.ensure_future(database.write(_insert, "kqueued", False))
        await asyncio.sleep(0)  # both submitted
        queued.cancel()
        running.cancel()
        gate.set()
        for task in (queued, running):
            with pytest.raises(asyncio.CancelledError):
                await task
        return await asyncio.wait_for(database.write(_insert, "kafter", False), 10)

    assert asyncio.run(main()) == "kafter"
    keys = database.run(_keys)
    assert {"krunning", "kafter"} <= keys
    if database.dialect == "sqlite":  # one writer: the queued write had not begun
        assert "kqueued" not in keys


def _hostile(tx, what: str):
    if what == "commit":
        tx.execute("COMMIT")
    elif what == "rollback":
        tx.execute("ROLLBACK")
    elif what == "interrupt":
        tx.execute("INSERT INTO meta (key, value) VALUES ('khostile', 'v')")
        raise KeyboardInterrupt
    elif what == "exit":
        raise SystemExit(3)


@pytest.mark.parametrize("what", ["commit", "rollback", "interrupt", "exit"])
def test_the_writer_survives_a_hostile_operation(database, what):
    async def main():
        hostile = database.write(_hostile, what)
        fine = database.write(_insert, "kfine", False)
        outcome = await asyncio.gather(hostile, fine, return_exceptions=True)
        later = await asyncio.wait_for(database.write(_insert, "klater", False), 10)
        return outcome, later

    (hostile, _), later = asyncio.run(main())
    assert isinstance(hostile, BaseException)
    assert later == "klater"
    assert "khostile" not in database.run(_keys)


# ----- a study started with schema version 1 goes on after the upgrade ------------------------------
SCHEMA_V1 = (
    "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    """CREATE TABLE participants (id TEXT PRIMARY KEY, code_hash TEXT NOT NULL UNIQUE, age TEXT NOT NULL,
        gender TEXT NOT NULL, education TEXT NOT NULL, region TEXT NOT NULL, platform TEXT, platform_pid TEXT,
        platform_study TEXT, platform_session TEXT, started_ms BIGINT NOT NULL, completed_ms BIGINT,
        completion_code TEXT, saves INTEGER NOT NULL DEFAULT 0, resumes INTEGER NOT NULL DEFAULT 0)""",
    """CREATE TABLE trials (participant TEXT NOT NULL REFERENCES participants (id),
        position INTEGER NOT NULL CHECK (position BETWEEN 1 AND 28), state TEXT NOT NULL,
        condition TEXT NOT NULL CHECK (condition IN ('control', 'expressive')), play_id TEXT, play_ms BIGINT,
        plays INTEGER NOT NULL DEFAULT 0, PRIMARY KEY (participant, position),
        UNIQUE (participant, state, condition))""",
    """CREATE TABLE ratings (participant TEXT NOT NULL, state TEXT NOT NULL, condition TEXT NOT NULL,
        position INTEGER NOT NULL, rating INTEGER NOT NULL CHECK (rating BETWEEN 1 AND 10),
        response_time_ms INTEGER NOT NULL CHECK (response_time_ms >= 0), rated_ms BIGINT NOT NULL,
        request_id TEXT NOT NULL UNIQUE, PRIMARY KEY (participant, state, condition),
        UNIQUE (participant, position),
        FOREIGN KEY (participant, position) REFERENCES trials (participant, position))""",
    "CREATE TABLE requests (request_id TEXT PRIMARY KEY, participant TEXT, kind TEXT NOT NULL, "
    "at_ms BIGINT NOT NULL)",
)


def _make_v1(db_url: str) -> None:
    """A database as schema version 1 left it: one participant, one rating, two requests."""
    statements = [
        *SCHEMA_V1,
        "INSERT INTO meta VALUES ('schema_version', '1'), ('code_key', '" + "ab" * 32 + "')",
        "INSERT INTO participants (id, code_hash, age, gender, education, region, platform, platform_pid, "
        "started_ms) VALUES ('POLD0000001', 'h1', '21-30', 'male', 'phd', 'asia', 'mturk', 'A1B2', 1000)",
        "INSERT INTO trials (participant, position, state, condition, play_id, play_ms, plays) "
        "VALUES ('POLD0000001', 1, 'joy', 'control', 'play-1', 2000, 1)",
        "INSERT INTO ratings VALUES ('POLD0000001', 'joy', 'control', 1, 7, 900, 5000, "
        "'old-rating-request-0001')",
        "INSERT INTO requests VALUES ('old-start-request-00001', 'POLD0000001', 'start', 1000), "
        "('old-rating-request-0001', 'POLD0000001', 'rating', 5000)",
    ]
    if db_url.startswith("sqlite:///"):
        import sqlite3

        conn = sqlite3.connect(db_url[len("sqlite:///") :])
        for statement in statements:
            conn.execute(statement)
        conn.commit()
        conn.close()
    else:
        import psycopg

        with psycopg.connect(db_url) as conn:
            for statement in statements:
                conn.execute(statement)


def test_a_version_1_database_is_upgraded_and_keeps_everything(db_url):
    from respira.survey import codes

    _make_v1(db_url)
    db = open_database(db_url)
    try:
        assert db.run(lambda tx: tx.one("SELECT value FROM meta WHERE key = 'schema_version'")[0]) == str(
            SCHEMA_VERSION
        )
        rows = db.run(store.rating_rows)
        assert [(r["participant"], r["state"], r["condition"], r["rating"]) for r in rows] == [
            ("POLD0000001", "joy", "control", 7)
        ]
        assert db.run(store.code_key) == bytes.fromhex("ab" * 32)
        (person,) = db.run(store.participant_rows)
        assert (person["platform_pid"], person["platform_sessions"]) == ("A1B2", 1)
        assert rows[0]["play_to_rating_ms"] is None  # not measured by version 1
        # the old requests are still known (by their key now): sent again, they are not applied twice
        ledger = db.run(lambda tx: {r[0] for r in tx.all("SELECT request_id FROM requests")})
        assert ledger == {
            codes.request_key("old-start-request-00001"),
            codes.request_key("old-rating-request-0001"),
        }
    finally:
        db.close()
    again = open_database(db_url)  # opening an upgraded database again changes nothing
    again.close()
