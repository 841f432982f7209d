"""``respira study serve --workers N``: N server processes on one listening socket.

The command binds the socket, checks the stimuli, the database and the front end, then runs
:func:`supervise`: it starts N workers (``python -m respira.survey.worker``, each handed the
socket and its settings — the admin token among them — on a pipe, never on its command line),
prints the start-up line once all are ready, starts a worker again when one ends (a crash, an
out-of-memory kill), and on SIGTERM or SIGINT stops them all (each answers what it has in
flight, see ``http.py``) before it ends itself. The kernel hands each new connection to one of
the workers; a worker's queue of connections not yet accepted stays with the socket, so a
worker that dies takes only the requests it was answering — sent again, they get the answers
they had (the replay ledger is in the database).

The workers share nothing but the database: play ids, the replay ledger, resume state, the
resume-code key all live in PostgreSQL, so a participant's requests may go to any of them.
SQLite is refused: it has one writer, in one process.
"""

from __future__ import annotations

import json
import os
import select
import signal
import socket
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

from .config import Config
from .http import Limits

#: a worker that ends sooner than this after its start is started again only after a pause
#: (doubling, at most MAX_PAUSE s), so that a database that is down is not hammered
STEADY_S = 10.0
MAX_PAUSE = 30.0


def settings(config: Config, limits: Limits, fd: int) -> dict:
    """What a worker is started with (JSON)."""
    fields = asdict(config)
    fields["stimuli_dir"] = str(config.stimuli_dir)
    fields["stimuli_dirs"] = [str(f) for f in config.stimuli_dirs]
    fields["dist_dir"] = str(config.dist_dir)
    fields["allowed_hosts"] = list(config.allowed_hosts)
    return {"config": fields, "limits": asdict(limits), "fd": fd}


class _Worker:
    def __init__(self, index: int):
        self.index = index
        self.proc: subprocess.Popen | None = None
        self.started = 0.0
        self.pause = 0.0
        self.due = 0.0  # when to start it again


def _start(worker: _Worker, spec: dict, fd: int) -> None:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.pop("RESPIRA_ADMIN_TOKEN", None)  # it comes on the pipe, with the rest
    worker.proc = subprocess.Popen(
        [sys.executable, "-m", "respira.survey.worker"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        pass_fds=(fd,),
        env=env,
        text=True,
    )
    assert worker.proc.stdin is not None
    worker.proc.stdin.write(json.dumps(spec))
    worker.proc.stdin.close()
    worker.started = time.monotonic()


def _ready(worker: _Worker, timeout: float) -> bool:
    """Wait for the worker's "ready" (its database is open); False if it ended first."""
    proc = worker.proc
    assert proc is not None and proc.stdout is not None
    readable, _, _ = select.select([proc.stdout], [], [], timeout)
    line = proc.stdout.readline() if readable else ""
    proc.stdout.close()
    return line.strip() == "ready"


def _ended(proc: subprocess.Popen) -> str:
    code = proc.returncode
    if code is not None and code < 0:
        try:
            return f"ended by {signal.Signals(-code).name}"
        except ValueError:
            return f"ended by signal {-code}"
    return f"ended with exit code {code}"


def supervise(spec: dict, sock: socket.socket, n: int, ready_line: str) -> int:
    """Run ``n`` workers on ``sock`` until SIGTERM/SIGINT; the exit code."""
    fd = sock.fileno()
    os.set_inheritable(fd, True)
    stop = {"signal": None}
    wake_r, wake_w = socket.socketpair()
    wake_r.setblocking(False)
    wake_w.setblocking(False)
    signal.set_wakeup_fd(wake_w.fileno(), warn_on_full_buffer=False)

    def on_stop(signum, frame) -> None:
        stop["signal"] = signum

    previous = {s: signal.signal(s, on_stop) for s in (signal.SIGTERM, signal.SIGINT)}
    previous[signal.SIGCHLD] = signal.signal(signal.SIGCHLD, lambda signum, frame: None)
    workers = [_Worker(i + 1) for i in range(n)]
    try:
        for worker in workers:
            _start(worker, spec, fd)
        for worker in workers:
            if not _ready(worker, 60):
                worker.proc.wait(10)
                print(
                    f"respira study: worker {worker.index} did not start ({_ended(worker.proc)})",
                    file=sys.stderr,
                    flush=True,
                )
                return _stop_all(workers, 2)
        print(ready_line, file=sys.stderr, flush=True)
        while stop["signal"] is None:
            select.select([wake_r], [], [], 1.0)
            try:
                while wake_r.recv(512):
                    pass
            except BlockingIOError:
                pass
            if stop["signal"] is not None:
                break
            now = time.monotonic()
            for worker in workers:
                proc = worker.proc
                if proc is not None and proc.poll() is not None:
                    lived = now - worker.started
                    worker.pause = 0.0 if lived >= STEADY_S else min(max(worker.pause * 2, 1.0), MAX_PAUSE)
                    worker.due = now + worker.pause
                    print(
                        f"respira study: worker {worker.index} (pid {proc.pid}) {_ended(proc)}; started again"
                        + (f" in {worker.pause:g} s" if worker.pause else ""),
                        file=sys.stderr,
                        flush=True,
                    )
                    worker.proc = None
                if worker.proc is None and now >= worker.due:
                    _start(worker, spec, fd)
                    if not _ready(worker, 60):
                        worker.proc.wait(10)
                        worker.due = time.monotonic() + max(worker.pause, 1.0)
                        worker.proc = None
        return _stop_all(workers, 0)
    finally:
        signal.set_wakeup_fd(-1)
        for s, handler in previous.items():
            signal.signal(s, handler)
        wake_r.close()
        wake_w.close()


def _stop_all(workers: list[_Worker], code: int) -> int:
    """SIGTERM every worker (each answers what it has in flight), SIGKILL what is left after 30 s."""
    live = [w.proc for w in workers if w.proc is not None and w.proc.poll() is None]
    for proc in live:
        proc.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + 30
    for proc in live:
        try:
            proc.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return code


def _die_with_parent() -> None:
    """Linux: SIGTERM when the supervisor dies (no orphan keeps the socket)."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def run_worker() -> int:
    """A worker: settings on stdin, "ready" on stdout once the database is open, then serve."""
    _die_with_parent()
    spec = json.loads(sys.stdin.read())
    fields = dict(spec["config"])
    fields["stimuli_dir"] = Path(fields["stimuli_dir"])
    fields["stimuli_dirs"] = tuple(Path(f) for f in fields.get("stimuli_dirs", ()))
    fields["dist_dir"] = Path(fields["dist_dir"])
    fields["allowed_hosts"] = tuple(fields["allowed_hosts"])
    config = Config(**fields)
    limits = Limits(**spec["limits"])
    sock = socket.socket(fileno=spec["fd"])

    from .config import StimuliError
    from .db import DatabaseError
    from .http import effective_limits, serve
    from .server import create_app

    try:
        app = create_app(config)
        app.survey.open()
    except (StimuliError, DatabaseError) as error:
        print(f"respira study: worker: {error}", file=sys.stderr, flush=True)
        return 2
    limits, _ = effective_limits(limits)  # the supervisor warned already
    print("ready", flush=True)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())  # the supervisor reads nothing more
    try:
        serve(app, sock, limits)
    finally:
        app.survey.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(run_worker())
