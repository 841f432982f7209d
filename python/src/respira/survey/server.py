"""The survey's web server: a Starlette ASGI app (run by uvicorn, see ``cli.py``).

Pages: ``/`` the survey (the jsPsych front end built into ``survey/dist``), ``/admin`` the
researcher's view. Videos: ``/stimuli/<sha256>.mp4`` (content-addressed, so the page never
names a video's condition). The JSON API is described in ``docs/survey.md``.

Every refusal is a 4xx answer ``{"error": code, "message": text}`` naming the field or request
and the bad value, and stores nothing. Nothing that could identify a participant is stored or
logged: no IP address, no user agent, no access log; requests are not logged at all.
"""

from __future__ import annotations

import asyncio
import csv
import hmac
import io
import json
import sys
import time
from contextlib import asynccontextmanager
from typing import Any

from starlette.applications import Starlette
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from ..library import DEFAULT_PRESETS, STATES
from . import codes, store
from .config import (
    DEMOGRAPHICS,
    MAX_RESPONSE_TIME_MS,
    N_TRIALS,
    PLATFORM_LABELS,
    PLATFORMS,
    RATING_HIGH,
    RATING_LOW,
    RATING_MAX,
    RATING_MIN,
    Config,
    check_design,
    load_stimulus_sets,
)
from .db import Database, DatabaseBusy, DatabaseError, open_database
from .store import Refusal

# a letter or digit first: a spreadsheet reads a cell that begins with - = + @ as a formula
PLATFORM_VALUE = codes.re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}")
PLAY_ID = codes.re.compile(r"[A-Za-z0-9_-]{1,64}")
_SURROGATE = codes.re.compile("[\ud800-\udfff]")


def now_ms() -> int:
    return int(time.time() * 1000)


# ----- request checks -------------------------------------------------------------------------
def _show(value: Any) -> str:
    """A client's value in a message: JSON, cut at 60 characters; a lone surrogate (which JSON
    can carry but no text encoding can) is shown as U+FFFD."""
    text = _SURROGATE.sub("\ufffd", json.dumps(value, ensure_ascii=False))
    return text if len(text) <= 60 else text[:57] + "..."


class SafeJSONResponse(JSONResponse):
    """JSON that always renders: a lone surrogate anywhere becomes its ``\\uXXXX`` escape."""

    def render(self, content: Any) -> bytes:
        return json.dumps(content, ensure_ascii=False, allow_nan=False, separators=(",", ":")).encode(
            "utf-8", "backslashreplace"
        )


def _field(body: dict, name: str) -> Any:
    if name not in body:
        raise Refusal(400, "missing_field", f"field {name!r} is missing")
    return body[name]


def _int(body: dict, name: str, lo: int, hi: int, what: str | None = None) -> int:
    value = _field(body, name)
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise Refusal(
            400,
            f"bad_{name}",
            f"field {name!r}: {_show(value)} is not {what or f'an integer from {lo} to {hi}'}",
        )
    return value


def _choice(body: dict, name: str, options: tuple[str, ...], what: str) -> str:
    value = _field(body, name)
    if not isinstance(value, str) or value not in options:
        raise Refusal(
            400, f"unknown_{name}", f"field {name!r}: {_show(value)} is not {what} ({', '.join(options)})"
        )
    return value


def _request_id(body: dict) -> str:
    value = _field(body, "request_id")
    if not codes.valid_request_id(value):
        raise Refusal(
            400,
            "bad_request_id",
            f"field 'request_id': {_show(value)} is not a request id "
            "(16–64 characters A–Z, a–z, 0–9, '_', '-'; a UUID fits)",
        )
    return value


def _quote(name: str) -> str:
    """A client's field name in a message: ``'name'``, a lone surrogate shown as U+FFFD."""
    text = repr(_SURROGATE.sub("\ufffd", name))
    return text if len(text) <= 40 else text[:37] + "..."


def _only(body: dict, *names: str) -> None:
    """Refuse a field the request does not have."""
    extra = sorted(set(body) - set(names), key=repr)
    if extra:
        raise Refusal(400, "unknown_field", f"unknown field {_quote(extra[0])}")


