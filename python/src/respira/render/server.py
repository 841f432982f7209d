"""The local web servers of a render: the viewer's page and avatar, and a sink for frames.

Both listen on free ports of 127.0.0.1 (never another interface):

- **the page**: the viewer's build (``viewer/dist``: ``$RESPIRA_VIEWER_DIST`` or the
  repository's; ``/?mode=render`` is its render mode) and the default virtual human at
  ``/avatar/respira-default.glb`` (the cached build, made first if missing or stale: ``respira
  avatar build``). It is the viewer's own server (:class:`respira.viewer.ViewerServer`, the one
  ``respira view`` runs), so the page is served exactly as in the live viewer; a small static
  server of the same routes stands in when that module is not there.
- **the frame sink**: ``POST /frames/<token>/<index>`` takes one captured frame (yuv420p,
  ``width·height·3/2`` bytes) of the capture whose token is ``<token>``. Frames may arrive out of
  order (the page keeps a few requests in flight); the sink hands them to its consumer strictly
  in order, and answers a request only once its frame has been consumed, which throttles the
  page to the encoder's speed. The page's requests are "simple" cross-origin requests (a body
  without a content type), answered with ``Access-Control-Allow-Origin``.
"""

from __future__ import annotations

import mimetypes
import os
import posixpath
import secrets
import threading
from collections.abc import Callable
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import unquote, urlsplit

from .errors import RenderError, ViewerNotFound

ENV_DIST = "RESPIRA_VIEWER_DIST"
AVATAR_URL = "/avatar/respira-default.glb"
MIME = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".mjs": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".json": "application/json",
    ".glb": "model/gltf-binary",
    ".gltf": "model/gltf+json",
    ".wasm": "application/wasm",
    ".png": "image/png",
    ".jpg": "image/jpeg",
    ".svg": "image/svg+xml",
    ".ktx2": "image/ktx2",
    ".hdr": "application/octet-stream",
    ".bin": "application/octet-stream",
}
MAX_FRAME_BYTES = 4096 * 4096 * 4


def default_dist() -> Path:
    """The viewer's build, found as ``respira view`` finds it (:func:`respira.viewer.server.default_dist`:
    ``$RESPIRA_VIEWER_DIST``, the installed package's copy, the repository's ``viewer/dist``)."""
    from ..viewer.server import default_dist as viewer_dist

    env = os.environ.get(ENV_DIST, "").strip()
    return Path(env).expanduser() if env else viewer_dist()


def check_dist(dist: Path) -> Path:
    dist = Path(dist)
    if not (dist / "index.html").is_file():
        raise ViewerNotFound(
            f"the viewer is not built: {dist / 'index.html'} is missing "
            f"(build it with `npm run build -w viewer`, or point ${ENV_DIST} at a build)"
        )
    return dist.resolve()


def default_avatar() -> Path:
    """The .glb served at ``/avatar/respira-default.glb``: the cached default, built if needed."""
    from ..avatar.build import ensure_default

    return ensure_default()


class FrameSink:
    """Receives the frames of one capture and calls ``consume(index, data)`` in index order.

    ``expected``: number of frames; ``size``: bytes per frame. Errors of the consumer (e.g. a
    dead encoder) are kept in :attr:`error` and reported to the page as HTTP 500, which stops
    the capture loop.
    """

    def __init__(self, expected: int, size: int, consume: Callable[[int, bytes], None]):
        self.token = secrets.token_hex(8)
        self.expected = expected
        self.size = size
        self.consume = consume
        self.next = 0
        self.error: BaseException | None = None
        self.cond = threading.Condition()
        self.done = threading.Event()

    def put(self, index: int, data: bytes) -> None:
        if len(data) != self.size:
            raise RenderError(
                f"frame {index}: {len(data)} bytes, expected {self.size} "
                "(the canvas does not have the size asked for)"
            )
        if not 0 <= index < self.expected:
            raise RenderError(f"frame {index}: outside 0…{self.expected - 1}")
        with self.cond:
            while self.next != index and self.error is None:
                if index < self.next:
                    raise RenderError(f"frame {index}: sent twice")
                self.cond.wait(timeout=1.0)
            if self.error is not None:
                raise RenderError(f"capture stopped: {self.error}")
            try:
                self.consume(index, data)
            except BaseException as error:
                self.error = error
                self.cond.notify_all()
                raise
            self.next += 1
            if self.next == self.expected:
                self.done.set()
            self.cond.notify_all()

    def fail(self, error: BaseException) -> None:
        with self.cond:
            if self.error is None:
                self.error = error
            self.cond.notify_all()


