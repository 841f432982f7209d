"""The survey's HTTP server: uvicorn, with the limits a server on the open internet needs.

uvicorn's httptools protocol, extended (:class:`SurveyProtocol`) so that no client can hold the
server without sending a request:

* **connections**: at most ``max_connections`` at once. A new connection beyond that closes the
  one that has waited longest for a request (an idle keep-alive connection, an unfinished
  head); only when every connection is inside a request is the new one refused (503 ``busy``).
  The process's soft limit of file descriptors is raised to its hard limit at start, and
  ``max_connections`` kept below it.
* **the request's head** (request line and headers) must arrive whole within ``read_timeout``
  seconds of the connection becoming ready for it (accepted, or done with its previous
  request) — else 408 ``request_timeout`` — and be at most ``max_head`` bytes (16 KiB) — else
  431 ``head_too_large``, read no further. A connection that sent nothing is closed without a word.
* **the body** must arrive whole within ``read_timeout`` seconds of the head (the app's
  :class:`~respira.survey.server.Guard` counts it, and its 8 KiB).
* malformed requests get 400 ``bad_request``. Every such answer is JSON with the security
  headers, and closes the connection; none is logged.

:class:`SurveyServer` tells the app when shutdown begins (``Survey.begin_drain``), so that it
answers ``503 shutting_down`` instead of waiting for bodies (see ``server.py``).
"""

from __future__ import annotations

import asyncio
import json
import resource
import socket
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import httptools
import uvicorn
from uvicorn.protocols.http.httptools_impl import STATUS_LINE, HttpToolsProtocol

from .server import SECURITY_HEADERS, Guard

#: file descriptors kept free beside the connections (database pool, SQLite readers, videos, log)
RESERVED_FDS = 128


@dataclass(frozen=True)
class Limits:
    """What the server allows a client (see the module's docstring)."""

    max_connections: int = 1000
    read_timeout: float = 10.0
    max_head: int = 16 * 1024
    keep_alive: int = 5  # seconds an idle keep-alive connection is kept open
    drain: float = 3.0  # seconds in-flight writes may still begin once shutdown has begun


def raise_fd_limit() -> int:
    """Raise the soft limit of open files to the hard one (where the OS allows); the soft limit."""
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    want = hard if hard != resource.RLIM_INFINITY else max(soft, 65536)
    if soft == resource.RLIM_INFINITY or soft >= want:
        return soft if soft != resource.RLIM_INFINITY else want
    try:
        resource.setrlimit(resource.RLIMIT_NOFILE, (want, hard))
    except (ValueError, OSError):
        return soft
    return want


def answer_bytes(
    status: int, error: str, message: str, extra_headers: list[tuple[bytes, bytes]] = ()
) -> bytes:
    """A whole HTTP/1.1 answer ``{"error", "message"}`` that closes the connection."""
    body = json.dumps({"error": error, "message": message}).encode()
    headers = [
        (b"content-type", b"application/json"),
        (b"content-length", str(len(body)).encode()),
        (b"connection", b"close"),
        (b"cache-control", b"no-store"),
        *SECURITY_HEADERS,
        *extra_headers,
    ]
    return STATUS_LINE[status] + b"".join(k + b": " + v + b"\r\n" for k, v in headers) + b"\r\n" + body