async def _json(request: Request) -> dict:
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype != "application/json":
        raise Refusal(
            415,
            "not_json",
            f"the request body must be JSON (Content-Type: application/json), not {ctype or 'unspecified'!r}",
        )
    raw = await request.body()
    try:
        body = json.loads(raw)
    except (ValueError, RecursionError) as error:  # bad UTF-8 or JSON, 4300+ digit numbers, deep nesting
        raise Refusal(400, "bad_json", f"the request body is not valid JSON ({error})") from None
    if not isinstance(body, dict):
        raise Refusal(400, "bad_json", f"the request body must be a JSON object, not {_show(body)}")
    return body


def _bearer(request: Request, what: str) -> str | None:
    header = request.headers.get("authorization")
    if header is None:
        return None
    scheme, _, value = header.partition(" ")
    if scheme.lower() != "bearer" or not value.strip():
        raise Refusal(
            401, f"bad_{what}", f"the Authorization header must be 'Bearer <{what.replace('_', ' ')}>'"
        )
    return value.strip()


# ----- the app --------------------------------------------------------------------------------
class Survey:
    """The server's state: configuration, database, stimuli and the resume-code key."""

    SHUTTING_DOWN = "the server is shutting down; send the request again (it is applied once)"

    def __init__(self, config: Config):
        self.config = config
        self.draining = False  # shutdown has begun
        self._drain_over = False  # and drain_grace seconds have passed
        self._writing: set = set()  # database operations waiting to begin (their futures)
        sets = load_stimulus_sets(config.folders())
        self.design = check_design(config.design, len(sets))
        self.sets = tuple(sets)  # the preset sets served, in the order of their folders
        # (set, state, condition) → its video
        self.stimuli = {(name, *k): stim for name, videos in sets.items() for k, stim in videos.items()}
        self.by_key = {s.key: s for s in self.stimuli.values()}
        self.min_watch = {k: s.min_watch_ms for k, s in self.stimuli.items()}
        # each set's videos' length in all: a participant watches each of their sets once
        self.watch = {name: sum(s.min_watch_ms for s in videos.values()) for name, videos in sets.items()}
        # a participant's trials: every set's in a within-subjects design, else one set's
        self.n_trials = N_TRIALS * (len(self.sets) if self.design == "within" else 1)
        self.db: Database | None = None
        self.key = b""

    def open(self) -> None:
        """Open the database (idempotent): DatabaseError if it cannot be used."""
        if self.db is None:
            self.db = open_database(self.config.db_url, timeout=self.config.write_timeout)
            self.key = self.db.run(store.code_key)

    def close(self) -> None:
        if self.db is not None:
            self.db.close()
            self.db = None

    # -- shutdown: stop waiting for bodies, let writes that have begun finish --
    def begin_drain(self) -> None:
        """Shutdown begins: new requests get 503 shutting_down, bodies are not waited for, a
        write that has not begun within ``drain_grace`` seconds is dropped (503)."""
        if self.draining:
            return
        self.draining = True

        def over() -> None:
            self._drain_over = True
            for future in list(self._writing):
                future.cancel()  # dropped if it has not begun

        asyncio.get_running_loop().call_later(self.config.drain_grace, over)

    def _timeout(self) -> float:
        return 0 if self._drain_over else self.config.write_timeout

    async def write(self, op, *args: Any) -> Any:
        """Run a mutating operation: its committed result — or, for a request applied before
        (sent again after a lost answer), the result it had then; DatabaseBusy (503) if it
        could not begin within the write timeout (then it was not applied), 503 shutting_down
        if shutdown left it no time to begin."""
        try:
            return await self.db.write(op, *args, timeout=self._timeout(), deadlines=self._writing)
        except store.Replayed as replayed:
            return replayed.answer
        except DatabaseBusy:
            if self.draining:
                raise Refusal(503, "shutting_down", self.SHUTTING_DOWN) from None
            raise

    async def read(self, op, *args: Any) -> Any:
        try:
            return await self.db.read(op, *args, timeout=self._timeout(), deadlines=self._writing)
        except DatabaseBusy:
            if self.draining:
                raise Refusal(503, "shutting_down", self.SHUTTING_DOWN) from None
            raise

    # -- helpers --
    def code_hash(self, request: Request) -> str:
        text = _bearer(request, "resume_code")
        if text is None:
            raise Refusal(
                401,
                "missing_code",
                "this request needs the participant's resume code (Authorization: Bearer <resume code>)",
            )
        try:
            return codes.code_hash(codes.check(self.key, text))
        except codes.CodeError as error:
            if error.reason == "malformed":
                raise Refusal(400, "malformed_code", str(error)) from None
            raise Refusal(403, "foreign_code", str(error)) from None

    def admin(self, request: Request) -> None:
        token = _bearer(request, "admin_token")
        if token is None:
            raise Refusal(
                401,
                "missing_admin_token",
                "the admin view needs the admin token (Authorization: Bearer <admin token>)",
            )
        if not hmac.compare_digest(token.encode(), self.config.admin_token.encode()):
            raise Refusal(403, "wrong_admin_token", "the admin token is wrong")

    def decorate(self, session: dict) -> dict:
        """The session as the participant sees it: positions, states, what is rated — no
        condition, no video (the play answer names the one video to play)."""
        if "watch_ms" not in session:  # an answer stored by schema version 2 (one set)
            session["watch_ms"] = self.watch.get(DEFAULT_PRESETS, 0)
        if session["completed"] and self.config.completion_url:
            session["completion_url"] = self.config.completion_url
        return session

    # -- endpoints --
    async def study(self, request: Request) -> Response:
        study: dict[str, Any] = {
            "states": list(STATES),
            "n_trials": self.n_trials,
            "scale": {"min": RATING_MIN, "max": RATING_MAX, "low": RATING_LOW, "high": RATING_HIGH},
            "demographics": [
                {
                    "field": name,
                    "question": question,
                    "options": [{"value": v, "label": label} for v, label in options],
                }
                for name, (question, options) in DEMOGRAPHICS.items()
            ],
            "platforms": {name: list(params) for name, params in PLATFORMS.items()},
            "platform_labels": dict(PLATFORM_LABELS),
            "platform_id_days": self.config.platform_id_days,
        }
        if self.config.consent_html:
            study["consent_html"] = self.config.consent_html
        return SafeJSONResponse(study)

    async def start(self, request: Request) -> Response:
        body = await _json(request)
        request_id = _request_id(body)
        _only(body, "request_id", "consent", "demographics", "platform")
        if _field(body, "consent") is not True:
            raise Refusal(
                400, "no_consent", "field 'consent' must be true: only participants who consent take part"
            )
        demo = _field(body, "demographics")
        if not isinstance(demo, dict):
            raise Refusal(400, "bad_demographics", f"field 'demographics': {_show(demo)} is not an object")
        demographics = {}
        for name, (_, options) in DEMOGRAPHICS.items():
            values = tuple(v for v, _ in options)
            value = demo.get(name)
            if value not in values:
                raise Refusal(
                    400,
                    f"bad_{name}",
                    f"field 'demographics.{name}': {_show(value)} is not one of {', '.join(values)}",
                )
            demographics[name] = value
        extra = sorted(set(demo) - set(DEMOGRAPHICS), key=repr)
        if extra:
            raise Refusal(400, "bad_demographics", f"field 'demographics': unknown field {_quote(extra[0])}")
        platform = body.get("platform")
        if platform is not None:
            if (
                not isinstance(platform, dict)
                or not isinstance(platform.get("platform"), str)
                or platform["platform"] not in PLATFORMS
            ):
                raise Refusal(
                    400,
                    "bad_platform",
                    f"field 'platform': {_show(platform)} is not "
                    f'{{"platform": {" or ".join(map(repr, PLATFORMS))}, …}}',
                )
            for key in ("pid", "study", "session"):
                value = platform.get(key)
                if value is not None and (not isinstance(value, str) or not PLATFORM_VALUE.fullmatch(value)):
                    raise Refusal(
                        400,
                        "bad_platform",
                        f"field 'platform.{key}': {_show(value)} is not an id "
                        "(1–64 characters A–Z, a–z, 0–9, '_', '-', the first a letter or digit)",
                    )
            unknown = sorted(set(platform) - {"platform", "pid", "study", "session"}, key=repr)
            if unknown:
                raise Refusal(400, "bad_platform", f"field 'platform': unknown field {_quote(unknown[0])}")
        # the code is derived from the request id: the creation sent again gets the same one
        code = codes.resume_code_for(self.key, request_id)
        code_hash = codes.code_hash(codes.normalise(code))
        claim = store.Claim.of(
            request_id, "start", None, {"demographics": demographics, "platform": platform, "consent": True}
        )
        session = await self.write(
            store.create_participant,
            now_ms,
            claim,
            code_hash,
            demographics,
            platform,
            self.design,
            self.sets,
            self.watch,
        )
        return SafeJSONResponse({"resume_code": code, "session": self.decorate(session)}, status_code=201)

    async def get_session(self, request: Request) -> Response:
        code_hash = self.code_hash(request)
        return SafeJSONResponse(self.decorate(await self.read(store.session, code_hash, self.watch)))

    def visit(self, kind: str):
        """``save``: the participant stops for now; ``resume``: they came back with their code."""

        async def endpoint(request: Request) -> Response:
            code_hash = self.code_hash(request)
            body = await _json(request)
            request_id = _request_id(body)
            _only(body, "request_id")
            claim = store.Claim.of(request_id, kind, code_hash, {})
            session = await self.write(store.note_visit, now_ms, claim, code_hash, kind, self.watch)
            return SafeJSONResponse(self.decorate(session))

        return endpoint

    async def play(self, request: Request) -> Response:
        code_hash = self.code_hash(request)
        body = await _json(request)
        request_id = _request_id(body)
        position = _int(body, "position", 1, self.n_trials, f"a trial position from 1 to {self.n_trials}")
        _only(body, "request_id", "position")
        claim = store.Claim.of(request_id, "play", code_hash, {"position": position})
        granted = await self.write(store.grant_play, now_ms, claim, code_hash, position, self.sets)
        # the set and the condition stay here (a play granted by schema version 2: paper2010)
        key = (granted.get("presets", DEFAULT_PRESETS), granted["state"], granted["condition"])
        stim = self.stimuli.get(key)
        if stim is None:
            raise Refusal(409, "not_served", "the videos of this session are not on this server now")
        answer = {
            "position": granted["position"],
            "state": stim.state,
            "play_id": granted["play_id"],
            "video": stim.url,
            "min_watch_ms": stim.min_watch_ms,
        }
        return SafeJSONResponse(answer, status_code=201)

    async def rate(self, request: Request) -> Response:
        # the rating's time, for "has the video had time to play": when its head arrived (the
        # HTTP layer notes it), else now
        arrived = request.scope.get("respira.arrived_ms") or now_ms()
        code_hash = self.code_hash(request)
        body = await _json(request)
        request_id = _request_id(body)
        position = _int(body, "position", 1, self.n_trials, f"a trial position from 1 to {self.n_trials}")
        state = _choice(body, "state", STATES, "one of the 14 states")
        rating = _int(body, "rating", RATING_MIN, RATING_MAX)
        rt = _int(
            body,
            "response_time_ms",
            0,
            MAX_RESPONSE_TIME_MS,
            "a response time in whole milliseconds (0 or more)",
        )
        play_id = _field(body, "play_id")
        if not isinstance(play_id, str) or not PLAY_ID.fullmatch(play_id):
            raise Refusal(400, "bad_play_id", f"field 'play_id': {_show(play_id)} is not a play id")
        _only(body, "request_id", "position", "state", "rating", "response_time_ms", "play_id")
        asked = {"position": position, "state": state, "play_id": play_id, "rating": rating, "rt": rt}
        claim = store.Claim.of(request_id, "rating", code_hash, asked)
        stored = await self.write(
            store.record_rating,
            arrived,
            now_ms,
            claim,
            code_hash,
            position,
            state,
            play_id,
            rating,
            rt,
            self.min_watch,
        )
        return SafeJSONResponse(stored, status_code=201)

    async def complete(self, request: Request) -> Response:
        code_hash = self.code_hash(request)
        body = await _json(request)
        request_id = _request_id(body)
        _only(body, "request_id")
        claim = store.Claim.of(request_id, "complete", code_hash, {})
        done = await self.write(store.complete, now_ms, claim, code_hash)
        if self.config.completion_url:
            done["completion_url"] = self.config.completion_url
        return SafeJSONResponse(done)

    async def admin_progress(self, request: Request) -> Response:
        self.admin(request)
        progress = await self.read(store.progress, self.sets, self.n_trials)
        return SafeJSONResponse(
            {**progress, "design": self.design, "platform_id_days": self.config.platform_id_days}
        )

    async def admin_forget(self, request: Request) -> Response:
        """Erase the platform ids of the completed sessions (after paying them)."""
        self.admin(request)
        erased = await self.write(store.forget_platform_ids, now_ms, None, True)
        return SafeJSONResponse({"erased": erased})

    async def forget_old_platform_ids(self) -> int:
        """Erase the platform ids of sessions that began more than ``platform_id_days`` ago."""
        return await self.write(store.forget_platform_ids, now_ms, self.config.platform_id_days)

    async def admin_export(self, request: Request) -> Response:
        self.admin(request)
        table, fmt = request.path_params["table"], request.path_params["fmt"]
        if table == "ratings":
            rows, columns = await self.read(store.rating_rows), store.RATING_COLUMNS
        elif table == "participants":
            rows, columns = await self.read(store.participant_rows), store.PARTICIPANT_COLUMNS
        else:
            raise Refusal(404, "not_found", f"no export {table!r} (ratings, participants)")
        name = f"respira-{table}.{fmt}"
        headers = {"Content-Disposition": f'attachment; filename="{name}"'}
        if fmt == "json":
            return SafeJSONResponse(rows, headers=headers)
        if fmt == "csv":
            return Response(to_csv(rows, columns), media_type="text/csv; charset=utf-8", headers=headers)
        raise Refusal(404, "not_found", f"no export format {fmt!r} (csv, json)")

    async def video(self, request: Request) -> Response:
        stim = self.by_key.get(request.path_params["key"])
        if stim is None:
            raise Refusal(404, "not_found", "no such video")
        return FileResponse(
            stim.path,
            media_type="video/mp4",
            headers={"Cache-Control": "public, max-age=31536000, immutable"},
        )

    def page(self, name: str):
        async def endpoint(request: Request) -> Response:
            path = self.config.dist_dir / name
            if not path.is_file():
                return Response(
                    f"The survey's front end is not built: {path} is missing.\n"
                    "Run: npm --prefix survey ci && npm --prefix survey run build\n",
                    status_code=503,
                    media_type="text/plain; charset=utf-8",
                )
            return FileResponse(
                path, media_type="text/html; charset=utf-8", headers={"Cache-Control": "no-cache"}
            )

        return endpoint


