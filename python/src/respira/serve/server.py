"""The live breathing server: breathers for any number of characters, driven over a WebSocket.

One asyncio loop does everything (the ``websockets`` library speaks the protocol):

* each connection's messages are handled one at a time, in order, as they arrive: a command is
  applied at its arrival time (the character's breather is first advanced to that instant, so the
  command takes effect exactly then, whatever the frame rate; spec/MODEL.md §2.7) and answered
  ``{"ok": op, "id": …, "t": …}`` or ``{"error": "…"}``;
* a ticker advances every character to the server's clock ``rate`` times a second, drains its
  events and makes its frame, encoded once, offered to every subscriber and sent over VMC;
* each subscriber has its own small backlog (two ticks' worth of frames): a subscriber that reads
  slower than the frames come loses the oldest frames, counted and told (``{"dropped": N}``),
  and never grows the server's memory nor slows anyone else.

Times (``t``, event times) are seconds of the server's clock (monotonic, 0 at start).
"""

from __future__ import annotations

import asyncio
import json
import logging
import re
import signal
import threading
import time
import zlib
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from http import HTTPStatus

from websockets.asyncio.server import ServerConnection, serve
from websockets.exceptions import ConnectionClosed

from ..breather import MAX_DT, Breather
from ..errors import RespiraError
from ..events import Event
from ..library import DEFAULT_PRESETS, check_presets, gestures, neutral
from . import vmc as vmc_mod
from .commands import ALL, BadMessage, Command, apply, parse
from .smartbody import is_smartbody, translate

log = logging.getLogger("respira.serve")

DEFAULT_PORT = 8765
#: A message longer than this (characters) is answered with an error, the connection kept.
MAX_COMMAND = 64 * 1024
#: A WebSocket message longer than this (bytes) closes the connection (1009, message too big):
#: the library stops reading it there, so it never holds more.
MAX_MESSAGE = 1024 * 1024
#: JSON nested deeper than this is refused (a pattern is 5 deep).
MAX_DEPTH = 32
#: Frames a subscriber may have waiting: two ticks' worth, at least this many.
MIN_BACKLOG = 16
RATE_RANGE = (1.0, 240.0)
LOOPBACK_ORIGIN = re.compile(r"https?://(127\.\d+\.\d+\.\d+|localhost|\[::1\])(:\d+)?")


@dataclass
class ServerSettings:
    """host, port (0: any free one); rate: frames per second (1–240); vmc: ``(id or None,
    (host, port))`` receivers; max_clients, max_characters: what is held at once; origins:
    allowed ``Origin`` headers of browser pages (``None``: loopback pages and non-browser clients;
    ``["*"]``: any); presets: the preset set whose states, events and gestures names mean
    (:data:`respira.library.PRESET_SETS`)."""

    host: str = "127.0.0.1"
    port: int = DEFAULT_PORT
    rate: float = 60.0
    vmc: list = field(default_factory=list)
    max_clients: int = 1000
    max_characters: int = 1000
    origins: list[str] | None = None
    presets: str = DEFAULT_PRESETS


class ServedCharacter:
    """A breather and when it was made (server seconds); its seed comes from its id, so two
    characters breathing one irregular pattern differ, and the same id breathes the same way."""

    __slots__ = ("id", "breather", "born", "_id_json")

    def __init__(self, ident: str, born: float, presets: str = DEFAULT_PRESETS) -> None:
        self.id = ident
        self.breather = Breather(neutral(), seed=zlib.crc32(ident.encode()), gestures=gestures(presets))
        self.born = born
        self._id_json = json.dumps(ident)

    def catch_up(self, now: float) -> None:
        """Advance the breather to server time ``now``."""
        dt = now - self.born - self.breather.time
        while dt > 0:
            step = min(dt, MAX_DT)
            self.breather.update(step)
            dt -= step

    def frame(self, now: float, volume: float, chest: float, belly: float, events: list[Event]) -> str:
        if events:
            ev = json.dumps(
                [
                    {"time": e.time + self.born, "type": e.type, "layer": e.layer, "completed": e.completed}
                    for e in events
                ]
            )
        else:
            ev = "[]"
        return (
            f'{{"t":{now!r},"id":{self._id_json},"volume":{volume!r},'
            f'"weights":{{"breathChest":{chest!r},"breathBelly":{belly!r}}},"events":{ev}}}'
        )


