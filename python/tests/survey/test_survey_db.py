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