_FORMULA = ("=", "+", "-", "@", "\t", "\r")


def _cell(value: Any) -> Any:
    """A CSV cell no spreadsheet takes for a formula: text that begins with = + - @ (or a tab
    or CR) gets a leading apostrophe. Numbers stay numbers."""
    if isinstance(value, str) and value.startswith(_FORMULA):
        return "'" + value
    return value


def to_csv(rows: list[dict], columns: tuple[str, ...]) -> str:
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: _cell(v) for k, v in row.items()} for row in rows)
    return out.getvalue()


class HashedAssets(StaticFiles):
    """The front end's bundles: Vite names each by the hash of its content, so an answer may be
    cached for a year."""

    def file_response(self, *args: Any, **kwargs: Any) -> Response:
        response = super().file_response(*args, **kwargs)
        response.headers["cache-control"] = "public, max-age=31536000, immutable"
        return response


async def _health(request: Request) -> Response:
    return SafeJSONResponse({"ok": True})


def _error(status: int, code: str, message: str, **extra: Any) -> JSONResponse:
    return SafeJSONResponse({"error": code, "message": message, **extra}, status_code=status)


async def _on_refusal(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, Refusal)
    return _error(exc.status, exc.code, exc.message, **exc.extra)


async def _on_http(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, HTTPException)
    code = {404: "not_found", 405: "method_not_allowed"}.get(exc.status_code, "http_error")
    message = {
        404: f"no such path: {request.url.path}",
        405: f"{request.method} is not allowed on {request.url.path}",
    }.get(exc.status_code, exc.detail)
    return _error(exc.status_code, code, message)


