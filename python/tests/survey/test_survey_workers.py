"""More than one server process on one PostgreSQL database (issue 12, point 10).

The processes share nothing but the database — play ids, the replay ledger, resume state all
live there — so a participant's requests may go to any of them, and one may die mid-burst:

* two ``respira study serve`` on two ports, each participant's requests alternating between
  them, one SIGKILLed a third of the way (and started again): every acknowledged rating is stored
  exactly once, a request whose answer the kill lost gets it from the other process;
* ``respira study serve --workers 2``: two worker processes on one port under a supervisor; one
  worker SIGKILLed mid-burst is started again, and nothing is lost;
* ``--workers`` with SQLite is refused (one writer, one process).
"""

from __future__ import annotations

import asyncio
import signal
import time
from pathlib import Path

import httpx
import pytest
from survey_helpers import ADMIN, ServerProcess
from test_survey_load import Ledger, check_exactly_once, simulate, stored_participants, stored_ratings

from respira.cli import main as respira_main


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid``."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return sorted(found)


def test_two_processes_one_participant_one_killed(pg_url, stimuli, dist):
    n = 40
    a, b = ServerProcess(pg_url, stimuli).start(), ServerProcess(pg_url, stimuli).start()
    before_kill: dict = {}

    async def killer(ledger: Ledger) -> None:
        while len(ledger.acked) < 28 * n // 3:
            await asyncio.sleep(0.02)
        a.kill()  # SIGKILL: its requests in flight are lost on the way; sent again, to b
        before_kill.update(ledger.acked)
        await asyncio.sleep(1.0)
        await asyncio.to_thread(a.start)  # the same port

    try:
        ledger = asyncio.run(simulate([a, b], n, seed=10, during=killer))
        progress = httpx.get(b.url + "/api/admin/progress", headers=ADMIN).json()
    finally:
        a.stop()
        b.stop()
    assert before_kill and ledger.transport_errors > 0
    rows = stored_ratings(pg_url)
    by_key = check_exactly_once(rows, ledger, n)
    for key, value in before_kill.items():
        assert by_key.get(key) == value
    assert len(stored_participants(pg_url)) == n and progress["participants"]["completed"] == n
    assert set(ledger.server_errors) <= {"503 shutting_down"}, ledger.server_errors
    print(
        f"\n2 processes: killed one after {len(before_kill)} ratings, {ledger.transport_errors} requests "
        f"sent again (to the other), {len(rows)} ratings stored once each"
    )


def test_two_workers_on_one_port(pg_url, stimuli, dist):
    n = 40
    server = ServerProcess(pg_url, stimuli, extra=("--workers", "2")).start()
    seen: dict = {}

    async def killer(ledger: Ledger) -> None:
        workers = children(server.pid)
        seen["workers"] = workers
        while len(ledger.acked) < 28 * n // 3:
            await asyncio.sleep(0.02)
        victim = workers[0]
        import os

        os.kill(victim, signal.SIGKILL)
        seen["killed_at"] = len(ledger.acked)
        deadline = time.monotonic() + 20
        while True:  # the supervisor starts another
            now = children(server.pid)
            if len(now) == 2 and victim not in now:
                seen["after"] = now
                break
            assert time.monotonic() < deadline, now
            await asyncio.sleep(0.05)

    try:
        ledger = asyncio.run(simulate(server, n, seed=11, during=killer))
    finally:
        code = server.stop()
    assert len(seen["workers"]) == 2 and len(seen["after"]) == 2
    assert code == 0 and children(server.pid) == []
    rows = stored_ratings(pg_url)
    check_exactly_once(rows, ledger, n)
    assert len(stored_participants(pg_url)) == n
    log = "".join(server.log).splitlines()
    assert log[0].startswith("respira study: survey on ") and "2 worker processes" in log[0], log
    assert len(log) == 2 and "ended by SIGKILL; started again" in log[1], log
    print(
        f"\n--workers 2: pids {seen['workers']}; killed {seen['workers'][0]} after {seen['killed_at']} "
        f"ratings, restarted as {seen['after']}; {ledger.transport_errors} requests sent again; "
        f"{len(rows)} stored once"
    )


def test_workers_need_postgresql(capsys, tmp_path, stimuli):
    db = f"sqlite:///{tmp_path / 's.db'}"
    token = "a-long-enough-admin-token"
    args = ["study", "serve", "--stimuli", str(stimuli), "--db", db, "--workers", "2", "--admin-token", token]
    code = respira_main(args)
    err = capsys.readouterr().err
    assert code == 2 and "--workers 2 needs PostgreSQL" in err and err.count("\n") == 1, err


@pytest.mark.parametrize("value", ["0", "65", "two"])
def test_bad_worker_counts(capsys, stimuli, value):
    assert respira_main(["study", "serve", "--stimuli", str(stimuli), "--workers", value]) == 2
    err = capsys.readouterr().err
    assert "--workers" in err and err.count("\n") == 1
