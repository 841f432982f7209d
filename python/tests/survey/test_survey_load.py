"""Reliability on a real server over loopback, on both databases.

* 200 simulated participants at once, each through the whole survey, with random saves and
  resumes on "another device", reloads (some in the middle of a video), replayed requests (each
  gets the first answer again) and ratings sent before the video has ended; afterwards every
  acknowledged rating is stored exactly once, and nothing else is.
* The same with the server killed by SIGKILL in the middle and started again: every rating
  acknowledged before the kill is there; a request whose answer the kill lost, sent again, gets
  the answer it had, so every stored rating is acknowledged and no participant is left behind.

The server runs in a subprocess with its real clock (a rating waits for the video: 250 ms).
The simulated participants use aiohttp (httpx's async pool slows down badly with hundreds of
connections and would measure itself rather than the server).
"""

from __future__ import annotations

import asyncio
import json
import random
import signal
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import aiohttp
import httpx
from survey_helpers import ADMIN, ServerProcess, bearer, rid, start_body

from respira.survey import store
from respira.survey.db import open_database

DEADLINE_S = 150  # a bound on each simulation, whatever happens


@dataclass
class Ledger:
    acked: dict = field(default_factory=dict)  # (participant, position) → (state, rating)
    events: Counter = field(default_factory=Counter)
    completed: set = field(default_factory=set)
    transport_errors: int = 0
    server_errors: Counter = field(default_factory=Counter)  # "503 shutting_down", "500 not JSON", …


@dataclass
class Reply:
    status_code: int
    body: dict

    def json(self) -> dict:
        return self.body

    @property
    def text(self) -> str:
        return f"{self.status_code} {self.body}"


