"""The database layer: one interface over SQLite (:mod:`sqlite3`) and PostgreSQL (psycopg 3).

An *operation* is a plain function ``op(tx, *args)`` that reads and writes through a :class:`Tx`
and either returns a value or raises; it runs in one transaction, which commits only if the
operation returned. The store's operations (``store.py``) are written once, in SQL that both
databases accept (``?`` placeholders; ``INSERT … ON CONFLICT DO NOTHING``; integers for times).

``await db.write(op, …)`` runs a mutating operation and returns once its transaction is
**committed** — the server acknowledges a rating only then. ``await db.read(op, …)`` runs a
read-only one. Both take a ``timeout``: an operation that has not *begun* by then is dropped
and :class:`DatabaseBusy` is raised (nothing was done); one that has begun is waited for, so
its caller always learns its real outcome. A caller that is cancelled drops its operation in
the same way if it has not begun. Operations may not control their transaction (``BEGIN``,
``COMMIT``, ``SAVEPOINT`` … are refused by :class:`Tx`), and an operation that raises anything,
even ``KeyboardInterrupt``, fails alone: nothing an operation or a caller does stops the writer.

SQLite: one writer thread owns the only writing connection and commits in groups: it takes every
operation waiting in its queue (up to 256), runs each inside its own SAVEPOINT (a failing one is
rolled back alone), and commits them with one COMMIT, after which their callers are answered.
The file uses WAL with ``synchronous=FULL``, so a committed transaction survives the process
being killed and the machine losing power. Reads use per-thread connections (WAL lets them run
beside the writer).

PostgreSQL: a psycopg connection pool; each operation runs in a worker thread on one pooled
connection in one transaction (READ COMMITTED). Operations that must not interleave for a
participant lock its row first (``tx.lock`` adds ``FOR UPDATE``).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import queue
import re
import sqlite3
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

SCHEMA_VERSION = 3

#: the most trials a participant has (every preset set: a within-subjects design; config.MAX_TRIALS)
_MAX_POSITION = 56

_PARTICIPANTS = """CREATE TABLE IF NOT EXISTS participants (
        id TEXT PRIMARY KEY,
        code_hash TEXT NOT NULL UNIQUE,
        age TEXT NOT NULL,
        gender TEXT NOT NULL,
        education TEXT NOT NULL,
        region TEXT NOT NULL,
        platform TEXT,
        platform_pid TEXT,
        platform_study TEXT,
        platform_session TEXT,
        platform_sessions INTEGER,
        started_ms BIGINT NOT NULL,
        completed_ms BIGINT,
        completion_code TEXT,
        saves INTEGER NOT NULL DEFAULT 0,
        resumes INTEGER NOT NULL DEFAULT 0,
        design TEXT NOT NULL DEFAULT 'single' CHECK (design IN ('single', 'within', 'between')),
        presets TEXT)"""

# {name}: the table's name (the upgrade to version 3 builds them beside the old ones)
_TRIALS = """CREATE TABLE IF NOT EXISTS {name} (
        participant TEXT NOT NULL REFERENCES participants (id),
        position INTEGER NOT NULL CHECK (position BETWEEN 1 AND {max_position}),
        state TEXT NOT NULL,
        condition TEXT NOT NULL CHECK (condition IN ('control', 'expressive')),
        play_id TEXT,
        play_ms BIGINT,
        plays INTEGER NOT NULL DEFAULT 0,
        presets TEXT NOT NULL,
        PRIMARY KEY (participant, position),
        UNIQUE (participant, presets, state, condition))"""

_RATINGS = """CREATE TABLE IF NOT EXISTS {name} (
        participant TEXT NOT NULL,
        state TEXT NOT NULL,
        condition TEXT NOT NULL,
        position INTEGER NOT NULL,
        rating INTEGER NOT NULL CHECK (rating BETWEEN 1 AND 10),
        response_time_ms INTEGER NOT NULL CHECK (response_time_ms >= 0),
        rated_ms BIGINT NOT NULL,
        request_id TEXT NOT NULL UNIQUE,
        play_to_rating_ms BIGINT CHECK (play_to_rating_ms >= 0),
        presets TEXT NOT NULL,
        PRIMARY KEY (participant, presets, state, condition),
        UNIQUE (participant, position),
        FOREIGN KEY (participant, position) REFERENCES {trials} (participant, position))"""

SCHEMA = (
    """CREATE TABLE IF NOT EXISTS meta (
        key TEXT PRIMARY KEY,
        value TEXT NOT NULL)""",
    # design: how the session's sets were chosen (config.DESIGNS); presets: its one set (single,
    # between), NULL when it rates every set (within)
    _PARTICIPANTS,
    # presets: the preset set of the trial's video; a participant's positions run over all sets
    _TRIALS.format(name="trials", max_position=_MAX_POSITION),
    _RATINGS.format(name="ratings", trials="trials"),
    # the replay ledger: request_id is the request's key (codes.request_key: the SHA-256 of the id
    # the client made); fingerprint what it asked (codes.fingerprint); answer its result (JSON),
    # which the same request sent again gets back
    """CREATE TABLE IF NOT EXISTS requests (
        request_id TEXT PRIMARY KEY,
        participant TEXT,
        kind TEXT NOT NULL,
        at_ms BIGINT NOT NULL,
        fingerprint TEXT,
        answer TEXT)""",
)


def _migrate_1(tx: Tx) -> None:
    """Schema 1 → 2: the ledger keeps each request's answer and fingerprint, and the hash of its
    id instead of the id (rows of version 1 have neither answer nor fingerprint: sent again,
    they are refused as replays, as version 1 did); ratings keep the server's play-to-rating
    time (empty for those of version 1); participants how many sessions their platform id
    started."""
    from .codes import request_key

    tx.execute("ALTER TABLE participants ADD COLUMN platform_sessions INTEGER")
    tx.execute(
        "UPDATE participants SET platform_sessions = (SELECT COUNT(*) FROM participants q "
        "WHERE q.platform = participants.platform AND q.platform_pid = participants.platform_pid) "
        "WHERE platform_pid IS NOT NULL"
    )

    tx.execute("ALTER TABLE ratings ADD COLUMN play_to_rating_ms BIGINT CHECK (play_to_rating_ms >= 0)")
    tx.execute("ALTER TABLE requests ADD COLUMN fingerprint TEXT")
    tx.execute("ALTER TABLE requests ADD COLUMN answer TEXT")
    for (request_id,) in tx.all("SELECT request_id FROM requests"):
        tx.execute(
            "UPDATE requests SET request_id = ? WHERE request_id = ?", (request_key(request_id), request_id)
        )


def _migrate_2(tx: Tx) -> None:
    """Schema 2 → 3: two preset sets. Trials and ratings name the set of their video (every row
    of version 2 is ``paper2010``, the only set then), a participant's positions run to 56, and
    a participant rates each (set, state, condition) once; participants keep their design
    (``single`` before) and their set. Trials and ratings are built anew beside the old tables
    (SQLite cannot change a table's keys in place), filled from them, and take their names."""
    tx.execute(
        "ALTER TABLE participants ADD COLUMN design TEXT NOT NULL DEFAULT 'single' "
        "CHECK (design IN ('single', 'within', 'between'))"
    )
    tx.execute("ALTER TABLE participants ADD COLUMN presets TEXT")
    tx.execute("UPDATE participants SET presets = 'paper2010'")
    tx.execute(_TRIALS.format(name="trials_v3", max_position=_MAX_POSITION))
    tx.execute(
        "INSERT INTO trials_v3 (participant, position, state, condition, play_id, play_ms, plays, presets) "
        "SELECT participant, position, state, condition, play_id, play_ms, plays, 'paper2010' FROM trials"
    )
    tx.execute(_RATINGS.format(name="ratings_v3", trials="trials_v3"))
    tx.execute(
        "INSERT INTO ratings_v3 (participant, state, condition, position, rating, response_time_ms, "
        "rated_ms, request_id, play_to_rating_ms, presets) SELECT participant, state, condition, position, "
        "rating, response_time_ms, rated_ms, request_id, play_to_rating_ms, 'paper2010' FROM ratings"
    )
    tx.execute("DROP TABLE ratings")
    tx.execute("DROP TABLE trials")
    # SQLite rewrites ratings_v3's reference to trials_v3 (PostgreSQL's follows the table itself)
    tx.execute("ALTER TABLE trials_v3 RENAME TO trials")
    tx.execute("ALTER TABLE ratings_v3 RENAME TO ratings")


#: version → the function that brings a database of that version to the next one
MIGRATIONS: dict[int, Callable[[Tx], None]] = {1: _migrate_1, 2: _migrate_2}


class DatabaseError(RuntimeError):
    """The database cannot be opened or used (bad URL, unreachable server, newer schema)."""


class DatabaseBusy(RuntimeError):
    """An operation could not begin in time (a full queue, a held lock): it was not applied."""


#: Transaction control belongs to the database layer, never to an operation.
_CONTROL = re.compile(r"\s*(BEGIN|COMMIT|ROLLBACK|END|SAVEPOINT|RELEASE|PRAGMA|SET)\b", re.IGNORECASE)


#: statements already checked and translated, per dialect
_CHECKED: dict[tuple[str, str], str] = {}


def _failure(op: Any, error: BaseException) -> BaseException:
    """What the caller of a failed operation gets: its own exception, or — for what must not
    travel to an event loop (``KeyboardInterrupt``, ``SystemExit``, …) — a DatabaseError."""
    if isinstance(error, Exception):
        return error
    name = getattr(op, "__name__", "an operation")
    return DatabaseError(f"the operation {name} raised {type(error).__name__}; nothing of it was stored")


def _deliver(
    future: concurrent.futures.Future, result: Any = None, error: BaseException | None = None
) -> None:
    """Answer a caller, whatever state its future is in (a cancelled one is simply not answered)."""
    try:
        if error is None:
            future.set_result(result)
        else:
            future.set_exception(error)
    except concurrent.futures.InvalidStateError:
        pass


async def settle(
    future: concurrent.futures.Future, timeout: float | None = None, deadlines: set | None = None
) -> Any:
    """The outcome of an operation submitted as ``future``. If it has not begun within ``timeout``
    seconds — or when the caller cancels it meanwhile (``deadlines``: the set of waiting
    futures it is kept in; shutdown cancels them) — it is dropped and DatabaseBusy is raised;
    once it has begun it cannot be cancelled and is waited for to its end. If the caller is
    cancelled, an operation that has not begun is dropped too."""
    if timeout is not None and timeout <= 0:
        future.cancel()
    wrapped = asyncio.wrap_future(future)
    timer = (
        None
        if timeout is None or timeout <= 0
        else asyncio.get_running_loop().call_later(timeout, future.cancel)
    )
    if deadlines is not None:
        deadlines.add(future)
    try:
        return await wrapped
    except asyncio.CancelledError:
        task = asyncio.current_task()
        if future.cancelled() and (task is None or not task.cancelling()):  # dropped, not the caller's
            raise DatabaseBusy(
                "the database could not take this request in time; nothing was stored"
            ) from None
        future.cancel()
        raise
    finally:
        if timer is not None:
            timer.cancel()
        if deadlines is not None:
            deadlines.discard(future)


class Tx:
    """One transaction of an operation: SQL with ``?`` placeholders, in either dialect."""

    def __init__(self, conn: Any, dialect: str):
        self._conn = conn
        self.dialect = dialect

    def _sql(self, sql: str) -> str:
        known = _CHECKED.get((self.dialect, sql))
        if known is not None:
            return known
        if _CONTROL.match(sql):
            raise DatabaseError(f"an operation may not control its transaction ({sql.split()[0]})")
        # psycopg's placeholders are %s, so a literal % is written %%
        text = sql.replace("%", "%%").replace("?", "%s") if self.dialect == "postgresql" else sql
        if len(_CHECKED) < 4096:  # the store's statements are constant strings: a few dozen
            _CHECKED[self.dialect, sql] = text
        return text

    def execute(self, sql: str, params: Sequence[Any] = ()) -> int:
        """Run a statement; the number of rows it changed."""
        cur = self._conn.execute(self._sql(sql), tuple(params))
        return cur.rowcount

    def one(self, sql: str, params: Sequence[Any] = ()) -> tuple | None:
        return self._conn.execute(self._sql(sql), tuple(params)).fetchone()

    def all(self, sql: str, params: Sequence[Any] = ()) -> list[tuple]:
        return list(self._conn.execute(self._sql(sql), tuple(params)).fetchall())

    def lock_name(self, name: str) -> None:
        """Hold a lock on ``name`` until the end of the transaction (PostgreSQL: an advisory
        lock; SQLite's single writer needs nothing)."""
        if self.dialect == "postgresql":
            self._conn.execute("SELECT pg_advisory_xact_lock(hashtextextended(%s, 0))", (name,))

    def lock(self, sql: str, params: Sequence[Any] = ()) -> tuple | None:
        """``one`` for a SELECT whose rows must stay locked until the end of the transaction
        (PostgreSQL ``FOR UPDATE``; SQLite's single writer needs nothing)."""
        if self.dialect == "postgresql":
            sql += " FOR UPDATE"
        return self.one(sql, params)


Op = Callable[..., Any]


class Database:
    """The interface both backends implement: ``submit_write``/``submit_read`` hand an operation
    to the backend's threads and return its future; ``write``/``read`` await it (see
    :func:`settle`); ``run`` waits for a write synchronously (command line, tests)."""

    dialect: str
    url: str

    def submit_write(self, op: Op, args: tuple) -> concurrent.futures.Future:
        raise NotImplementedError

    def submit_read(self, op: Op, args: tuple) -> concurrent.futures.Future:
        raise NotImplementedError

    async def write(
        self, op: Op, *args: Any, timeout: float | None = None, deadlines: set | None = None
    ) -> Any:
        return await settle(self.submit_write(op, args), timeout, deadlines)

    async def read(
        self, op: Op, *args: Any, timeout: float | None = None, deadlines: set | None = None
    ) -> Any:
        return await settle(self.submit_read(op, args), timeout, deadlines)

    def run(self, op: Op, *args: Any) -> Any:
        """Run an operation synchronously (command line, tests); commits like ``write``."""
        return self.submit_write(op, args).result()

    def close(self) -> None:
        raise NotImplementedError


def _check_version(tx: Tx) -> None:
    for statement in SCHEMA:
        tx.execute(statement)
    tx.execute(
        "INSERT INTO meta (key, value) VALUES ('schema_version', ?) ON CONFLICT DO NOTHING",
        (str(SCHEMA_VERSION),),
    )
    version = int(tx.one("SELECT value FROM meta WHERE key = 'schema_version'")[0])
    if version > SCHEMA_VERSION:
        raise DatabaseError(
            f"the database has schema version {version}; this program knows version {SCHEMA_VERSION}"
        )
    while version < SCHEMA_VERSION:  # in the same transaction: all of it, or nothing
        MIGRATIONS[version](tx)
        version += 1
        tx.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(version),))


