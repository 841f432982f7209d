"""``respira view``: serve the live viewer and its render mode.

    respira view [--host 127.0.0.1] [--port 8000] [--dist DIR] [--avatar GLB] [--models DIR] [--log]

Serves the built app (``viewer/dist``; build it with ``npm run build -w viewer`` — ``make demo``
does) and the cached default avatar (``respira avatar path``; ``respira avatar build`` makes it)
at ``/avatar/respira-default.glb``, and prints the address. It builds nothing. Bad input (no
built app, a port in use) ends with exit code 2 and a one-line message on stderr.
"""

from __future__ import annotations

import argparse
import errno
import sys
from collections.abc import Sequence
from pathlib import Path

from .server import AVATAR_ROUTE, ViewerServer, default_dist

EXIT_USAGE = 2


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="respira view",
        description="Serve the live viewer (and its render mode, /?mode=render) with the default avatar.",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default: 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="port (default: 8000; 0: any free port)")
    p.add_argument("--dist", type=Path, default=None, help="the built app (default: viewer/dist)")
    p.add_argument(
        "--avatar",
        type=Path,
        default=None,
        help="the default character (default: the cached one, `respira avatar path`)",
    )
    p.add_argument(
        "--models", type=Path, default=None, help="a folder served under /models/ (open /?model=/models/FILE)"
    )
    p.add_argument("--log", action="store_true", help="log every request on stderr")
    return p


def _default_avatar() -> Path:
    from respira.avatar.build import default_path

    return default_path()


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    dist = args.dist or default_dist()
    if not (dist / "index.html").is_file():
        print(
            f"respira view: the viewer is not built ({dist}/index.html is missing): run "
            "`npm ci && npm run build -w js && npm run build -w viewer` (or `make demo`)",
            file=sys.stderr,
        )
        return EXIT_USAGE
    if args.models is not None and not args.models.is_dir():
        print(f"respira view: --models: {args.models} is not a folder", file=sys.stderr)
        return EXIT_USAGE
    if not 0 <= args.port <= 65535:
        print(f"respira view: --port: {args.port} is not in [0, 65535]", file=sys.stderr)
        return EXIT_USAGE
    avatar = args.avatar or _default_avatar()
    if not avatar.is_file():
        print(
            f"respira view: warning: no avatar at {avatar} (the page will say so): build it with "
            "`respira avatar build`",
            file=sys.stderr,
        )
    try:
        server = ViewerServer(dist, avatar, args.host, args.port, args.models, quiet=not args.log)
    except OSError as error:
        why = (
            "the port is in use (stop the other server or pass --port)"
            if error.errno == errno.EADDRINUSE
            else error.strerror or str(error)
        )
        print(f"respira view: cannot listen on {args.host}:{args.port}: {why}", file=sys.stderr)
        return EXIT_USAGE
    print(
        f"Respira viewer on {server.url}  (render mode: {server.url}?mode=render; "
        f"avatar: {AVATAR_ROUTE}; Ctrl-C to stop)",
        flush=True,
    )
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.httpd.server_close()
    return 0
