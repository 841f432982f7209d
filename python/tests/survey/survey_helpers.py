"""Shared helpers of the survey tests: a survey server in a subprocess, a participant client."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

ADMIN_TOKEN = "test-admin-token-0123456789"
DEMOGRAPHICS = {"age": "21-30", "gender": "female", "education": "masters", "region": "europe"}
READY = re.compile(r"survey on http://127\.0\.0\.1:(\d+)/")
REPO = Path(__file__).resolve().parents[3]
DIST = REPO / "survey" / "dist"


def rid() -> str:
    return str(uuid.uuid4())


def start_body(**extra) -> dict:
    return {"request_id": rid(), "consent": True, "demographics": dict(DEMOGRAPHICS), **extra}


def bearer(code: str) -> dict:
    return {"Authorization": f"Bearer {code}"}


ADMIN = bearer(ADMIN_TOKEN)


class ServerProcess:
    """``python -m respira.survey serve`` on 127.0.0.1, its stderr collected in ``self.log``."""

    def __init__(
        self,
        db_url: str,
        stimuli: Path,
        port: int = 0,
        extra: tuple[str, ...] = (),
        nofile: int | None = None,
        env: dict[str, str] | None = None,
    ):
        self.db_url, self.stimuli, self.extra = db_url, stimuli, extra
        self.port = port
        self.nofile = nofile  # the soft limit of file descriptors the server starts with
        self.env = env or {}
        self.log: list[str] = []
        self.proc: subprocess.Popen | None = None

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self, timeout: float = 30) -> ServerProcess:
        env = {**os.environ, "PYTHONUNBUFFERED": "1", **self.env}
        env.pop("RESPIRA_ADMIN_TOKEN", None)
        nofile = self.nofile

        def limit() -> None:
            if nofile is not None:
                import resource

                hard = resource.getrlimit(resource.RLIMIT_NOFILE)[1]
                resource.setrlimit(resource.RLIMIT_NOFILE, (nofile, hard))

        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "respira.survey",
                "serve",
                "--db",
                self.db_url,
                "--stimuli",
                str(self.stimuli),
                "--port",
                str(self.port),
                "--admin-token",
                ADMIN_TOKEN,
                "--dist",
                str(DIST),
                *self.extra,
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
            preexec_fn=limit if nofile is not None else None,
        )
        ready = threading.Event()

        def drain(stream) -> None:
            for line in stream:
                self.log.append(line)
                match = READY.search(line)
                if match:
                    self.port = int(match.group(1))
                    ready.set()

        threading.Thread(target=drain, args=(self.proc.stdout,), daemon=True).start()
        deadline = time.monotonic() + timeout
        while not ready.wait(0.05):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise RuntimeError("the survey server did not start:\n" + "".join(self.log))
        return self

    @property
    def pid(self) -> int:
        assert self.proc is not None
        return self.proc.pid

    def rss_mb(self) -> float:
        """The server's resident memory, MB."""
        for line in Path(f"/proc/{self.pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
        raise AssertionError("no VmRSS")

    def open_files_limit(self) -> tuple[int, int]:
        """The server's (soft, hard) limit of open files."""
        for line in Path(f"/proc/{self.pid}/limits").read_text().splitlines():
            if line.startswith("Max open files"):
                soft, hard = line.split()[3:5]
                return int(soft), int(hard)
        raise AssertionError("no limit")

    def kill(self) -> None:
        """SIGKILL: no shutdown of any kind."""
        assert self.proc is not None
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(10)

    def stop(self) -> int | None:
        if self.proc is None or self.proc.poll() is not None:
            return None if self.proc is None else self.proc.returncode
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait(5)

    def __enter__(self) -> ServerProcess:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def table_counts(db) -> dict[str, int]:
    """Rows per table (through the survey's own database layer)."""

    def op(tx):
        return {
            t: tx.one(f"SELECT COUNT(*) FROM {t}")[0]
            for t in ("participants", "trials", "ratings", "requests", "meta")
        }

    return db.run(op)


def snapshot(db) -> tuple:
    """Everything stored, to show that a refused request changed nothing."""

    def op(tx):
        return tuple(
            tuple(tx.all(f"SELECT * FROM {t} ORDER BY 1, 2"))
            for t in ("participants", "trials", "ratings", "requests")
        )

    return db.run(op)


class HeldWrites:
    """While inside, no write of ``participant`` can begin: on SQLite the one writer is kept busy
    by an operation that waits; on PostgreSQL another session holds the participant's row lock."""

    def __init__(self, db, participant: str, db_url: str):
        self.db, self.participant, self.db_url = db, participant, db_url

    def __enter__(self) -> HeldWrites:
        if self.db.dialect == "sqlite":
            started, self.gate = threading.Event(), threading.Event()

            def hold(tx):
                started.set()
                self.gate.wait(30)

            self.future = self.db.submit_write(hold, ())
            assert started.wait(10)
        else:
            import psycopg

            self.conn = psycopg.connect(self.db_url)
            self.conn.execute("SELECT id FROM participants WHERE id = %s FOR UPDATE", (self.participant,))
            self.pid = self.conn.execute("SELECT pg_backend_pid()").fetchone()[0]
        return self

    def waiting(self) -> int:
        """How many writes wait behind the hold."""
        if self.db.dialect == "sqlite":
            return self.db._queue.qsize()
        import psycopg

        with psycopg.connect(self.db_url, autocommit=True) as conn:
            return conn.execute(
                "SELECT count(*) FROM pg_stat_activity WHERE %s = ANY(pg_blocking_pids(pid))", (self.pid,)
            ).fetchone()[0]

    def wait_for_waiter(self, timeout: float = 10) -> None:
        """Return once a write waits behind the hold."""
        deadline = time.monotonic() + timeout
        while not self.waiting():
            assert time.monotonic() < deadline, "no write came to wait behind the hold"
            time.sleep(0.01)

    def __exit__(self, *exc) -> None:
        if self.db.dialect == "sqlite":
            self.gate.set()
            self.future.result(30)
        else:
            self.conn.rollback()
            self.conn.close()