# ----- SQLite ---------------------------------------------------------------------------------
class SqliteDatabase(Database):
    dialect = "sqlite"
    BATCH = 256
    READERS = 8

    def __init__(self, path: Path):
        self.path = Path(path)
        self.url = f"sqlite:///{self.path}"
        if not self.path.parent.is_dir():
            raise DatabaseError(
                f"cannot create the database {str(self.path)!r}: folder "
                f"{str(self.path.parent)!r} does not exist"
            )
        self._idle_readers: queue.SimpleQueue = queue.SimpleQueue()  # as many as reads ran at once
        self._readers: list[sqlite3.Connection] = []
        self._readers_lock = threading.Lock()
        try:
            self._writer_conn = self._connect()
            self._writer_conn.execute("PRAGMA journal_mode=WAL")
            self._run_now(self._writer_conn, _check_version)
        except sqlite3.Error as error:
            raise DatabaseError(f"cannot open the SQLite database {str(self.path)!r}: {error}") from None
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._reading = concurrent.futures.ThreadPoolExecutor(self.READERS, thread_name_prefix="respira-read")
        self._thread = threading.Thread(target=self._writer, name="respira-sqlite-writer", daemon=True)
        self._thread.start()
        self._closed = False

    def _connect(self) -> sqlite3.Connection:
        conn = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False, timeout=30)
        conn.execute("PRAGMA synchronous=FULL")
        conn.execute("PRAGMA foreign_keys=ON")
        conn.execute("PRAGMA busy_timeout=30000")
        return conn

    def _run_now(self, conn: sqlite3.Connection, op: Op, *args: Any) -> Any:
        conn.execute("BEGIN IMMEDIATE")
        try:
            result = op(Tx(conn, self.dialect), *args)
        except BaseException:
            conn.execute("ROLLBACK")
            raise
        conn.execute("COMMIT")
        return result

    def _writer(self) -> None:
        conn = self._writer_conn
        while True:
            item = self._queue.get()
            if item is None:
                break
            batch = [item]
            while len(batch) < self.BATCH:
                try:
                    more = self._queue.get_nowait()
                except queue.Empty:
                    break
                if more is None:
                    self._queue.put(None)
                    break
                batch.append(more)
            try:
                self._commit_batch(conn, batch)
            except BaseException as error:  # noqa: BLE001 - the writer outlives anything
                failure = DatabaseError(f"SQLite: the group commit failed ({type(error).__name__})")
                for _, _, future in batch:
                    _deliver(future, error=failure)
                try:
                    if conn.in_transaction:
                        conn.execute("ROLLBACK")
                except sqlite3.Error:
                    pass
        conn.close()

    def _commit_batch(self, conn: sqlite3.Connection, batch: list) -> None:
        # a caller that gave up before its operation began: the operation is dropped, never run
        live = [(op, args, future) for op, args, future in batch if future.set_running_or_notify_cancel()]
        if not live:
            return
        outcomes: list[tuple[concurrent.futures.Future, Any, BaseException | None]] = []
        try:
            conn.execute("BEGIN IMMEDIATE")
            tx = Tx(conn, self.dialect)
            for op, args, future in live:
                conn.execute("SAVEPOINT op")
                try:
                    result = op(tx, *args)
                except BaseException as error:  # the operation's own refusal, or a DB error
                    conn.execute("ROLLBACK TO op")
                    conn.execute("RELEASE op")
                    outcomes.append((future, None, _failure(op, error)))
                else:
                    conn.execute("RELEASE op")
                    outcomes.append((future, result, None))
            conn.execute("COMMIT")
        except sqlite3.Error as error:  # nothing of this batch is stored
            try:
                conn.execute("ROLLBACK")
            except sqlite3.Error:
                pass
            failure = DatabaseError(f"SQLite: {error}")
            for _, _, future in live:
                _deliver(future, error=failure)
            return
        for future, result, error in outcomes:
            _deliver(future, result, error)

    def submit_write(self, op: Op, args: tuple) -> concurrent.futures.Future:
        if self._closed:
            raise DatabaseError("the database is closed")
        if not self._thread.is_alive():
            raise DatabaseError("SQLite: the writer has stopped")
        future: concurrent.futures.Future = concurrent.futures.Future()
        self._queue.put((op, args, future))
        return future

    def _read_now(self, op: Op, args: tuple) -> Any:
        try:
            conn = self._idle_readers.get_nowait()
        except queue.Empty:
            conn = self._connect()
            conn.execute("PRAGMA query_only=ON")
            with self._readers_lock:
                self._readers.append(conn)
        try:
            conn.execute("BEGIN")
            try:
                return op(Tx(conn, self.dialect), *args)
            except sqlite3.Error as error:
                raise DatabaseError(f"SQLite: {error}") from None
            except Exception:
                raise
            except BaseException as error:
                raise _failure(op, error) from None
            finally:
                conn.execute("ROLLBACK")
        finally:
            self._idle_readers.put(conn)

    def submit_read(self, op: Op, args: tuple) -> concurrent.futures.Future:
        if self._closed:
            raise DatabaseError("the database is closed")
        return self._reading.submit(self._read_now, op, args)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._queue.put(None)
        self._thread.join()
        self._reading.shutdown(wait=True, cancel_futures=True)
        with self._readers_lock:
            for conn in self._readers:
                try:
                    conn.close()
                except sqlite3.Error:
                    pass
            self._readers.clear()


