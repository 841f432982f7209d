"""``respira serve``: the live breathing server (the ``serve`` extra); docs/serve.md.

    respira serve [--host 127.0.0.1] [--port 8765] [--rate 60] [--vmc [ID=]HOST:PORT]...
                  [--max-clients 1000] [--max-characters 1000] [--allowed-origin URL]... [--log]

Listens on ``ws://HOST:PORT/`` and prints the address on stderr; SIGTERM or Ctrl-C stops it,
closing every connection (1001, going away).
"""

from __future__ import annotations

import argparse
import asyncio
import errno
import logging
import sys

from .patterns import presets_option
from .runner import CliError, command


def register(sub: argparse._SubParsersAction) -> None:
    p = command(
        sub,
        "serve",
        run,
        extra="serve",
        help="the live breathing server: characters driven over a WebSocket (JSON, SmartBody's "
        "commands), streamed back and sent over VMC",
        description="Run breathers for any number of characters, driven over a WebSocket at "
        "ws://HOST:PORT/ (docs/serve.md).",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default: 127.0.0.1)")
    p.add_argument("--port", type=int, default=8765, help="port (default: 8765; 0: any free port)")
    p.add_argument("--rate", type=float, default=60.0, help="frames per second, 1–240 (default: 60)")
    p.add_argument(
        "--vmc",
        action="append",
        default=[],
        metavar="[ID=]HOST:PORT",
        help="send each frame's breathChest/breathBelly over VMC (OSC/UDP) to a receiver such as "
        "VSeeFace or EVMC4U (port 39539); ID= sends one character only; repeatable",
    )
    p.add_argument("--max-clients", type=int, default=1000, help="connections at once (default: 1000)")
    presets_option(p)
    p.add_argument("--max-characters", type=int, default=1000, help="characters at once (default: 1000)")
    p.add_argument(
        "--allowed-origin",
        action="append",
        default=[],
        metavar="URL",
        help="a web page's origin allowed to connect (e.g. https://example.org); pages on loopback and "
        "non-browser clients always are; '*' allows any; repeatable",
    )
    p.add_argument(
        "--log", action="store_true", help="log the protocol's events too (handshakes, dropped connections)"
    )


def run(args: argparse.Namespace) -> int:
    from ..serve.server import RATE_RANGE, BreathingServer, ServerSettings
    from ..serve.vmc import parse_target

    if not 0 <= args.port <= 65535:
        raise CliError(f"--port: {args.port} is not in [0, 65535]")
    lo, hi = RATE_RANGE
    if not lo <= args.rate <= hi:
        raise CliError(f"--rate: {args.rate:g} is not in [{lo:g}, {hi:g}] frames per second")
    for name in ("max_clients", "max_characters"):
        if not 1 <= getattr(args, name) <= 100_000:
            raise CliError(f"--{name.replace('_', '-')}: {getattr(args, name)} is not in [1, 100000]")
    try:
        targets = [parse_target(t) for t in args.vmc]
    except ValueError as error:
        raise CliError(f"--vmc {error}") from None
    settings = ServerSettings(
        host=args.host,
        port=args.port,
        rate=args.rate,
        vmc=targets,
        max_clients=args.max_clients,
        max_characters=args.max_characters,
        origins=args.allowed_origin or None,
        presets=args.presets,
    )
    # the server's own failures (a bug) are always said; the protocol's chatter (handshakes that
    # fail, connections that drop) only with --log
    logging.basicConfig(
        level=logging.INFO if args.log else logging.ERROR, format="respira serve: %(message)s"
    )
    if not args.log:
        logging.getLogger("respira.serve.ws").setLevel(logging.CRITICAL)
    try:
        server = BreathingServer(settings)
    except OSError as error:  # a VMC host that does not resolve
        raise CliError(f"--vmc: {error.strerror or error}") from None

    def ready(url: str) -> None:
        vmc = "".join(f"; VMC to {ident + '=' if ident else ''}{h}:{p}" for ident, (h, p) in targets)
        print(
            f"respira serve: {url} ({args.rate:g} frames/s{vmc}); SIGTERM or Ctrl-C stops",
            file=sys.stderr,
            flush=True,
        )

    try:
        asyncio.run(server.run(ready, signals=True))
    except OSError as error:
        why = (
            "the port is in use (stop the other server or pass --port)"
            if error.errno == errno.EADDRINUSE
            else error.strerror or str(error)
        )
        raise CliError(f"cannot listen on {args.host}:{args.port}: {why}") from None
    print("respira serve: stopped", file=sys.stderr, flush=True)
    return 0
