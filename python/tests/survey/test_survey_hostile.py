"""A real server on 127.0.0.1 against hostile and broken clients (issue 12): what a survey open to
the internet meets. Every answer is JSON with the security headers, nothing is logged but the
start-up line, nothing stored is lost.

What reaches the database (lone surrogates) runs on both backends; the HTTP layer's limits are
the same whatever the database, and run on SQLite.
"""

from __future__ import annotations

import json
import socket

import httpx
import pytest
from survey_helpers import ServerProcess, bearer, rid, start_body


def raw(port: int, data: bytes, timeout: float = 10) -> bytes:
    """Send ``data`` on a new connection and read until the server closes it (or ``timeout``)."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as sock:
        sock.sendall(data)
        chunks = []
        while True:
            try:
                chunk = sock.recv(65536)
            except TimeoutError:
                break
            if not chunk:
                break
            chunks.append(chunk)
    return b"".join(chunks)


def parse(answer: bytes) -> tuple[int, dict[str, str], bytes]:
    """(status, headers, body) of one HTTP/1.1 answer."""
    head, _, body = answer.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    status = int(lines[0].split()[1])
    headers = {}
    for line in lines[1:]:
        name, _, value = line.partition(":")
        headers[name.strip().lower()] = value.strip()
    return status, headers, body


def quiet(server: ServerProcess) -> None:
    """The server wrote its start-up line and nothing else."""
    log = "".join(server.log)
    assert log.startswith("respira study: survey on ") and len(log.splitlines()) == 1, log


@pytest.fixture
def server(db_url, stimuli, dist):
    """A real server on each backend."""
    with ServerProcess(db_url, stimuli) as srv:
        yield srv


@pytest.fixture
def http_server(tmp_path, stimuli, dist):
    """A real server on SQLite (for what the database has no part in)."""
    with ServerProcess(f"sqlite:///{tmp_path / 'survey.sqlite3'}", stimuli) as srv:
        yield srv


# ----- point 3: lone surrogates ---------------------------------------------------------------
def test_lone_surrogates_get_4xx_and_log_nothing(server):
    from test_survey_api import surrogate_requests

    base = server.url
    r = httpx.post(base + "/api/participants", json=start_body())
    code, session = r.json()["resume_code"], r.json()["session"]
    trial = session["trials"][0]
    granted = httpx.post(
        base + "/api/session/play", headers=bearer(code), json={"request_id": rid(), "position": 1}
    ).json()
    n = 0
    with httpx.Client(base_url=base) as client:
        for method, path, headers, body in surrogate_requests(code, trial, granted["play_id"]):
            content = None if body is None else json.dumps(body).encode()
            h = {**headers, "Content-Type": "application/json"} if body is not None else headers
            answer = client.request(method, path, headers=h, content=content)
            assert 400 <= answer.status_code < 500, (path, body, answer.text)
            assert answer.json()["error"]
            n += 1
    assert n > 30
    quiet(server)


# ----- point 1: connections, head size, read times --------------------------------------------------
def own_descriptors(unavailable, n: int) -> None:
    """This test process may open ``n`` sockets (raise the soft limit up to the hard one)."""
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    want = n + 200
    if soft < want:
        if hard != resource.RLIM_INFINITY and hard < want:
            unavailable(f"the test needs {want} file descriptors; the hard limit is {hard}")
        resource.setrlimit(resource.RLIMIT_NOFILE, (want, hard))


def participant_goes_through(base: str) -> None:
    """A participant starts and plays a video, each answer within 5 s."""
    with httpx.Client(base_url=base, timeout=5) as client:
        r = client.post("/api/participants", json=start_body())
        assert r.status_code == 201, r.text
        code = r.json()["resume_code"]
        r = client.post("/api/session/play", headers=bearer(code), json={"request_id": rid(), "position": 1})
        assert r.status_code == 201, r.text


def test_idle_connections_do_not_lock_participants_out(tmp_path, stimuli, dist, unavailable):
    """1,100 idle connections opened at once against a server started with the common soft
    limit of 1,024 descriptors (the issue's lock-out): the server raises its limit as far as the
    OS allows, holds at most --max-connections (1000) and closes the longest idle ones for new
    ones; a participant goes through at once."""
    own_descriptors(unavailable, 1100)
    with ServerProcess(f"sqlite:///{tmp_path / 'survey.sqlite3'}", stimuli, nofile=1024) as server:
        soft, hard = server.open_files_limit()
        assert soft == hard or soft >= 4096, (soft, hard)
        idle = []
        try:
            for _ in range(1100):
                idle.append(socket.create_connection(("127.0.0.1", server.port), timeout=5))
            # at once (not after the 10 s read timeout) the server has closed the 100 it has no room for
            evicted = closed_by_server(idle, at_least=100, within=3)
            participant_goes_through(server.url)
            print(
                f"\n1100 idle connections: descriptor limit {soft}/{hard}; "
                f"{evicted} closed at once, participant served"
            )
        finally:
            for sock in idle:
                sock.close()
        participant_goes_through(server.url)
    quiet(server)


def closed_by_server(socks: list[socket.socket], at_least: int, within: float) -> int:
    """How many of ``socks`` the server closed, waiting up to ``within`` s for ``at_least``."""
    import selectors
    import time

    sel = selectors.DefaultSelector()  # epoll: more than 1024 descriptors
    for sock in socks:
        sel.register(sock, selectors.EVENT_READ)
    closed = set()
    deadline = time.monotonic() + within
    while len(closed) < at_least and time.monotonic() < deadline:
        for key, _ in sel.select(timeout=0.1):
            sel.unregister(key.fileobj)
            closed.add(key.fileobj)
    sel.close()
    assert len(closed) >= at_least, f"{len(closed)} closed within {within} s"
    for sock in closed:
        assert sock.recv(1) == b""  # closed without a word
    return len(closed)


def head(size: int, end: bool) -> bytes:
    start = b"POST /api/participants HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Padding: "
    return start + b"a" * (size - len(start)) + (b"\r\n\r\n" if end else b"")


def assert_json_answer(answer: bytes, status: int, error: str) -> dict:
    got, headers, body = parse(answer)
    assert got == status, answer[:300]
    assert headers["content-type"] == "application/json"
    assert (
        headers["x-content-type-options"] == "nosniff" and "default-src" in headers["content-security-policy"]
    )
    assert headers["connection"] == "close" and headers["cache-control"] == "no-store"
    data = json.loads(body)
    assert data["error"] == error and data["message"], data
    return data


def test_an_oversized_head_is_refused_at_16_kib(http_server):
    server = http_server
    # unfinished: the server stops reading after 16 KiB and answers
    assert_json_answer(raw(server.port, head(17 * 1024, end=False)), 431, "head_too_large")
    # finished, in one piece
    assert_json_answer(raw(server.port, head(20 * 1024, end=True)), 431, "head_too_large")
    # 16 KiB less a little is fine
    ok = raw(
        server.port, head(15 * 1024, end=True).replace(b"HTTP/1.1\r\n", b"HTTP/1.1\r\nConnection: close\r\n")
    )
    assert parse(ok)[0] == 415  # (the head was read; the body is not JSON)
    quiet(server)


def test_eight_50_mb_heads_cost_no_memory(http_server):
    """The issue's eight unfinished 50 MB headers took the server from 121 MB to 597 MB: now
    each is cut off after 16 KiB, and the server's memory does not move."""
    import threading

    server = http_server
    before = server.rss_mb()
    sent: list[int] = []

    def flood() -> None:
        n = 0
        with socket.create_connection(("127.0.0.1", server.port), timeout=10) as sock:
            sock.sendall(head(100, end=False))
            chunk = b"a" * 65536
            try:
                while n < 50 * 1024 * 1024:
                    sock.sendall(chunk)
                    n += len(chunk)
            except (BrokenPipeError, ConnectionResetError, TimeoutError):
                pass
        sent.append(n)

    threads = [threading.Thread(target=flood) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    after = server.rss_mb()
    assert len(sent) == 8 and max(sent) < 8 * 1024 * 1024, sent  # cut off, long before 50 MB
    assert after - before < 30, (before, after)
    print(
        f"\n8 × 50 MB heads: cut off after {max(sent) // 1024} KiB at most; RSS {before:.0f} → {after:.0f} MB"
    )
    participant_goes_through(server.url)
    quiet(server)


@pytest.fixture
def strict(tmp_path, stimuli, dist):
    """A server that waits at most 2 s for a request's head, and 2 s more for its body."""
    with ServerProcess(
        f"sqlite:///{tmp_path / 'survey.sqlite3'}", stimuli, extra=("--read-timeout", "2")
    ) as srv:
        yield srv


def trickle(port: int, data: bytes, every: float) -> tuple[bytes, float]:
    """Send ``data`` a byte every ``every`` seconds until the server answers or closes; (what it
    sent back, seconds until then)."""
    import select
    import time

    t0 = time.monotonic()
    with socket.create_connection(("127.0.0.1", port), timeout=30) as sock:
        for i in range(len(data)):
            try:
                sock.sendall(data[i : i + 1])
            except (BrokenPipeError, ConnectionResetError):
                break
            readable, _, _ = select.select([sock], [], [], every)
            if readable:
                break
        chunks = []
        while True:
            try:
                chunk = sock.recv(65536)
            except ConnectionResetError:
                break
            if not chunk:
                break
            chunks.append(chunk)
    return b"".join(chunks), time.monotonic() - t0


def test_a_trickled_head_or_body_is_answered_408(strict):
    request = b"POST /api/participants HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
    answer, took = trickle(strict.port, request + b"X-Slow: " + b"a" * 100, every=0.5)
    assert_json_answer(answer, 408, "request_timeout")
    assert took < 5, took  # 2 s allowed, not "without end"
    print(f"\ntrickled head: 408 after {took:.1f} s", end="")
    body = json.dumps(start_body()).encode()
    head_ = request + f"Content-Length: {len(body)}\r\n\r\n".encode()
    with socket.create_connection(("127.0.0.1", strict.port), timeout=30) as sock:
        sock.sendall(head_)
        answer, took = trickle_on(sock, body, every=0.5)
    assert_json_answer(answer, 408, "request_timeout")
    assert took < 5, took
    print(f"; trickled body: 408 after {took:.1f} s")
    # an idle connection is closed without a word
    with socket.create_connection(("127.0.0.1", strict.port), timeout=30) as sock:
        assert sock.recv(100) == b""
    quiet(strict)


def trickle_on(sock: socket.socket, data: bytes, every: float) -> tuple[bytes, float]:
    import select
    import time

    t0 = time.monotonic()
    for i in range(len(data)):
        try:
            sock.sendall(data[i : i + 1])
        except (BrokenPipeError, ConnectionResetError):
            break
        if select.select([sock], [], [], every)[0]:
            break
    chunks = []
    while True:
        try:
            chunk = sock.recv(65536)
        except ConnectionResetError:
            break
        if not chunk:
            break
        chunks.append(chunk)
    return b"".join(chunks), time.monotonic() - t0


# ----- point 9: what uvicorn answered by itself ----------------------------------------------------
@pytest.mark.parametrize(
    "request_",
    [
        b"GARBAGE\r\n\r\n",
        b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nBad Header\r\n\r\n",
        b"GET /\xed\xa0\x80 HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n",
        b"POST /api/participants HTTP/1.1\r\nHost: 127.0.0.1\r\n"
        b"Content-Length: 5\r\nContent-Length: 7\r\n\r\n",
        b"POST /api/participants HTTP/1.1\r\nHost: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n\r\nZZ\r\n",
    ],
    ids=["garbage", "bad-header", "non-ascii-target", "two-lengths", "bad-chunk"],
)
def test_malformed_http_is_a_json_400_that_logs_nothing(http_server, request_):
    assert_json_answer(raw(http_server.port, request_), 400, "bad_request")
    quiet(http_server)


def test_the_host_must_be_named_on_a_real_server(tmp_path, stimuli, dist):
    db_url = f"sqlite:///{tmp_path / 'survey.sqlite3'}"
    with ServerProcess(db_url, stimuli, extra=("--allowed-host", "survey.example.org")) as srv:
        ok = raw(
            srv.port, b"GET /api/health HTTP/1.1\r\nHost: survey.example.org\r\nConnection: close\r\n\r\n"
        )
        assert parse(ok)[0] == 200
        for host in (b"127.0.0.1", b"evil.example"):
            answer = raw(
                srv.port, b"GET /api/health HTTP/1.1\r\nHost: " + host + b"\r\nConnection: close\r\n\r\n"
            )
            assert_json_answer(
                answer.replace(b"connection: close", b"connection: close"), 421, "unknown_host"
            )
        no_host = raw(srv.port, b"GET /api/health HTTP/1.0\r\n\r\n")
        assert parse(no_host)[0] == 400
    quiet(srv)