async def _on_database(request: Request, exc: Exception) -> Response:
    print(f"respira survey: database error: {exc}", file=sys.stderr, flush=True)
    return _error(503, "database_unavailable", "the database is unavailable; nothing was stored, try again")


async def _on_busy(request: Request, exc: Exception) -> Response:
    response = _error(503, "busy", f"{exc}; send the request again")
    response.headers["retry-after"] = "1"
    return response


async def _on_crash(request: Request, exc: Exception) -> Response:  # noted by Guard
    return _error(500, "internal", "the server failed on this request; nothing was stored")


_crashes: set[tuple[str, str, int]] = set()


def note_crash(error: BaseException) -> None:
    """One line on stderr the first time a failure happens at a place: its type and where (no
    message, which may hold a client's input; no traceback, which would be one per request)."""
    import traceback

    frames = traceback.extract_tb(error.__traceback__)
    ours = [f for f in frames if "respira" in f.filename] or frames or [None]
    where = ours[-1]
    place = (type(error).__name__, where.filename if where else "?", where.lineno if where else 0)
    if place in _crashes:
        return
    _crashes.add(place)
    print(
        f"respira study: internal error {place[0]} at {place[1]}:{place[2]} (the request got a 500; "
        "further ones from here are not logged)",
        file=sys.stderr,
        flush=True,
    )