class SurveyProtocol(HttpToolsProtocol):
    """uvicorn's httptools protocol with the survey's limits (made by :func:`protocol_class`)."""

    limits: Limits = Limits()
    guard: Guard | None = None

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.limit_concurrency = None  # uvicorn's check answers in plain text and logs: ours instead
        self._waiting = False  # between requests: waiting for (the rest of) a request's head
        self._head_bytes = 0
        self._timer: asyncio.TimerHandle | None = None
        self._refused = False

    # -- the book of connections waiting for a request, oldest first (one per server) --
    @property
    def _book(self) -> OrderedDict:
        book = getattr(self.server_state, "respira_waiting", None)
        if book is None:
            book = self.server_state.respira_waiting = OrderedDict()
        return book

    def _start_waiting(self) -> None:
        self._waiting = True
        self._head_bytes = 0
        self._book.pop(self, None)
        self._book[self] = None
        if self._timer is not None:
            self._timer.cancel()
        self._timer = self.loop.call_later(self.limits.read_timeout, self._head_timeout)

    def _stop_waiting(self) -> None:
        self._waiting = False
        self._book.pop(self, None)
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def _refuse(self, status: int, error: str, message: str, extra: list[tuple[bytes, bytes]] = ()) -> None:
        """Answer with JSON and close the connection, reading nothing more."""
        self._stop_waiting()
        self._refused = True
        if not self.transport.is_closing():
            self.transport.write(answer_bytes(status, error, message, extra))
            self.transport.close()

    def _head_timeout(self) -> None:
        self._timer = None
        if not self._waiting or self.transport.is_closing():
            return
        if self._head_bytes == 0:  # idle: close without a word
            self._stop_waiting()
            self.transport.close()
            return
        self._refuse(
            408,
            "request_timeout",
            f"the request's head did not arrive within {self.limits.read_timeout:g} s; nothing was read",
        )

    # -- asyncio.Protocol --
    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        if len(self.connections) > self.limits.max_connections:
            victim = next((c for c in self._book if c is not self), None)
            if victim is not None:
                victim._stop_waiting()
                victim.transport.close()
            else:
                self._refused = True
                transport.write(
                    answer_bytes(503, "busy", "the server has no room for another connection; try again soon")
                )
                transport.close()
                return
        self._start_waiting()

    def connection_lost(self, exc: Exception | None) -> None:
        self._stop_waiting()
        super().connection_lost(exc)

    def data_received(self, data: bytes) -> None:
        if self._refused or self.parser is None:
            return
        self._unset_keepalive_if_required()
        if self._waiting:
            self._head_bytes += len(data)
        try:
            self.parser.feed_data(data)
        except httptools.HttpParserUpgrade:  # no upgrades here: the request is answered, then closed
            if self.cycle is not None:
                self.cycle.keep_alive = False
        except httptools.HttpParserError:
            self._refuse(400, "bad_request", "the request is not valid HTTP/1.1")
            return
        if self._waiting and self._head_bytes > self.limits.max_head:
            self._head_too_large()

    def _head_too_large(self) -> None:
        self._refuse(
            431,
            "head_too_large",
            f"the request's head (request line and headers) is larger than {self.limits.max_head} bytes",
        )

    # -- httptools callbacks --
    def on_message_begin(self) -> None:
        if not self._refused:
            super().on_message_begin()

    def on_url(self, url: bytes) -> None:
        if not self._refused:
            super().on_url(url)

    def on_header(self, name: bytes, value: bytes) -> None:
        if not self._refused:
            super().on_header(name, value)

    def on_headers_complete(self) -> None:
        if self._refused:
            return
        self._stop_waiting()
        size = len(self.url) + sum(len(n) + len(v) + 4 for n, v in self.headers)
        if size > self.limits.max_head:
            self._head_too_large()
            return
        try:
            self.url.decode("ascii")
        except UnicodeDecodeError:
            self._refuse(400, "bad_request", "the request's target is not ASCII (percent-encode it)")
            return
        guard = self.guard
        if guard is not None and guard.survey is not None and guard.survey.draining:
            self._refuse(503, "shutting_down", guard.survey.SHUTTING_DOWN, [(b"retry-after", b"2")])
            return
        super().on_headers_complete()
        if self.scope is not None:  # when the request arrived (for "has the video had time to play")
            self.scope["respira.arrived_ms"] = int(time.time() * 1000)  # type: ignore[typeddict-unknown-key]

    def on_body(self, body: bytes) -> None:
        if not self._refused and self.cycle is not None:
            super().on_body(body)

    def on_message_complete(self) -> None:
        if not self._refused and self.cycle is not None:
            super().on_message_complete()

    def on_response_complete(self) -> None:
        super().on_response_complete()
        if self.transport.is_closing() or self._refused:
            return
        if self.cycle is None or self.cycle.response_complete:  # ready for the next request
            self._start_waiting()

    def send_400_response(self, msg: str) -> None:  # uvicorn's plain-text 400, never used
        self._refuse(400, "bad_request", "the request is not valid HTTP/1.1")


def protocol_class(limits: Limits, guard: Guard) -> type[SurveyProtocol]:
    """A SurveyProtocol for these limits and this app."""
    return type("BoundSurveyProtocol", (SurveyProtocol,), {"limits": limits, "guard": guard})


class SurveyServer(uvicorn.Server):
    """uvicorn's server, telling the app when shutdown begins (before uvicorn's own steps)."""

    def __init__(self, config: uvicorn.Config, guard: Guard):
        super().__init__(config)
        self.guard = guard

    async def shutdown(self, sockets: list[socket.socket] | None = None) -> None:
        if self.guard.survey is not None:
            self.guard.survey.begin_drain()
        await super().shutdown(sockets)


def effective_limits(limits: Limits) -> tuple[Limits, str | None]:
    """Raise the descriptor limit; the limits the server can keep, and a warning if it had to
    lower ``max_connections`` below what was asked."""
    soft = raise_fd_limit()
    room = soft - RESERVED_FDS
    if room >= limits.max_connections:
        return limits, None
    fitted = Limits(**{**limits.__dict__, "max_connections": max(16, room)})
    return fitted, (
        f"the limit of open files ({soft}) allows {fitted.max_connections} connections, not "
        f"{limits.max_connections} (raise it: ulimit -n, or LimitNOFILE= in the systemd unit)"
    )


def serve(guard: Guard, sock: socket.socket, limits: Limits) -> None:
    """Run the survey's app on the listening socket ``sock`` until SIGTERM/SIGINT."""
    config = uvicorn.Config(
        guard,
        http=protocol_class(limits, guard),
        ws="none",
        lifespan="on",
        log_level="warning",
        access_log=False,
        server_header=False,
        proxy_headers=False,
        timeout_keep_alive=limits.keep_alive,
        timeout_graceful_shutdown=int(limits.drain + limits.read_timeout + 5),
    )
    SurveyServer(config, guard).run(sockets=[sock])