class Participant:
    """A simulated participant. With several servers (``bases``) each request goes to the next one
    in turn, and one sent again after a failure to the next one too."""

    def __init__(
        self,
        bases: str | list[str],
        client: aiohttp.ClientSession,
        ledger: Ledger,
        rng: random.Random,
        deadline: float,
    ):
        self.bases = [bases] if isinstance(bases, str) else list(bases)
        self.turn = rng.randrange(len(self.bases))
        self.client, self.ledger, self.rng, self.deadline = client, ledger, rng, deadline
        self.code = ""
        self.session: dict = {}

    @property
    def base(self) -> str:
        self.turn += 1
        return self.bases[self.turn % len(self.bases)]

    async def call(self, method: str, path: str, body: dict | None = None, code: str | None = None) -> Reply:
        """A request, sent again (same body, same request id) while the server cannot be reached."""
        headers = bearer(code) if code else {}
        while True:
            if time.monotonic() > self.deadline:
                raise TimeoutError(f"{method} {path}: the simulation ran out of time")
            try:
                async with self.client.request(
                    method, self.base + path, json=body, headers=headers
                ) as response:
                    status, text = response.status, await response.text()
            except (TimeoutError, aiohttp.ClientError, ConnectionError):
                self.ledger.transport_errors += 1
                await asyncio.sleep(0.1 + self.rng.random() * 0.2)
                continue
            try:
                answer = json.loads(text)
            except ValueError:
                answer = None
            if status >= 500:
                self.ledger.events["5xx"] += 1
                error = answer.get("error") if isinstance(answer, dict) else "not JSON"
                self.ledger.server_errors[f"{status} {error}"] += 1
                await asyncio.sleep(0.2)
                continue
            assert isinstance(answer, dict), f"{method} {path}: {status} {text[:200]}"
            return Reply(status, answer)

    async def reload(self) -> None:
        r = await self.call("GET", "/api/session", code=self.code)
        assert r.status_code == 200, r.text
        self.session = r.json()

    def acknowledge(self, trial: dict, body: dict, r: Reply) -> None:
        key = (self.session["participant"], trial["position"])
        assert key not in self.ledger.acked
        self.ledger.acked[key] = (trial["state"], body["rating"])
        self.session["trials"][trial["position"] - 1]["rated"] = True
        self.session["next_position"] = r.json()["next_position"]

    async def run(self) -> None:
        rng = self.rng
        await asyncio.sleep(rng.random() * 0.5)
        r = await self.call("POST", "/api/participants", start_body())  # a lost answer: the same code
        assert r.status_code == 201, r.text
        self.code, self.session = r.json()["resume_code"], r.json()["session"]
        while self.session["next_position"] is not None:
            trial = self.session["trials"][self.session["next_position"] - 1]
            dice = rng.random()
            if dice < 0.03:  # save; come back later on another device
                r = await self.call("POST", "/api/session/save", {"request_id": rid()}, self.code)
                assert r.status_code == 200, r.text
                await asyncio.sleep(rng.random() * 0.5)
                typed = self.code.lower().replace("-", " ")
                r = await self.call("POST", "/api/session/resume", {"request_id": rid()}, typed)
                assert r.status_code == 200, r.text
                await self.reload()
                self.ledger.events["save+resume"] += 1
                continue
            if dice < 0.07:  # reload the page
                await self.reload()
                self.ledger.events["reload"] += 1
                continue
            r = await self.call(
                "POST", "/api/session/play", {"request_id": rid(), "position": trial["position"]}, self.code
            )
            assert r.status_code == 201, r.text
            granted = r.json()
            body = {
                "request_id": rid(),
                "position": trial["position"],
                "state": trial["state"],
                "play_id": granted["play_id"],
                "rating": rng.randint(1, 10),
                "response_time_ms": rng.randint(200, 4000),
            }
            if dice < 0.10:  # too early: the video has not ended
                early = {**body, "request_id": rid()}
                r = await self.call("POST", "/api/session/ratings", early, self.code)
                if r.status_code == 201:  # it reached the server after the video's length
                    self.acknowledge(trial, early, r)
                    self.ledger.events["early, held up"] += 1
                    continue
                assert r.status_code == 409 and r.json()["error"] == "too_early", r.text
                self.ledger.events["too early"] += 1
            if 0.10 <= dice < 0.13:  # reload in the middle of the video
                await asyncio.sleep(rng.random() * granted["min_watch_ms"] / 1000)
                await self.reload()
                self.ledger.events["reload mid-video"] += 1
                continue
            await asyncio.sleep(granted["min_watch_ms"] / 1000 + rng.random() * 0.15)
            r = await self.call("POST", "/api/session/ratings", body, self.code)
            assert r.status_code == 201, f"rating refused: {r.status_code} {r.text}"
            self.acknowledge(trial, body, r)
            if rng.random() < 0.05:  # the same request again: the same answer, nothing changed
                again = await self.call("POST", "/api/session/ratings", body, self.code)
                assert (again.status_code, again.json()) == (201, r.json()), again.text
                self.ledger.events["replay"] += 1
        r = await self.call("POST", "/api/session/complete", {"request_id": rid()}, self.code)
        assert r.status_code == 200, r.text
        await self.reload()
        assert self.session["completed"]
        self.ledger.completed.add(self.session["participant"])


async def simulate(server, n: int, seed: int, during=None) -> Ledger:
    """``n`` participants through the whole survey on ``server`` (a ServerProcess, or a list of
    them: each participant's requests alternate between them)."""
    ledger = Ledger()
    deadline = time.monotonic() + DEADLINE_S
    servers = server if isinstance(server, list) else [server]
    connector = aiohttp.TCPConnector(limit=n * len(servers) + 8)
    async with aiohttp.ClientSession(connector=connector, timeout=aiohttp.ClientTimeout(total=20)) as client:
        people = [
            Participant([s.url for s in servers], client, ledger, random.Random(seed * 1000 + i), deadline)
            for i in range(n)
        ]
        tasks = [asyncio.create_task(p.run()) for p in people]
        if during is not None:
            tasks.append(asyncio.create_task(during(ledger)))
        await asyncio.gather(*tasks)
    return ledger


