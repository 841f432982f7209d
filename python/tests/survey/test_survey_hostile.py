"""A real server on 127.0.0.1 against hostile and broken clients (issue 12): what a survey open to
the internet meets. Every answer is JSON with the security headers, nothing is logged but the
start-up line, nothing stored is lost.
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
    with ServerProcess(db_url, stimuli) as srv:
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