class Client:
    """One connection: what it subscribed to and its backlog of frames."""

    __slots__ = ("ws", "subscriptions", "all", "frames", "dropped", "reported", "wake")

    def __init__(self, ws: ServerConnection) -> None:
        self.ws = ws
        self.subscriptions: set[str] = set()
        self.all = False
        self.frames: deque[str] = deque()
        self.dropped = 0
        self.reported = 0
        self.wake = asyncio.Event()

    def offer(self, batch: list[str]) -> None:
        """Queue a tick's frames, dropping the oldest beyond two ticks' worth."""
        frames = self.frames
        frames.extend(batch)
        excess = len(frames) - max(MIN_BACKLOG, 2 * len(batch))
        if excess > 0:
            for _ in range(excess):
                frames.popleft()
            self.dropped += excess
        self.wake.set()

    async def pump(self) -> None:
        """Send the backlog as fast as the client reads it (``send`` waits while the socket's
        buffer is full; frames meanwhile pile up in the bounded backlog, not in the socket)."""
        ws, frames = self.ws, self.frames
        try:
            while True:
                await self.wake.wait()
                self.wake.clear()
                while frames:
                    await ws.send(frames.popleft())
                if self.dropped != self.reported:
                    self.reported = self.dropped
                    await ws.send(f'{{"dropped":{self.dropped}}}')
        except ConnectionClosed:
            pass  # the connection's handler sees it too and cleans up


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not valid JSON (numbers must be finite)")