def stored_ratings(db_url: str) -> list[dict]:
    db = open_database(db_url)
    try:
        return db.run(store.rating_rows)
    finally:
        db.close()


def stored_participants(db_url: str) -> list[dict]:
    db = open_database(db_url)
    try:
        return db.run(store.participant_rows)
    finally:
        db.close()


def assert_no_client_details(db_url: str) -> None:
    """Every value stored (and, for SQLite, every byte of the files): no address, no user agent."""
    db = open_database(db_url)
    try:
        text = repr(
            db.run(
                lambda tx: [
                    tx.all(f"SELECT * FROM {t}")
                    for t in ("meta", "participants", "trials", "ratings", "requests")
                ]
            )
        )
    finally:
        db.close()
    blobs = [text.encode()]
    if db_url.startswith("sqlite:///"):
        path = db_url[len("sqlite:///") :]
        blobs += [p.read_bytes() for p in Path(path).parent.glob(Path(path).name + "*")]
    for blob in blobs:
        for needle in (
            b"127.0.0.1",
            b"localhost",
            b"aiohttp",
            b"Python/",
            b"Mozilla",
            b"User-Agent",
            b"user-agent",
        ):
            assert needle not in blob, needle


def check_exactly_once(rows: list[dict], ledger: Ledger, n: int) -> dict:
    keys = [(r["participant"], r["state"], r["condition"]) for r in rows]
    assert len(keys) == len(set(keys)), "a rating is stored twice"
    by_key = {(r["participant"], r["position"]): (r["state"], r["rating"]) for r in rows}
    assert len(by_key) == len(rows)
    for key, value in ledger.acked.items():
        assert by_key.get(key) == value, f"acknowledged {key} = {value}, stored {by_key.get(key)}"
    assert len(ledger.acked) == len(rows), "a rating is stored that was never acknowledged"
    assert len(ledger.completed) == n
    assert len(rows) == 28 * n
    assert Counter(r["participant"] for r in rows) == Counter({p: 28 for p in ledger.completed})
    return by_key


def test_200_participants_at_once(db_url, stimuli, dist):
    n = 200
    with ServerProcess(db_url, stimuli) as server:
        ledger = asyncio.run(simulate(server, n, seed=1))
        progress = httpx.get(server.url + "/api/admin/progress", headers=ADMIN).json()
        exported = httpx.get(server.url + "/api/admin/ratings.json", headers=ADMIN).json()
        csv_text = httpx.get(server.url + "/api/admin/ratings.csv", headers=ADMIN).text
        log = "".join(server.log)
    rows = stored_ratings(db_url)
    check_exactly_once(rows, ledger, n)
    # nothing was lost on the way: every rating stored was acknowledged
    assert len(ledger.acked) == 28 * n and ledger.transport_errors == 0
    assert exported == rows
    assert (
        csv_text.splitlines()[0] == ",".join(store.RATING_COLUMNS)
        and len(csv_text.splitlines()) == 28 * n + 1
    )
    assert progress["participants"]["completed"] == n and progress["ratings"]["total"] == 28 * n
    assert ledger.events["save+resume"] > 0 and ledger.events["reload"] > 0 and ledger.events["replay"] > 0
    # ("early, held up": an early rating that reached the server after the video's length; legal)
    assert (
        ledger.events["too early"] > 0 and ledger.events["reload mid-video"] > 0 and not ledger.events["5xx"]
    )
    # anonymous: the server wrote its start-up line and nothing else (no access log, no addresses)
    assert log.startswith("respira study: survey on ") and len(log.splitlines()) == 1, log
    # and nothing stored holds an address or a client's name for itself
    assert_no_client_details(db_url)
    print(f"\n{n} participants, {len(ledger.acked)} ratings, events {dict(ledger.events)}")