# ----- PostgreSQL -----------------------------------------------------------------------------
class PostgresDatabase(Database):
    dialect = "postgresql"

    def __init__(self, url: str, max_connections: int = 8, timeout: float = 10.0):
        try:
            import psycopg
            from psycopg_pool import ConnectionPool
        except ImportError as error:  # pragma: no cover - a dependency of the package
            raise DatabaseError(f"PostgreSQL needs psycopg 3 and psycopg-pool ({error})") from None
        self.url = url
        self._psycopg = psycopg
        self.timeout = timeout
        try:
            with psycopg.connect(url, connect_timeout=10) as conn:
                with conn.transaction():
                    # one server-side lock, so two servers starting at once create the tables once
                    conn.execute("SELECT pg_advisory_xact_lock(7306532)")
                    _check_version(Tx(conn, self.dialect))
        except psycopg.Error as error:
            raise DatabaseError(
                f"cannot open the PostgreSQL database {_redact(url)}: {str(error).strip()}"
            ) from None
        lock_ms = max(1, int(timeout * 1000))

        def configure(conn: Any) -> None:
            # a lock held too long (another worker's transaction, an operator's session) ends
            # the waiting operation, which is then rolled back and answered "busy"
            conn.execute(f"SET lock_timeout = {lock_ms}")
            conn.execute(f"SET statement_timeout = {3 * lock_ms}")
            conn.commit()

        self._pool = ConnectionPool(
            url,
            min_size=2,
            max_size=max_connections,
            open=True,
            kwargs={"connect_timeout": 10},
            configure=configure,
            timeout=timeout,
            name="respira",
        )
        self._pool.wait(timeout=30)
        # one thread per pooled connection: an operation queued here has not begun (and can be dropped)
        self._threads = concurrent.futures.ThreadPoolExecutor(
            max_connections, thread_name_prefix="respira-pg"
        )
        self._closed = False

    def _run_now(self, op: Op, args: tuple, readonly: bool = False) -> Any:
        psycopg = self._psycopg
        from psycopg_pool import PoolTimeout

        try:
            with self._pool.connection(timeout=self.timeout) as conn:
                if readonly:
                    conn.read_only = True
                try:
                    with conn.transaction():
                        try:
                            return op(Tx(conn, self.dialect), *args)
                        except Exception:
                            raise
                        except BaseException as error:
                            raise _failure(op, error) from None
                finally:
                    if readonly:
                        conn.read_only = False
        except PoolTimeout:
            raise DatabaseBusy("every database connection is busy; nothing was stored") from None
        except (psycopg.errors.LockNotAvailable, psycopg.errors.QueryCanceled):
            raise DatabaseBusy(
                "the database is busy (a lock was held too long); nothing was stored"
            ) from None
        except psycopg.OperationalError as error:
            raise DatabaseError(f"PostgreSQL: {str(error).strip()}") from None

    def submit_write(self, op: Op, args: tuple) -> concurrent.futures.Future:
        if self._closed:
            raise DatabaseError("the database is closed")
        return self._threads.submit(self._run_now, op, args)

    def submit_read(self, op: Op, args: tuple) -> concurrent.futures.Future:
        if self._closed:
            raise DatabaseError("the database is closed")
        return self._threads.submit(self._run_now, op, args, True)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._threads.shutdown(wait=True, cancel_futures=True)
        self._pool.close()


def _redact(url: str) -> str:
    parts = urlsplit(url)
    if parts.password:
        netloc = parts.netloc.replace(f":{parts.password}@", ":***@")
        return parts._replace(netloc=netloc).geturl()
    return url


def open_database(url: str, timeout: float = 10.0) -> Database:
    """``sqlite:///relative.db``, ``sqlite:////absolute.db``, a plain file path, or
    ``postgresql://user@host:port/db`` (any libpq URL, ``postgres://`` too). ``timeout``: how
    long a PostgreSQL operation may wait for a connection or a lock before it is refused."""
    scheme = urlsplit(url).scheme.lower() if "://" in url else ""
    if scheme in ("postgresql", "postgres"):
        return PostgresDatabase(url, timeout=timeout)
    if scheme == "sqlite":
        path = url[len("sqlite:///") :] if url.lower().startswith("sqlite:///") else ""
        if not path:
            raise DatabaseError(f"bad SQLite URL {url!r}: expected sqlite:///FILE")
        return SqliteDatabase(Path(path))
    if scheme:
        raise DatabaseError(
            f"unsupported database URL {_redact(url)!r}: use sqlite:///FILE or postgresql://USER@HOST:PORT/DB"
        )
    return SqliteDatabase(Path(url))
