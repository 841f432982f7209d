"""Survey benchmark: rating submissions per second on SQLite, and on PostgreSQL with one and
with two server processes (``--workers 2``).

A real ``respira study serve`` on 127.0.0.1 and a client of 32 concurrent connections (aiohttp,
in this process). 200 participants each rate their 28 videos: per round,
every participant's next video is played (not timed), then every participant's rating is
submitted (timed) — each submission is a full, durable write (checked: the play, the order, the
replay ledger, the insert; SQLite commits with ``synchronous=FULL``). The baseline, measured in
the same run against the same server with the same client, is ``GET /api/health``: the HTTP
stack's own ceiling, so the ratio is the part of that ceiling a durable rating keeps.

Usage: ``python bench/bench_survey.py [--pg URL]`` (PostgreSQL from ``--pg`` or
``$RESPIRA_TEST_PG``, e.g. the URL ``scripts/start-postgres.sh`` prints; without one, only SQLite).
The placeholder videos last 0.2 s, under the 250 ms slack, so no rating has to wait for a video.
Target: ≥ 500 ratings/s on SQLite. With two workers the baseline is measured on the two workers
too, so each line's ratio says what part of its own HTTP ceiling a durable rating keeps; the
last column compares PostgreSQL's two workers with its one. The client, the server processes
and PostgreSQL share the machine's cores: on two cores a second worker can only win what the
first one left idle.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import re
import secrets
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from pathlib import Path
from urllib.parse import quote

import aiohttp

PARTICIPANTS = 200
CONCURRENCY = 32
HEALTH_REQUESTS = 6000
TARGET_SQLITE = 500.0
TOKEN = "bench-admin-token-0123456789"
READY = re.compile(r"survey on http://127\.0\.0\.1:(\d+)/")
DEMOGRAPHICS = {"age": "31-40", "gender": "male", "education": "phd", "region": "asia"}


class Server:
    def __init__(self, db_url: str, stimuli: Path, workers: int = 1):
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "respira.survey",
                "serve",
                "--db",
                db_url,
                "--stimuli",
                str(stimuli),
                "--port",
                "0",
                "--admin-token",
                TOKEN,
                "--workers",
                str(workers),
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        line = self.proc.stdout.readline()
        match = READY.search(line)
        if not match:
            self.proc.kill()
            raise SystemExit(f"bench_survey: the server did not start: {line}{self.proc.stdout.read()}")
        self.url = f"http://127.0.0.1:{match.group(1)}"
        threading.Thread(target=self.proc.stdout.read, daemon=True).start()

    def stop(self) -> None:
        self.proc.terminate()
        self.proc.wait(15)


async def bounded(jobs, limit: int):
    sem = asyncio.Semaphore(limit)

    async def run(job):
        async with sem:
            return await job

    return await asyncio.gather(*(run(j) for j in jobs))


async def measure(url: str) -> dict[str, float]:
    connector = aiohttp.TCPConnector(limit=CONCURRENCY)
    async with aiohttp.ClientSession(connector=connector) as http:

        async def post(path, body, code=None, expect=201):
            headers = {"Authorization": f"Bearer {code}"} if code else {}
            async with http.post(url + path, json=body, headers=headers) as r:
                data = await r.json()
                if r.status != expect:
                    raise SystemExit(f"bench_survey: {path} answered {r.status}: {data}")
                return data

        async def health():
            async with http.get(url + "/api/health") as r:
                await r.read()

        await bounded([health() for _ in range(500)], CONCURRENCY)  # warm-up
        t0 = time.perf_counter()
        await bounded([health() for _ in range(HEALTH_REQUESTS)], CONCURRENCY)
        health_rate = HEALTH_REQUESTS / (time.perf_counter() - t0)

        starts = await bounded(
            [
                post(
                    "/api/participants",
                    {
                        "request_id": str(uuid.uuid4()),
                        "consent": True,
                        "demographics": DEMOGRAPHICS,
                    },
                )
                for _ in range(PARTICIPANTS)
            ],
            CONCURRENCY,
        )
        people = [(s["resume_code"], s["session"]["trials"]) for s in starts]
        timed = 0.0
        for index in range(28):
            plays = await bounded(
                [
                    post(
                        "/api/session/play",
                        {"request_id": str(uuid.uuid4()), "position": index + 1},
                        code,
                    )
                    for code, _ in people
                ],
                CONCURRENCY,
            )
            bodies = [
                (
                    code,
                    {
                        "request_id": str(uuid.uuid4()),
                        "position": index + 1,
                        "state": trials[index]["state"],
                        "play_id": play["play_id"],
                        "rating": 1 + (index % 10),
                        "response_time_ms": 900,
                    },
                )
                for (code, trials), play in zip(people, plays, strict=True)
            ]
            t0 = time.perf_counter()
            await bounded(
                [post("/api/session/ratings", body, code) for code, body in bodies],
                CONCURRENCY,
            )
            timed += time.perf_counter() - t0
        async with http.get(url + "/api/admin/progress", headers={"Authorization": f"Bearer {TOKEN}"}) as r:
            stored = (await r.json())["ratings"]["total"]
        if stored != 28 * PARTICIPANTS:
            raise SystemExit(f"bench_survey: {stored} ratings stored, expected {28 * PARTICIPANTS}")
        return {"ratings": 28 * PARTICIPANTS / timed, "health": health_rate}


def run_backend(db_url: str, stimuli: Path, workers: int = 1) -> dict[str, float]:
    server = Server(db_url, stimuli, workers)
    try:
        return asyncio.run(measure(server.url))
    finally:
        server.stop()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--pg",
        default=os.environ.get("RESPIRA_TEST_PG"),
        help="PostgreSQL URL to measure too",
    )
    args = parser.parse_args()
    from respira.survey.placeholders import make_stimuli

    results: list[tuple[str, dict[str, float] | None, str]] = []
    with tempfile.TemporaryDirectory(prefix="respira-bench-") as tmp:
        stimuli = make_stimuli(Path(tmp) / "stimuli", seconds=0.2)
        results.append(
            (
                "SQLite (WAL, synchronous=FULL), 1 process",
                run_backend(f"sqlite:///{tmp}/survey.sqlite3", stimuli),
                f"≥ {TARGET_SQLITE:.0f}/s",
            )
        )
        if args.pg:
            import psycopg

            with psycopg.connect(args.pg, autocommit=True) as conn:
                version = conn.info.server_version
            for workers in (1, 2):
                schema = "bench_" + secrets.token_hex(4)
                with psycopg.connect(args.pg, autocommit=True) as conn:
                    conn.execute(f"CREATE SCHEMA {schema}")
                sep = "&" if "?" in args.pg else "?"
                try:
                    url = f"{args.pg}{sep}options={quote(f'-csearch_path={schema}')}"
                    measured = run_backend(url, stimuli, workers)
                finally:
                    with psycopg.connect(args.pg, autocommit=True) as conn:
                        conn.execute(f"DROP SCHEMA {schema} CASCADE")
                processes = "1 process" if workers == 1 else f"{workers} processes"
                name = f"PostgreSQL {version // 10000} (loopback), {processes}"
                results.append((name, measured, "–"))
        else:
            results.append(("PostgreSQL", None, "–"))
    print(
        f"Survey: {PARTICIPANTS} participants × 28 ratings, {CONCURRENCY} concurrent connections; "
        f"{os.cpu_count()} cores, Python {sys.version.split()[0]}\n"
    )
    print("| benchmark | result | baseline (same run) | ratio | 2 processes / 1 | target |")
    print("|---|---|---|---|---|---|")
    ok = True
    one = None
    for name, measured, target in results:
        if measured is None:
            print(f"| rating submissions, {name} | not measured (no --pg / $RESPIRA_TEST_PG) | | | | |")
            continue
        ratio = measured["ratings"] / measured["health"]
        scale = ""
        if name.startswith("PostgreSQL") and name.endswith("1 process"):
            one = measured["ratings"]
        elif name.startswith("PostgreSQL") and one:
            scale = f"{measured['ratings'] / one:.2f}×"
        print(
            f"| rating submissions, {name} | {measured['ratings']:,.0f}/s | GET /api/health "
            f"{measured['health']:,.0f}/s | {ratio:.2f} | {scale} | {target} |"
        )
        if name.startswith("SQLite") and measured["ratings"] < TARGET_SQLITE:
            ok = False
    if not ok:
        print(
            f"\nbench_survey: below the target of {TARGET_SQLITE:.0f} ratings/s on SQLite",
            file=sys.stderr,
        )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