SECURITY_HEADERS = [
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"x-frame-options", b"DENY"),
    (
        b"content-security-policy",
        b"default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; "
        b"media-src 'self' blob:; frame-ancestors 'none'; base-uri 'none'; form-action 'self'",
    ),
]


class _Stop(Exception):
    """Reading a request's body ended early: ``why`` is ``timeout`` or ``shutdown``."""

    def __init__(self, why: str):
        self.why = why


def host_name(value: bytes) -> str:
    """The host name of a Host header, lower case, without the port (IPv6 without brackets)."""
    text = value.decode("latin-1").strip().lower()
    if text.startswith("["):
        return text[1 : text.find("]")] if "]" in text else text
    return text.rsplit(":", 1)[0] if text.count(":") == 1 else text


class Guard:
    """ASGI middleware in front of the app, for every request:

    * the ``Host`` header must name this server (``Config.allowed_hosts``): a page that DNS
      rebinding points here is refused (421 ``unknown_host``);
    * once shutdown has begun (``Survey.begin_drain``) a request is answered ``503
      shutting_down`` and a body being read is not waited for;
    * a request body larger than ``max_body`` is refused (413, read no further), one that does
      not arrive whole within ``read_timeout`` seconds is answered 408;
    * every answer gets the security headers (and ``Cache-Control: no-store`` on the API);
    * a failure the app does not handle is noted once per place (``note_crash``), never a traceback.
    """

    def __init__(self, app: ASGIApp, max_body: int, read_timeout: float = 10.0, allowed_hosts=()):
        self.app = app
        self.max_body = max_body
        self.read_timeout = read_timeout
        self.allowed_hosts = frozenset(h.lower().strip("[]") for h in allowed_hosts)
        self.survey: Survey | None = None

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        api = scope["path"].startswith("/api/")
        started = False

        async def send_with_headers(message: Message) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
                headers = list(message.get("headers", []))
                names = {k.lower() for k, _ in headers}
                headers += [h for h in SECURITY_HEADERS if h[0] not in names]
                if api and b"cache-control" not in names:
                    headers.append((b"cache-control", b"no-store"))
                message = {**message, "headers": headers}
            await send(message)

        try:
            await self._handle(scope, receive, send_with_headers)
        except asyncio.CancelledError:  # shutdown ran out of time with this request
            if not started:
                await self._refuse(scope, receive, send_with_headers, *self._shutting_down())
        except Exception as error:  # noqa: BLE001 - answered already by _on_crash, or too late to
            note_crash(error)

    def _shutting_down(self) -> tuple[int, str, str, dict[str, str]]:
        return 503, "shutting_down", Survey.SHUTTING_DOWN, {"retry-after": "2"}

    async def _handle(self, scope: Scope, receive: Receive, send: Send) -> None:
        hosts = [v for k, v in scope.get("headers", []) if k == b"host"]
        if len(hosts) != 1:
            await self._refuse(scope, receive, send, 400, "bad_host", "the request needs one Host header")
            return
        if self.allowed_hosts and host_name(hosts[0]) not in self.allowed_hosts:
            await self._refuse(
                scope,
                receive,
                send,
                421,
                "unknown_host",
                f"this server does not answer for the host {_show(host_name(hosts[0]))} "
                "(respira study serve --allowed-host)",
            )
            return
        survey = self.survey
        if survey is not None and survey.draining:
            await self._refuse(scope, receive, send, *self._shutting_down())
            return
        declared = None
        for name, value in scope.get("headers", []):
            if name == b"content-length":
                try:
                    declared = int(value)
                except ValueError:
                    declared = -1
        if declared is not None and (declared < 0 or declared > self.max_body):
            await self._too_large(scope, receive, send, declared)
            return
        if scope["method"] in ("GET", "HEAD", "OPTIONS") and declared in (None, 0):
            await self.app(scope, receive, send)
            return
        # read the whole (small) body now, refusing it as soon as it grows too large or too slow
        chunks, size = [], 0
        deadline = asyncio.get_running_loop().time() + self.read_timeout
        kept = "respira.arrived_ms" in scope  # the survey's protocol keeps the body's time
        while True:
            try:
                message = await self._receive(receive, deadline, kept)
            except _Stop as stop:
                if stop.why == "shutdown":
                    await self._refuse(scope, receive, send, *self._shutting_down())
                else:
                    await self._refuse(
                        scope,
                        receive,
                        send,
                        408,
                        "request_timeout",
                        f"the request's body did not arrive within {self.read_timeout:g} s; "
                        "nothing was stored",
                    )
                return
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_body:
                await self._too_large(scope, receive, send, size)
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        delivered = False

        async def replay() -> Message:
            nonlocal delivered
            if not delivered:
                delivered = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _receive(self, receive: Receive, deadline: float, kept: bool) -> Message:
        """The next message of the request, or _Stop (too slow, or shutdown began). Behind
        :class:`~respira.survey.http.SurveyProtocol` (``kept``) the body's time is kept there
        — it answers, and tells the app the client has gone — and this only waits."""
        if kept:
            return await receive()
        survey = self.survey
        if survey is not None and survey.draining:
            raise _Stop("shutdown")
        try:
            async with asyncio.timeout_at(deadline):
                return await receive()
        except TimeoutError:
            raise _Stop("timeout") from None

    async def _refuse(
        self, scope: Scope, receive: Receive, send: Send, status: int, code: str, message: str, headers=None
    ) -> None:
        response = _error(status, code, message)
        response.headers["connection"] = "close"
        for k, v in (headers or {}).items():
            response.headers[k] = v
        await response(scope, receive, send)

    async def _too_large(self, scope: Scope, receive: Receive, send: Send, size: int) -> None:
        shown = "an invalid Content-Length" if size < 0 else f"{size} bytes"
        await self._refuse(
            scope,
            receive,
            send,
            413,
            "too_large",
            f"the request body ({shown}) is larger than the limit of "
            f"{self.max_body} bytes; nothing was read or stored",
        )