def test_sigkill_in_the_middle(db_url, stimuli, dist):
    n = 120
    server = ServerProcess(db_url, stimuli).start()
    before_kill: dict = {}

    async def killer(ledger: Ledger) -> None:
        while len(ledger.acked) < 28 * n // 3:
            await asyncio.sleep(0.02)
        server.kill()  # SIGKILL: no shutdown, no flush
        before_kill.update(ledger.acked)
        await asyncio.sleep(0.5)
        await asyncio.to_thread(server.start)  # the same port, the same database

    try:
        ledger = asyncio.run(simulate(server, n, seed=2, during=killer))
    finally:
        server.stop()
    assert server.port and before_kill and ledger.transport_errors > 0
    rows = stored_ratings(db_url)
    by_key = check_exactly_once(rows, ledger, n)
    for key, value in before_kill.items():
        assert by_key.get(key) == value, f"acknowledged before the kill, then lost: {key}"
    people = stored_participants(db_url)
    assert len(people) == n, "a participant was created twice (a lost answer to a creation)"
    print(
        f"\nkilled after {len(before_kill)} acknowledged ratings; {ledger.transport_errors} requests "
        "sent again"
    )


async def slow_body(port: int) -> asyncio.StreamReader:
    """A request whose body comes slowly (10 of its 100 bytes so far): the server is waiting."""
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    writer.write(
        b"POST /api/participants HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
        b"Content-Length: 100\r\n\r\n" + b"{" * 10
    )
    await writer.drain()
    reader.writer = writer  # kept open
    return reader


def test_sigterm_under_load(db_url, stimuli, dist):
    """SIGTERM a third of the way through 40 participants, while a client trickles a body: every
    request in flight is answered in JSON (its result, or 503 shutting_down, which the client
    sends again), the trickler at once; the server stops within seconds and logs nothing; started
    again, nothing acknowledged is lost and nothing is stored twice."""
    from test_survey_hostile import parse

    n = 40
    server = ServerProcess(db_url, stimuli).start()
    seen: dict = {}

    async def terminator(ledger: Ledger) -> None:
        while len(ledger.acked) < 28 * n // 3:
            await asyncio.sleep(0.02)
        trickler = await slow_body(server.port)
        await asyncio.sleep(0.3)  # the server has the head and waits for the rest
        t0 = time.monotonic()
        server.proc.send_signal(signal.SIGTERM)
        answer = await asyncio.wait_for(trickler.read(), 15)
        seen["trickler"] = (parse(answer), time.monotonic() - t0)
        trickler.writer.close()
        seen["code"] = await asyncio.to_thread(server.proc.wait, 30)
        seen["stopped_s"] = time.monotonic() - t0
        seen["log"] = "".join(server.log)
        seen["acked"] = len(ledger.acked)
        server.log.clear()
        await asyncio.to_thread(server.start)  # the same port, the same database

    try:
        ledger = asyncio.run(simulate(server, n, seed=3, during=terminator))
    finally:
        server.stop()
    (status, headers, body), took = seen["trickler"]
    assert status == 503 and json.loads(body)["error"] == "shutting_down", (status, body)
    assert headers["content-type"] == "application/json" and headers["x-content-type-options"] == "nosniff"
    assert took < 2, took  # not after uvicorn's grace period: at once
    assert seen["code"] in (0, -signal.SIGTERM) and seen["stopped_s"] < 10, seen
    assert seen["log"].startswith("respira study: survey on ") and len(seen["log"].splitlines()) == 1, seen[
        "log"
    ]
    # every 5xx a participant met was a JSON 503 shutting_down (sent again, then applied once)
    assert set(ledger.server_errors) <= {"503 shutting_down"}, ledger.server_errors
    rows = stored_ratings(db_url)
    check_exactly_once(rows, ledger, n)
    assert len(stored_participants(db_url)) == n
    print(
        f"\nSIGTERM after {seen['acked']} ratings: trickler answered 503 in {took:.2f} s, server stopped "
        f"in {seen['stopped_s']:.1f} s; {dict(ledger.server_errors)}, {ledger.transport_errors} sent again"
    )
