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
    """uvicorn's httptools protocol with the survey's limits (made by :func:`protocol_class`).

    A connection is in one of three phases: waiting for a request's head (``head``), reading a
    request's body (``body``), or with the app (``app``: the request is read, the answer is on
    its way). The first two have a deadline, kept by one timer per connection that moves with it.
    """

    limits: Limits = Limits()
    guard: Guard | None = None

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.limit_concurrency = None  # uvicorn's check answers in plain text and logs: ours instead
        self._phase: str | None = None
        self._head_bytes = 0  # bytes received since the connection began waiting for a head
        self._head_size = 0  # the size of the head's request target and headers, as parsed
        self._deadline = 0.0
        self._timer: asyncio.TimerHandle | None = None
        self._refused = False

    # -- the book of connections waiting for a request, oldest first (one per server) --
    @property
    def _book(self) -> OrderedDict:
        book = getattr(self.server_state, "respira_waiting", None)
        if book is None:
            book = self.server_state.respira_waiting = OrderedDict()
        return book

    def _arm(self, deadline: float) -> None:
        self._deadline = deadline
        if self._timer is None:
            self._timer = self.loop.call_at(deadline, self._on_timer)
        elif self._timer.when() > deadline:
            self._timer.cancel()
            self._timer = self.loop.call_at(deadline, self._on_timer)
        # a timer due earlier fires, sees the deadline moved and sets itself again

    def _disarm(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def _start_waiting(self) -> None:
        self._phase = "head"
        self._head_bytes = self._head_size = 0
        self._book.pop(self, None)
        self._book[self] = None
        self._arm(self.loop.time() + self.limits.read_timeout)

    def _on_timer(self) -> None:
        self._timer = None
        if self._phase not in ("head", "body") or self.transport.is_closing():
            return
        if self.loop.time() < self._deadline:
            self._timer = self.loop.call_at(self._deadline, self._on_timer)
            return
        if self._phase == "head" and self._head_bytes == 0:  # idle: close without a word
            self._close_quietly()
            return
        what = "head" if self._phase == "head" else "body"
        self._refuse(
            408,
            "request_timeout",
            f"the request's {what} did not arrive within {self.limits.read_timeout:g} s; nothing was stored",
        )

    def _close_quietly(self) -> None:
        self._phase = None
        self._book.pop(self, None)
        self._disarm()
        self.transport.close()

    def _refuse(self, status: int, error: str, message: str, extra: list[tuple[bytes, bytes]] = ()) -> None:
        """Answer with JSON and close the connection, reading nothing more; an app waiting for
        the request's body is told the client has gone."""
        self._phase = None
        self._book.pop(self, None)
        self._disarm()
        self._refused = True
        cycle = self.cycle
        if cycle is not None and not cycle.response_complete:
            if cycle.response_started:  # too late for an answer: just close
                self.transport.close()
                return
            cycle.disconnected = True
            cycle.message_event.set()
        if not self.transport.is_closing():
            self.transport.write(answer_bytes(status, error, message, extra))
            self.transport.close()

    # -- asyncio.Protocol --
    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        if len(self.connections) > self.limits.max_connections:
            victim = next((c for c in self._book if c is not self), None)
            if victim is not None:
                victim._close_quietly()
            else:
                self._refused = True
                transport.write(
                    answer_bytes(503, "busy", "the server has no room for another connection; try again soon")
                )
                transport.close()
                return
        self._start_waiting()

    def connection_lost(self, exc: Exception | None) -> None:
        self._phase = None
        self._book.pop(self, None)
        self._disarm()
        super().connection_lost(exc)

    def data_received(self, data: bytes) -> None:
        if self._refused or self.parser is None:
            return
        self._unset_keepalive_if_required()
        if self._phase == "head":
            self._head_bytes += len(data)
        try:
            self.parser.feed_data(data)
        except httptools.HttpParserUpgrade:  # no upgrades here: the request is answered, then closed
            if self.cycle is not None:
                self.cycle.keep_alive = False
        except httptools.HttpParserError:
            self._refuse(400, "bad_request", "the request is not valid HTTP/1.1")
            return
        if self._phase == "head" and self._head_bytes > self.limits.max_head:
            self._head_too_large()

    def _head_too_large(self) -> None:
        self._refuse(
            431,
            "head_too_large",
            f"the request's head (request line and headers) is larger than {self.limits.max_head} bytes",
        )

    def shutdown(self) -> None:
        """Shutdown: a request whose body is still coming is answered 503 at once."""
        if self._phase == "body":
            survey = self.guard.survey if self.guard is not None else None
            message = survey.SHUTTING_DOWN if survey is not None else "the server is shutting down"
            self._refuse(503, "shutting_down", message, [(b"retry-after", b"2")])
            return
        super().shutdown()

    # -- httptools callbacks --
    def on_message_begin(self) -> None:
        if not self._refused:
            super().on_message_begin()

    def on_url(self, url: bytes) -> None:
        if not self._refused:
            self._head_size += len(url)
            super().on_url(url)

    def on_header(self, name: bytes, value: bytes) -> None:
        if not self._refused:
            self._head_size += len(name) + len(value) + 4
            super().on_header(name, value)

    def on_headers_complete(self) -> None:
        if self._refused:
            return
        self._book.pop(self, None)
        if self._head_size > self.limits.max_head:
            self._head_too_large()
            return
        if not self.url.isascii():
            self._refuse(400, "bad_request", "the request's target is not ASCII (percent-encode it)")
            return
        guard = self.guard
        if guard is not None and guard.survey is not None and guard.survey.draining:
            self._refuse(503, "shutting_down", guard.survey.SHUTTING_DOWN, [(b"retry-after", b"2")])
            return
        self._phase = "body"  # until on_message_complete (at once for a request without a body)
        self._arm(self.loop.time() + self.limits.read_timeout)
        # when the request arrived (for "has the video had time to play")
        self.scope["respira.arrived_ms"] = int(time.time() * 1000)  # type: ignore[typeddict-unknown-key]
        super().on_headers_complete()

    def on_body(self, body: bytes) -> None:
        if not self._refused and self.cycle is not None:
            super().on_body(body)

    def on_message_complete(self) -> None:
        if not self._refused and self.cycle is not None:
            if self._phase == "body":
                self._phase = "app"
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