def _depth(value: object) -> int:
    """Nesting depth of decoded JSON (iterative)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, dict):
            node = list(node.values())
        if isinstance(node, list):
            deepest = max(deepest, d)
            if d <= MAX_DEPTH:
                stack.extend((child, d + 1) for child in node if isinstance(child, (dict, list)))
    return deepest


def decode(message: str) -> object:
    """JSON text → value; :class:`BadMessage` for anything that is not plain, finite JSON."""
    try:
        value = json.loads(message, parse_constant=_reject_constant)
    except json.JSONDecodeError as error:
        raise BadMessage(
            f"message: not JSON: {error.msg} at line {error.lineno} column {error.colno}"
        ) from None
    except RecursionError:
        raise BadMessage(f"message: nested more than {MAX_DEPTH} deep") from None
    except ValueError as error:  # NaN, Infinity, an integer of more than 4300 digits
        raise BadMessage(f"message: {error}") from None
    if _depth(value) > MAX_DEPTH:
        raise BadMessage(f"message: nested more than {MAX_DEPTH} deep")
    return value


class BreathingServer:
    """The server; :meth:`run` serves until :meth:`stop` (or SIGTERM/SIGINT in the CLI)."""

    def __init__(self, settings: ServerSettings) -> None:
        lo, hi = RATE_RANGE
        if not lo <= settings.rate <= hi:
            raise ValueError(f"rate: {settings.rate:g} is not in [{lo:g}, {hi:g}] frames per second")
        check_presets(settings.presets)
        self.settings = settings
        self.characters: dict[str, ServedCharacter] = {}
        self.clients: set[Client] = set()
        self.vmc = vmc_mod.Sender(settings.vmc) if settings.vmc else None
        self.ticks = 0
        self.late_ticks = 0
        self.commands = 0
        self.errors = 0
        self.dropped = 0  # frames dropped for clients that have left
        self.url: str | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._t0 = 0.0

    # ----- the clock ------------------------------------------------------------------------
    def clock(self) -> float:
        """Server seconds (monotonic, 0 at start)."""
        return time.monotonic() - self._t0

    # ----- running --------------------------------------------------------------------------
    async def run(self, ready: Callable[[str], None] | None = None, signals: bool = False) -> None:
        """Listen, tick, answer; ``ready(url)`` once listening; return after :meth:`stop`
        (``signals``: SIGTERM and SIGINT stop it too), every connection closed (1001)."""
        self._loop = asyncio.get_running_loop()
        self._stop = asyncio.Event()
        self._t0 = time.monotonic()
        s = self.settings
        origins = None if s.origins == ["*"] else [None, LOOPBACK_ORIGIN, *(s.origins or [])]
        if signals:
            for sig in (signal.SIGTERM, signal.SIGINT):
                self._loop.add_signal_handler(sig, self._stop.set)
        async with serve(
            self._connection,
            s.host,
            s.port,
            max_size=MAX_MESSAGE,
            compression=None,
            origins=origins,
            process_request=self._http,
            close_timeout=2,
            logger=logging.getLogger("respira.serve.ws"),
        ) as server:
            sock = next(iter(server.sockets))
            host, port = sock.getsockname()[:2]
            shown = f"[{host}]" if ":" in host else host
            self.url = f"ws://{shown}:{port}/"
            ticker = asyncio.create_task(self._ticker())
            if ready is not None:
                ready(self.url)
            await self._stop.wait()
            ticker.cancel()
            server.close()  # closes every connection with 1001 (going away)
            await server.wait_closed()
        if self.vmc is not None:
            self.vmc.close()

    def stop(self) -> None:
        """Stop :meth:`run` (from any thread)."""
        if self._loop is not None and self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)

    def _http(self, connection: ServerConnection, request):
        path = request.path.split("?", 1)[0]
        if path == "/health":
            body = json.dumps(self.health())
            response = connection.respond(HTTPStatus.OK, body + "\n")
            response.headers["Content-Type"] = "application/json"
            return response
        if path != "/":
            return connection.respond(HTTPStatus.NOT_FOUND, "respira serve: the WebSocket is at /\n")
        if len(self.clients) >= self.settings.max_clients:
            return connection.respond(
                HTTPStatus.SERVICE_UNAVAILABLE,
                f"respira serve: {self.settings.max_clients} clients are connected (--max-clients)\n",
            )
        return None

    def health(self) -> dict:
        return {
            "characters": len(self.characters),
            "clients": len(self.clients),
            "rate": self.settings.rate,
            "ticks": self.ticks,
            "late_ticks": self.late_ticks,
            "commands": self.commands,
            "errors": self.errors,
            "frames_dropped": self.dropped + sum(c.dropped for c in self.clients),
            "backlog": max((len(c.frames) for c in self.clients), default=0),
            "vmc": None if self.vmc is None else {"sent": self.vmc.sent, "lost": self.vmc.lost},
        }

    # ----- the ticker -----------------------------------------------------------------------
    async def _ticker(self) -> None:
        period = 1.0 / self.settings.rate
        loop = asyncio.get_running_loop()
        due = loop.time()
        while True:
            due += period
            delay = due - loop.time()
            if delay > 0:
                await asyncio.sleep(delay)
            elif delay < -period:  # more than a frame late: skip the missed ticks
                self.late_ticks += int(-delay / period)
                due = loop.time()
            try:
                self.tick()
            except Exception:  # a bug must not stop the frames
                log.exception("tick failed")

    def tick(self) -> None:
        """Advance every character to now, make the frames, send them."""
        now = self.clock()
        self.ticks += 1
        clients = self.clients
        everyone = any(c.all for c in clients)
        wanted: set[str] = set()
        if not everyone:
            for c in clients:
                wanted.update(c.subscriptions)
        frames: dict[str, str] = {}
        sender = self.vmc
        for ident, ch in self.characters.items():
            ch.catch_up(now)
            b = ch.breather
            events = b.drain_events()
            w = b.weights()
            chest, belly = w["breathChest"], w["breathBelly"]
            if everyone or ident in wanted:
                # each weight is volume × min(1, 2·share) with the shares summing to 1, so the
                # larger weight is the volume itself (exactly): no second evaluation
                frames[ident] = ch.frame(now, max(chest, belly), chest, belly, events)
            if sender is not None:
                sender.send(ident, chest, belly)
        if not frames:
            return
        every = list(frames.values()) if everyone else None
        for c in clients:
            if c.all:
                c.offer(every)  # type: ignore[arg-type]
            elif c.subscriptions:
                batch = [frames[i] for i in c.subscriptions if i in frames]
                if batch:
                    c.offer(batch)

    # ----- connections ----------------------------------------------------------------------
    async def _connection(self, ws: ServerConnection) -> None:
        client = Client(ws)
        self.clients.add(client)
        pump = asyncio.create_task(client.pump())
        try:
            async for message in ws:
                reply = self.handle(client, message)
                await ws.send(reply)
                # let the ticker and the other connections run between two messages: a client
                # whose messages arrive in a burst (one read holds hundreds) cannot hold the loop
                await asyncio.sleep(0)
        except ConnectionClosed:
            pass  # the client left (or dropped mid-message): nobody else is affected
        finally:
            self.clients.discard(client)
            self.dropped += client.dropped
            pump.cancel()

    def handle(self, client: Client, message: str | bytes) -> str:
        """Answer one message (applying it if it is good); never raises."""
        ref = None
        try:
            if isinstance(message, bytes):
                raise BadMessage("message: a binary frame is not a command (send JSON text)")
            if len(message) > MAX_COMMAND:
                raise BadMessage(f"message: {len(message)} characters is more than {MAX_COMMAND}")
            if is_smartbody(message):
                raw = translate(message, self._now_of)
            else:
                raw = decode(message)
            if isinstance(raw, dict):
                ref = raw.get("ref") if isinstance(raw.get("ref"), (str, int)) else None
            command = parse(raw, self.settings.presets)
            ref = command.ref
            answer = self.execute(client, command)
        except BadMessage as error:
            self.errors += 1
            return _error(str(error), ref)
        except Exception as error:  # a bug: answered, logged, the connection kept
            log.exception("message failed")
            self.errors += 1
            return _error(f"internal error: {type(error).__name__}", ref)
        self.commands += 1
        if ref is not None:
            answer["ref"] = ref
        return json.dumps(answer)

    def _now_of(self, ident: str):
        ch = self.characters.get(ident)
        if ch is None:
            return None
        layers = ch.breather.state()["layers"]
        rate = layers[0]["rate"]
        depth = next((tuple(la["depth"]) for la in layers if la["depth"][0] < la["depth"][1]), (0.05, 0.25))
        return rate, depth

    def execute(self, client: Client, command: Command) -> dict:
        """Apply a parsed command; :class:`BadMessage` if refused (then nothing changed)."""
        op, ident = command.op, command.id
        now = self.clock()
        if op == "subscribe":
            if ident == ALL:
                client.all = True
            else:
                self._character(ident, now)
                client.subscriptions.add(ident)
            return {"ok": op, "id": ident, "t": now}
        if op == "unsubscribe":
            if ident == ALL:
                client.all = False
            else:
                client.subscriptions.discard(ident)
            return {"ok": op, "id": ident, "t": now}
        if op in ("state", "remove"):
            ch = self.characters.get(ident)
            if ch is None:
                raise BadMessage(f"{op}: id: no character {json.dumps(ident)} (a command makes one)")
            if op == "remove":
                del self.characters[ident]
                return {"ok": op, "id": ident, "t": now}
            ch.catch_up(now)
            state = ch.breather.state()
            state["born"] = ch.born
            return {"ok": op, "id": ident, "t": now, "state": state}
        ch = self.characters.get(ident)
        new = ch is None
        if ch is None:
            ch = self._new(ident, now)
        else:
            ch.catch_up(now)
        try:
            apply(ch.breather, command)
        except RespiraError as error:
            text = " ".join(str(error).splitlines())
            raise BadMessage(text if text.startswith(f"{op}:") else f"{op}: {text}") from None
        if new:
            self.characters[ident] = ch
        return {"ok": op, "id": ident, "t": now}

    def _new(self, ident: str, now: float) -> ServedCharacter:
        if len(self.characters) >= self.settings.max_characters:
            raise BadMessage(
                f"id: {json.dumps(ident)} would be character {len(self.characters) + 1}: the server holds "
                f"at most {self.settings.max_characters} (--max-characters; remove one first)"
            )
        return ServedCharacter(ident, now, self.settings.presets)

    def _character(self, ident: str, now: float) -> ServedCharacter:
        ch = self.characters.get(ident)
        if ch is None:
            ch = self.characters[ident] = self._new(ident, now)
        return ch


def _error(message: str, ref: object) -> str:
    answer: dict = {"error": message}
    if ref is not None:
        answer["ref"] = ref
    return json.dumps(answer)


class Running:
    """A server in a thread of this process (tests, benchmarks): ``with Running(settings) as s:``
    … ``s.url`` …; leaving stops it."""

    def __init__(self, settings: ServerSettings) -> None:
        self.server = BreathingServer(settings)
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._main, name="respira-serve", daemon=True)

    def _main(self) -> None:
        try:
            asyncio.run(self.server.run(lambda url: self._ready.set()))
        except BaseException as error:  # noqa: BLE001 - handed to the starting thread
            self._error = error
            self._ready.set()

    def __enter__(self) -> BreathingServer:
        self._thread.start()
        self._ready.wait(10)
        if self._error is not None:
            raise self._error
        return self.server

    def __exit__(self, *exc) -> None:
        self.server.stop()
        self._thread.join(10)