def create_app(config: Config) -> Guard:
    """The ASGI app for ``config``; the database opens when the app starts (ASGI lifespan)."""
    survey = Survey(config)

    @asynccontextmanager
    async def lifespan(app: Starlette):
        survey.draining = survey._drain_over = False
        survey.open()
        await survey.forget_old_platform_ids()

        async def every_hour() -> None:
            while True:
                await asyncio.sleep(3600)
                try:
                    await survey.forget_old_platform_ids()
                except (DatabaseError, DatabaseBusy):  # the next hour, then
                    pass

        chore = asyncio.create_task(every_hour())
        try:
            yield
        finally:
            chore.cancel()
            survey.close()

    dist = config.dist_dir
    routes = [
        Route("/", survey.page("index.html")),
        Route("/admin", survey.page("admin.html")),
        Route("/api/health", _health),
        Route("/api/study", survey.study),
        Route("/api/participants", survey.start, methods=["POST"]),
        Route("/api/session", survey.get_session),
        Route("/api/session/save", survey.visit("save"), methods=["POST"]),
        Route("/api/session/resume", survey.visit("resume"), methods=["POST"]),
        Route("/api/session/play", survey.play, methods=["POST"]),
        Route("/api/session/ratings", survey.rate, methods=["POST"]),
        Route("/api/session/complete", survey.complete, methods=["POST"]),
        Route("/api/admin/progress", survey.admin_progress),
        Route("/api/admin/forget-platform-ids", survey.admin_forget, methods=["POST"]),
        Route("/api/admin/{table:str}.{fmt:str}", survey.admin_export),
        Route("/stimuli/{key:str}.mp4", survey.video),
        Mount("/assets", app=HashedAssets(directory=dist / "assets", check_dir=False), name="assets"),
    ]
    app = Starlette(
        routes=routes,
        lifespan=lifespan,
        exception_handlers={
            Refusal: _on_refusal,
            HTTPException: _on_http,
            DatabaseError: _on_database,
            DatabaseBusy: _on_busy,
            Exception: _on_crash,
        },
    )
    # "/assets" → "/assets/" would be a redirect to a URL made of the request's Host header
    app.router.redirect_slashes = False
    guard = Guard(app, config.max_body, config.read_timeout, config.allowed_hosts)
    guard.survey = survey
    return guard
