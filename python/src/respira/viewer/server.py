"""A small static server for the viewer: the built app, the default avatar, optional models.

Routes (GET and HEAD only):

* ``/`` and ``/index.html``, ``/assets/…`` — the built app (``viewer/dist``), no directory listings;
* ``/avatar/respira-default.glb`` — the cached default character (``respira avatar path``);
* ``/models/<file>`` — files of ``--models DIR`` (for ``/?model=/models/x.vrm``), when given.

Anything else is a 404, so a ``?model=`` URL that points nowhere fails visibly in the page.
Paths are resolved inside their folder (no ``..`` escapes). The server listens on 127.0.0.1 by
default, one thread per request (``ThreadingHTTPServer``).
"""

from __future__ import annotations

import mimetypes
import os
import posixpath
import threading
from http import HTTPStatus
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import unquote, urlsplit

AVATAR_ROUTE = "/avatar/respira-default.glb"
MODELS_ROUTE = "/models/"

TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".mjs": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".json": "application/json",
    ".map": "application/json",
    ".svg": "image/svg+xml",
    ".png": "image/png",
    ".jpg": "image/jpeg",
    ".jpeg": "image/jpeg",
    ".webp": "image/webp",
    ".ktx2": "image/ktx2",
    ".wasm": "application/wasm",
    ".glb": "model/gltf-binary",
    ".vrm": "model/gltf-binary",
    ".gltf": "model/gltf+json",
    ".bin": "application/octet-stream",
}


def default_dist() -> Path:
    """The built app: ``$RESPIRA_VIEWER_DIST``; else the copy an installed package carries
    (``respira/_viewer``, put there when the wheel is built); else the repository's ``viewer/dist``."""
    env = os.environ.get("RESPIRA_VIEWER_DIST")
    if env:
        return Path(env)
    packaged = Path(__file__).resolve().parents[1] / "_viewer"
    if (packaged / "index.html").is_file():
        return packaged
    return Path(__file__).resolve().parents[4] / "viewer" / "dist"


def _inside(folder: Path, relative: str) -> Path | None:
    """``folder/relative`` if it is a file inside ``folder``, else None."""
    parts = [p for p in posixpath.normpath("/" + relative).split("/") if p]
    if any(p in ("..", ".") or "\\" in p for p in parts):
        return None
    path = folder.joinpath(*parts) if parts else folder
    try:
        path = path.resolve()
        path.relative_to(folder.resolve())
    except (OSError, ValueError):
        return None
    return path if path.is_file() else None


class _Handler(SimpleHTTPRequestHandler):
    server: _Server
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args) -> None:  # noqa: A002 - the base class's name
        if self.server.quiet:
            return
        super().log_message(format, *args)

    def _resolve(self) -> Path | None:
        path = unquote(urlsplit(self.path).path)
        srv = self.server
        if path == AVATAR_ROUTE:
            return srv.avatar if srv.avatar is not None and srv.avatar.is_file() else None
        if path.startswith(MODELS_ROUTE):
            return _inside(srv.models, path[len(MODELS_ROUTE) :]) if srv.models is not None else None
        if path in ("/", ""):
            path = "/index.html"
        return _inside(srv.dist, path)

    def _send(self, head_only: bool) -> None:
        path = self._resolve()
        if path is None:
            body = b"not found\n"
            self.send_response(HTTPStatus.NOT_FOUND)
            self.send_header("Content-Type", "text/plain; charset=utf-8")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            if not head_only:
                self.wfile.write(body)
            return
        data = path.read_bytes()
        kind = TYPES.get(path.suffix.lower()) or mimetypes.guess_type(path.name)[0]
        kind = kind or "application/octet-stream"
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(data)))
        # hashed bundles may be cached; the page, the avatar and models are checked every time
        immutable = "/assets/" in self.path and path.suffix in (".js", ".css")
        self.send_header("Cache-Control", "public, max-age=31536000, immutable" if immutable else "no-cache")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        if not head_only:
            self.wfile.write(data)

    def do_GET(self) -> None:  # noqa: N802 - http.server's name
        self._send(False)

    def do_HEAD(self) -> None:  # noqa: N802
        self._send(True)

    def _refuse(self) -> None:
        self.send_response(HTTPStatus.METHOD_NOT_ALLOWED)
        self.send_header("Allow", "GET, HEAD")
        self.send_header("Content-Length", "0")
        self.end_headers()

    do_POST = do_PUT = do_DELETE = do_PATCH = _refuse  # noqa: N815


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True
    dist: Path
    avatar: Path | None
    models: Path | None
    quiet: bool


class ViewerServer:
    """The viewer's server; ``port=0`` picks a free port. Use as a context manager, or
    :meth:`serve_forever`.

    ``dist``: the built app (must hold ``index.html``); ``avatar``: the default character's .glb
    (may be missing: the page then says how to build it); ``models``: a folder served under
    ``/models/`` (optional).
    """

    def __init__(
        self,
        dist: Path,
        avatar: Path | None,
        host: str = "127.0.0.1",
        port: int = 8000,
        models: Path | None = None,
        quiet: bool = True,
    ):
        self.httpd = _Server((host, port), _Handler)
        self.httpd.dist = Path(dist)
        self.httpd.avatar = Path(avatar) if avatar is not None else None
        self.httpd.models = Path(models) if models is not None else None
        self.httpd.quiet = quiet
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        host, port = self.httpd.server_address[:2]
        return f"http://{host}:{port}/"

    def serve_forever(self) -> None:
        self.httpd.serve_forever(poll_interval=0.2)

    def start(self) -> ViewerServer:
        self._thread = threading.Thread(target=self.serve_forever, name="respira-view", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        if self._thread is not None:
            self.httpd.shutdown()
            self._thread.join(timeout=5)
            self._thread = None
        self.httpd.server_close()

    def __enter__(self) -> ViewerServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()