class _Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    disable_nagle_algorithm = True
    rbufsize = 1 << 20
    server: _Server

    def log_message(self, format, *args):  # noqa: A002 - quiet
        pass

    def _send(self, status: int, body: bytes = b"", ctype: str = "text/plain; charset=utf-8") -> None:
        self.send_response(status)
        self.send_header("Access-Control-Allow-Origin", "*")
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        if body and self.command != "HEAD":
            self.wfile.write(body)

    def do_HEAD(self):  # noqa: N802
        self.do_GET()

    def do_OPTIONS(self):  # noqa: N802 - a CORS preflight (not needed by the page's requests)
        self.send_response(HTTPStatus.NO_CONTENT)
        self.send_header("Access-Control-Allow-Origin", "*")
        self.send_header("Access-Control-Allow-Methods", "POST")
        self.send_header("Access-Control-Allow-Headers", "Content-Type")
        self.send_header("Content-Length", "0")
        self.end_headers()

    def do_GET(self):  # noqa: N802
        if self.server.dist is None:
            return self._send(HTTPStatus.NOT_FOUND, b"not found")
        path = unquote(urlsplit(self.path).path)
        if path == AVATAR_URL:
            file = self.server.avatar()
        else:
            rel = posixpath.normpath(path).lstrip("/")
            if rel in ("", "."):
                rel = "index.html"
            if rel.startswith("..") or "\0" in rel:
                return self._send(HTTPStatus.FORBIDDEN, b"forbidden")
            file = self.server.dist / rel
            if file.is_dir():
                file = file / "index.html"
        try:
            data = file.read_bytes()
        except OSError:
            return self._send(HTTPStatus.NOT_FOUND, f"not found: {path}".encode())
        ctype = (
            MIME.get(file.suffix.lower()) or mimetypes.guess_type(file.name)[0] or "application/octet-stream"
        )
        self._send(HTTPStatus.OK, data, ctype)

    def do_POST(self):  # noqa: N802
        parts = urlsplit(self.path).path.strip("/").split("/")
        length = int(self.headers.get("Content-Length") or 0)
        if len(parts) != 3 or parts[0] != "frames" or not 0 < length <= MAX_FRAME_BYTES:
            self.rfile.read(min(length, MAX_FRAME_BYTES))
            return self._send(HTTPStatus.BAD_REQUEST, b"bad frame request")
        data = self.rfile.read(length)
        sink = self.server.sinks.get(parts[1])
        if sink is None:
            return self._send(HTTPStatus.NOT_FOUND, b"no such capture")
        try:
            sink.put(int(parts[2]), data)
        except BaseException as error:  # noqa: BLE001 - reported to the page and kept
            sink.fail(error)
            return self._send(HTTPStatus.INTERNAL_SERVER_ERROR, str(error).encode())
        self._send(HTTPStatus.NO_CONTENT)


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True
    request_queue_size = 64

    def __init__(self, dist: Path | None, avatar: Path | None):
        super().__init__(("127.0.0.1", 0), _Handler)
        self.dist = dist
        self.sinks: dict[str, FrameSink] = {}
        self._avatar = avatar

    def avatar(self) -> Path:
        return self._avatar


class RenderServer:
    """The page's server and the frame sink, running in background threads until
    :meth:`close` (or the end of the ``with``).

    dist: the viewer's build (default :func:`default_dist`); avatar: the .glb to serve (default:
    the cached default avatar, built if needed); own_static: serve the page with this module's
    static server even when the viewer's is available.
    """

    def __init__(
        self,
        dist: str | os.PathLike | None = None,
        avatar: str | os.PathLike | None = None,
        own_static: bool = False,
    ):
        self.dist = check_dist(Path(dist) if dist else default_dist())
        self.avatar = Path(avatar) if avatar else default_avatar()
        viewer = None if own_static else _viewer_server()
        self._viewer = viewer(self.dist, self.avatar, "127.0.0.1", 0) if viewer else None
        self._server = _Server(None if self._viewer else self.dist, self.avatar)
        self._thread = threading.Thread(
            target=self._server.serve_forever, name="respira-render-sink", daemon=True
        )
        self._thread.start()
        if self._viewer is not None:
            self._viewer.start()

    @property
    def url(self) -> str:
        """The page's origin (no trailing slash)."""
        if self._viewer is not None:
            return self._viewer.url.rstrip("/")
        return self.sink_url

    @property
    def sink_url(self) -> str:
        return f"http://127.0.0.1:{self._server.server_address[1]}"

    @property
    def uses_viewer_server(self) -> bool:
        return self._viewer is not None

    def open_sink(self, sink: FrameSink) -> str:
        """Register ``sink``; returns the URL the page posts its frames to (+ index)."""
        self._server.sinks[sink.token] = sink
        return f"{self.sink_url}/frames/{sink.token}/"

    def close_sink(self, sink: FrameSink) -> None:
        self._server.sinks.pop(sink.token, None)

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=5)

    def __enter__(self) -> RenderServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _viewer_server():
    """The viewer's server class (``respira.viewer.ViewerServer``), or None without it."""
    try:
        from ..viewer.server import ViewerServer
    except ImportError:
        return None
    return ViewerServer
