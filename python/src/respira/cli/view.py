"""``respira view``: serve the live viewer and its render mode (the core alone: no extra).

    respira view [--host 127.0.0.1] [--port 8000] [--dist DIR] [--avatar GLB] [--models DIR] [--log]

Serves the built app (inside an installed package, or the repository's ``viewer/dist``, built by
``make setup``) and the cached default avatar (``respira avatar path``; ``respira avatar build``
makes it) at ``/avatar/respira-default.glb``, and prints the address. It builds nothing.
"""

from __future__ import annotations

import argparse
import errno
import sys
from pathlib import Path

from ..library import DEFAULT_PRESETS
from .patterns import presets_option
from .runner import CliError, command


def register(sub: argparse._SubParsersAction) -> None:
    p = command(
        sub,
        "view",
        run,
        help="serve the live viewer (the character breathing in each pattern) on 127.0.0.1:8000",
        description="Serve the live viewer (and its render mode, /?mode=render) with the default avatar.",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default: 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="port (default: 8000; 0: any free port)")
    p.add_argument("--dist", type=Path, default=None, help="the built app (default: the packaged one)")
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
    presets_option(p)


def run(args: argparse.Namespace) -> int:
    from ..avatar.fetch import default_avatar_path
    from ..viewer.server import AVATAR_ROUTE, ViewerServer, default_dist

    dist = args.dist or default_dist()
    if not (dist / "index.html").is_file():
        raise CliError(
            f"the viewer is not built ({dist}/index.html is missing): run "
            "`npm ci && npm run build -w js && npm run build -w viewer` (or `make demo`)"
        )
    if args.models is not None and not args.models.is_dir():
        raise CliError(f"--models: {args.models} is not a folder")
    if not 0 <= args.port <= 65535:
        raise CliError(f"--port: {args.port} is not in [0, 65535]")
    avatar = args.avatar or default_avatar_path()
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
        raise CliError(f"cannot listen on {args.host}:{args.port}: {why}") from None
    page = server.url + ("" if args.presets == DEFAULT_PRESETS else f"?presets={args.presets}")
    print(
        f"Respira viewer on {page}  (render mode: {server.url}?mode=render; "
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
