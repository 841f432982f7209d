"""The survey's commands: ``respira study serve``, ``export`` and ``placeholders`` (the ``survey``
extra).

    respira study serve [--db URL] [--stimuli DIR [--stimuli DIR --design within|between]]
                        [--host H] [--port P] [--admin-token T]
                        [--completion-url URL] [--consent FILE] [--dist DIR]
                        [--allowed-host NAME]... [--max-connections N] [--read-timeout S]
                        [--platform-id-days D] [--workers N]
    respira study export [--db URL | --stimuli DIR] [--table ratings|participants]
                         [--format csv|json] [-o FILE]
    respira study placeholders DIR [--seconds S] [--presets NAME]

``--stimuli`` names a folder of one preset set (its ``manifest.json``'s ``"presets"``; none:
paper2010). Given twice (one folder per set) the survey runs both sets, ``--design within``
(every participant rates all 56 videos) or ``--design between`` (each participant is assigned
one set, to the set fewer sessions have started).

``--db`` is ``sqlite:///FILE`` (the default: ``survey.sqlite3`` next to the stimuli folder) or
``postgresql://USER@HOST:PORT/DB``. The admin token comes from ``--admin-token``, else from
``$RESPIRA_ADMIN_TOKEN``, else from the file ``admin-token`` next to the stimuli folder (mode
0600), which is made with a new token the first time; only the file's name is printed (stderr
may go to journald).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import secrets
import socket
import sys
from pathlib import Path

from .runner import CliError, command

DEFAULT_STIMULI = Path("out/stimuli")
MIN_TOKEN = 16


def register_study(sub: argparse._SubParsersAction) -> None:
    """``respira study serve``, ``export`` and ``placeholders``."""
    serve = command(
        sub,
        "serve",
        run_serve,
        extra="survey",
        help="run the online survey (anonymous, save and resume) on the rendered stimuli",
    )
    serve.add_argument("--db", help="database URL (default: sqlite:///<stimuli>/../survey.sqlite3)")
    serve.add_argument(
        "--stimuli",
        type=Path,
        action="append",
        default=None,
        metavar="DIR",
        help="folder of one preset set's 28 videos <state>_<condition>.mp4 (default: out/stimuli); "
        "twice for both sets (with --design)",
    )
    serve.add_argument(
        "--design",
        choices=("within", "between"),
        help="with two --stimuli folders: within (every participant rates both sets) or between "
        "(each participant is assigned one set, balanced)",
    )
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (default: 127.0.0.1)")
    serve.add_argument("--port", type=int, default=8000, help="port (default: 8000; 0: any free port)")
    serve.add_argument("--admin-token", help="token of the admin view (default: $RESPIRA_ADMIN_TOKEN)")
    serve.add_argument("--completion-url", help="link shown with the completion code (e.g. Prolific's)")
    serve.add_argument(
        "--consent", type=Path, help="an HTML file with the consent page's text (default: built in)"
    )
    serve.add_argument(
        "--dist", type=Path, default=None, help="the built front end (default: the packaged one)"
    )
    serve.add_argument(
        "--allowed-host",
        action="append",
        default=[],
        metavar="NAME",
        help="a host name participants reach the server by (the Host header), e.g. survey.example.org; "
        "repeatable (default: the --host address, and localhost on loopback)",
    )
    serve.add_argument(
        "--max-connections",
        type=_whole(16, 100_000),
        default=1000,
        help="connections held at once; beyond it the longest idle one is closed (default: 1000)",
    )
    serve.add_argument(
        "--read-timeout",
        type=_seconds(0.5, 300),
        default=10.0,
        help="seconds a client has for a request's head, and again for its body (default: 10)",
    )
    serve.add_argument(
        "--workers",
        type=_whole(1, 64),
        default=1,
        help="server processes on the one port, sharing nothing but the database "
        "(PostgreSQL only; default: 1)",
    )
    serve.add_argument(
        "--platform-id-days",
        type=_whole(1, 365),
        default=30,
        help="days after a session began when its Prolific/MTurk ids are erased (default: 30)",
    )
    export = command(
        sub,
        "export",
        run_export,
        extra="survey",
        help="the survey's ratings as CSV or JSON (long format), without a server",
    )
    export.add_argument("--db", help="database URL (default: as for serve)")
    export.add_argument("--stimuli", type=Path, default=DEFAULT_STIMULI, help="to find the default database")
    export.add_argument("--table", choices=("ratings", "participants"), default="ratings")
    export.add_argument("--format", choices=("csv", "json"), default="csv")
    export.add_argument("-o", "--output", type=Path, help="file to write (default: stdout)")
    ph = command(
        sub,
        "placeholders",
        run_placeholders,
        extra="survey",
        help="stand-in stimuli: 28 placeholder videos (to try the survey without the renderer)",
    )
    ph.add_argument("folder", type=Path)
    ph.add_argument("--seconds", type=float, default=3.0, help="length of each video (default: 3)")
    ph.add_argument(
        "--presets",
        default=None,
        metavar="NAME",
        help="the preset set the folder stands for (its manifest.json; default: paper2010); "
        "each set's placeholders differ from the other's",
    )


def _whole(lo: int, hi: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{value} is not from {lo} to {hi}")
        return value

    return parse


def _seconds(lo: float, hi: float):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{value:g} is not from {lo:g} to {hi:g} seconds")
        return value

    return parse


LOOPBACK = ("127.0.0.1", "localhost", "::1")
HOST_NAME = re.compile(r"[a-z0-9]([a-z0-9-]*[a-z0-9])?(\.[a-z0-9]([a-z0-9-]*[a-z0-9])?)*")
IPV6 = re.compile(r"[0-9a-f:.]*:[0-9a-f:.]*")


def allowed_hosts(host: str, given: list[str]) -> tuple[str, ...]:
    """The Host header's names to answer for: those given, else the address listened on (and
    the loopback names on loopback); CliError for a wildcard address without any."""
    names = [n.strip().lower().strip("[]") for n in given]
    bad = [n for n in names if not (HOST_NAME.fullmatch(n) or IPV6.fullmatch(n))]
    if bad:
        raise CliError(f"--allowed-host {bad[0]!r} is not a host name (like survey.example.org)")
    if names:
        return tuple(dict.fromkeys(names))
    if host in ("0.0.0.0", "::", ""):
        raise CliError(
            f"--host {host or '0.0.0.0'} answers on every address: name the host participants use "
            "with --allowed-host (e.g. --allowed-host survey.example.org)"
        )
    loopback = host in LOOPBACK or host.startswith("127.")
    return tuple(dict.fromkeys([host.lower(), *(LOOPBACK if loopback else ())]))


def _admin_token(args: argparse.Namespace) -> tuple[str, Path | None]:
    """The admin token, and the file it is kept in when it was not given: ``admin-token`` next
    to the stimuli folder, made (mode 0600, a new token) the first time, refused if others may
    read it."""
    token = args.admin_token or os.environ.get("RESPIRA_ADMIN_TOKEN")
    if token is not None:
        if len(token) < MIN_TOKEN:
            raise CliError(f"the admin token must have at least {MIN_TOKEN} characters")
        return token, None
    path = Path(_folders(args)[0]).resolve().parent / "admin-token"
    try:
        if path.exists():
            if path.stat().st_mode & 0o077:
                raise CliError(f"the admin token file {path} is readable by others (chmod 600 {path})")
            token = path.read_text(encoding="utf-8").strip()
            if len(token) < MIN_TOKEN:
                raise CliError(f"the admin token in {path} has fewer than {MIN_TOKEN} characters")
            return token, path
        if not path.parent.is_dir():
            raise CliError(f"cannot keep the admin token in {path}: the folder does not exist")
        token = secrets.token_urlsafe(24)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(token + "\n")
    except OSError as error:
        raise CliError(
            f"cannot keep the admin token in {path}: {error.strerror or error} (set RESPIRA_ADMIN_TOKEN)"
        ) from None
    return token, path


def _folders(args: argparse.Namespace) -> list[Path]:
    """The ``--stimuli`` folders (default: ``out/stimuli``)."""
    return list(args.stimuli or [DEFAULT_STIMULI])


def run_serve(args: argparse.Namespace) -> int:
    from ..survey.config import Config, StimuliError, check_design, default_db_url, default_dist
    from ..survey.db import DatabaseError
    from ..survey.http import Limits, effective_limits, serve
    from ..survey.server import create_app

    folders = _folders(args)
    if len(folders) > 2:
        raise CliError(f"--stimuli was given {len(folders)} times: one folder per preset set, two at most")
    try:
        check_design(args.design, len(folders))
    except StimuliError as error:
        raise CliError(str(error)) from None
    db_url = args.db or default_db_url(folders[0])
    if args.workers > 1 and not db_url.lower().startswith(("postgresql:", "postgres:")):
        raise CliError(
            f"--workers {args.workers} needs PostgreSQL (--db postgresql://USER@HOST:PORT/DB): "
            "SQLite has one writer, in one process"
        )
    token, token_file = _admin_token(args)
    if not 0 <= args.port <= 65535:
        raise CliError(f"--port {args.port} is not a port number (0–65535)")
    consent = None
    if args.consent is not None:
        try:
            consent = args.consent.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as error:
            raise CliError(f"--consent {args.consent}: {getattr(error, 'strerror', None) or error}") from None
    limits, warning = effective_limits(
        Limits(max_connections=args.max_connections, read_timeout=args.read_timeout)
    )
    config = Config(
        db_url=db_url,
        stimuli_dir=folders[0],
        stimuli_dirs=tuple(folders),
        design=args.design,
        admin_token=token,
        completion_url=args.completion_url,
        consent_html=consent,
        dist_dir=args.dist or default_dist(),
        read_timeout=limits.read_timeout,
        allowed_hosts=allowed_hosts(args.host, args.allowed_host),
        platform_id_days=args.platform_id_days,
        drain_grace=limits.drain,
    )
    try:
        app = create_app(config)
        app.survey.open()
    except (StimuliError, DatabaseError) as error:
        raise CliError(str(error)) from None
    if not (config.dist_dir / "index.html").is_file():
        print(
            f"respira study: warning: the front end is not built ({config.dist_dir}/index.html is "
            "missing): npm --prefix survey ci && npm --prefix survey run build",
            file=sys.stderr,
        )
    try:
        family = socket.AF_INET6 if ":" in args.host else socket.AF_INET
        sock = socket.socket(family, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((args.host, args.port))
        sock.listen(2048)
    except OSError as error:
        app.survey.close()
        raise CliError(f"cannot listen on {args.host}:{args.port}: {error.strerror or error}") from None
    host, port = sock.getsockname()[:2]
    shown = f"[{host}]" if ":" in host else host
    survey = app.survey
    sets = " and ".join(survey.sets)
    what = f"{sets}, {survey.design}-subjects" if survey.design != "single" else sets
    lines = [
        f"respira study: survey on http://{shown}:{port}/  admin view on http://{shown}:{port}/admin  "
        f"database {survey.db.url}  stimuli {what} ({survey.n_trials} videos each)"
        + (f"  ({args.workers} worker processes)" if args.workers > 1 else "")
    ]
    if token_file is not None:
        lines.append(f"respira study: admin token in {token_file} (set RESPIRA_ADMIN_TOKEN to choose one)")
    if warning:
        lines.append(f"respira study: warning: {warning}")
    if args.workers > 1:
        from ..survey.worker import settings, supervise

        app.survey.close()  # each worker opens its own
        try:
            return supervise(settings(config, limits, sock.fileno()), sock, args.workers, "\n".join(lines))
        finally:
            sock.close()
    print("\n".join(lines), file=sys.stderr, flush=True)
    # No access log and no proxy headers: the server never sees or writes who a client is.
    try:
        serve(app, sock, limits)
    finally:
        app.survey.close()
    return 0


def run_export(args: argparse.Namespace) -> int:
    from ..survey import store
    from ..survey.config import default_db_url
    from ..survey.db import DatabaseError, open_database
    from ..survey.server import to_csv

    try:
        db = open_database(args.db or default_db_url(args.stimuli))
    except DatabaseError as error:
        raise CliError(str(error)) from None
    try:
        if args.table == "ratings":
            rows, columns = db.run(store.rating_rows), store.RATING_COLUMNS
        else:
            rows, columns = db.run(store.participant_rows), store.PARTICIPANT_COLUMNS
    finally:
        db.close()
    text = to_csv(rows, columns) if args.format == "csv" else json.dumps(rows, indent=1) + "\n"
    if args.output:
        args.output.write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


def run_placeholders(args: argparse.Namespace) -> int:
    from ..library import PRESET_SETS
    from ..survey.placeholders import make_stimuli

    if not 0.1 <= args.seconds <= 60:
        raise CliError(f"--seconds {args.seconds} is not from 0.1 to 60")
    if args.presets is not None and args.presets not in PRESET_SETS:
        raise CliError(f"--presets {args.presets!r} is not a preset set ({', '.join(PRESET_SETS)})")
    make_stimuli(args.folder, args.seconds, presets=args.presets)
    of = f" ({args.presets})" if args.presets else ""
    print(
        f"respira study: wrote 28 placeholder videos{of} of {args.seconds:g} s to {args.folder}",
        file=sys.stderr,
    )
    return 0
