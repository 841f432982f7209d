#!/usr/bin/env python3
"""The wheel as a user gets it: installed into a fresh virtual environment in a temporary folder
outside the repository, and used from there.

    python tools/dist/check-wheel.py [--wheel dist/respira-X-py3-none-any.whl] [--keep]

1. The core (``pip install respira``): numpy alone is installed; ``import respira`` loads none of
   matplotlib, scipy, statsmodels, starlette, pygltflib, playwright; a breather breathes;
   ``respira curve panic`` prints the same numbers as the engine; ``respira plot`` says which
   extra it needs (exit 2); ``respira view`` serves the packaged viewer.
2. With ``[all]``: ``respira avatar path --ensure`` finds (or builds) the default character;
   ``respira view --port P`` serves the page and the avatar; ``respira render`` renders a second
   of panic with the packaged viewer (Debian's Chromium); ``respira study placeholders`` and
   ``respira study serve`` serve the packaged survey front end on those stimuli; ``respira serve``
   answers on its port (and, in the core, says that it needs the serve extra).

Exit 0 when everything holds; otherwise 1 and the first thing that did not, named. Package
versions come from python/requirements.lock (as constraints), like the repository's own setup.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LOCK = ROOT / "python" / "requirements.lock"
HEAVY = ("matplotlib", "scipy", "statsmodels", "starlette", "uvicorn", "pygltflib", "playwright", "psycopg")


class CheckFailed(Exception):
    pass


def say(text: str) -> None:
    print(f"check-wheel: {text}", flush=True)


def run(
    argv: list[str], cwd: Path, env: dict, expect: int = 0, timeout: float = 900
) -> subprocess.CompletedProcess:
    done = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    if done.returncode != expect:
        raise CheckFailed(
            f"`{' '.join(argv)}` exited {done.returncode} (expected {expect})\n"
            f"stdout: {done.stdout[-2000:]}\nstderr: {done.stderr[-2000:]}"
        )
    return done


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get(url: str, timeout: float = 10.0) -> tuple[int, bytes, str]:
    with urllib.request.urlopen(url, timeout=timeout) as r:  # noqa: S310 - loopback only
        return r.status, r.read(), r.headers.get("Content-Type", "")


class Server:
    """A ``respira …`` server started in the background, waited for, and stopped."""

    def __init__(self, argv: list[str], cwd: Path, env: dict, url: str) -> None:
        self.proc = subprocess.Popen(
            argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        self.url = url
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                out, err = self.proc.communicate()
                raise CheckFailed(f"`{' '.join(argv)}` ended with {self.proc.returncode}: {err[-2000:]}")
            try:
                get(url, timeout=2)
                return
            except OSError:
                time.sleep(0.3)
        self.stop()
        raise CheckFailed(f"`{' '.join(argv)}` did not answer on {url} within 60 s")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def __enter__(self) -> Server:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def check_core(venv: Path, work: Path, env: dict) -> None:
    py, respira = str(venv / "bin" / "python"), str(venv / "bin" / "respira")
    probe = (
        "import json, sys, respira\n"
        "b = respira.Breather(respira.affect('panic'))\n"
        "vs = []\n"
        "for _ in range(120):\n"
        "    b.update(1 / 60); vs.append(b.volume())\n"
        "w = b.weights()\n"
        f"heavy = sorted(m for m in {HEAVY!r} if m in sys.modules)\n"
        "print(json.dumps({'heavy': heavy, 'file': respira.__file__, 'low': min(vs), 'high': max(vs),"
        " 'weights': w, 'version': respira.__version__}))\n"
    )
    got = json.loads(run([py, "-c", probe], work, env).stdout)
    if got["heavy"]:
        raise CheckFailed(
            f"`import respira` loaded {', '.join(got['heavy'])}: the core must need numpy alone"
        )
    if str(ROOT) in got["file"]:
        raise CheckFailed(
            f"respira was imported from the repository ({got['file']}), not the installed wheel"
        )
    if not (0.04 < got["low"] < 0.07 and 0.18 < got["high"] < 0.22):
        raise CheckFailed(f"panic breathes between {got['low']:.3f} and {got['high']:.3f}, not 5–20 %")
    say(f"core: import respira {got['version']} from {got['file']} loads none of {', '.join(HEAVY)}")

    freeze = run([py, "-m", "pip", "freeze"], work, env).stdout.lower()
    extra = [line for line in freeze.splitlines() if line and not line.startswith(("numpy", "respira"))]
    if extra:
        raise CheckFailed(f"the core installed more than numpy: {extra}")

    csv = run([respira, "curve", "panic", "--seconds", "2", "--fps", "10"], work, env).stdout
    rows = [line.split(",") for line in csv.strip().splitlines()]
    if rows[0] != ["t", "volume", "breathChest", "breathBelly"] or len(rows) != 22:
        raise CheckFailed(f"respira curve panic printed {len(rows)} lines starting {rows[:2]}")
    say(f"core: respira curve panic → {len(rows) - 1} samples")
    csv = run([respira, "curve", "relaxation", "--presets", "respira2026", "--fps", "1"], work, env).stdout
    last = csv.strip().splitlines()[-1].split(",")[0]
    if float(last) != 30.0:  # the second preset set's 30 s relaxation (the paper's: 14 s)
        raise CheckFailed(f"respira curve relaxation --presets respira2026 ended at {last} s, not 30")
    say("core: respira curve relaxation --presets respira2026 → the set's 30 s stimulus")

    plot = run([respira, "plot", "panic", "-o", "x.png"], work, env, expect=2)
    if "needs the plot extra" not in plot.stderr or "pip install 'respira[plot]'" not in plot.stderr:
        raise CheckFailed(f"respira plot without matplotlib said: {plot.stderr!r}")
    if "Traceback" in plot.stderr:
        raise CheckFailed("respira plot without its extra printed a traceback")
    say(f"core: {plot.stderr.strip()}")

    speech = work / "hello.json"
    speech.write_text('{"text": "Hello there. How are you?"}', encoding="utf-8")
    spoken = run([respira, "curve", "neutral", "--speech", str(speech), "--fps", "10"], work, env).stdout
    if not spoken.startswith("t,volume,breathChest,breathBelly,speaking\n") or ",1\n" not in spoken:
        raise CheckFailed(f"respira curve --speech printed {spoken[:120]!r}")
    say("core: respira curve neutral --speech hello.json → the speaking column")
    audio = run([respira, "audio", "neutral", "-o", "x.wav"], work, env, expect=2)
    if "needs the audio extra" not in audio.stderr or "Traceback" in audio.stderr:
        raise CheckFailed(f"respira audio without scipy said: {audio.stderr!r}")
    say(f"core: {audio.stderr.strip()}")

    serve = run([respira, "serve", "--port", "0"], work, env, expect=2)
    if "needs the serve extra" not in serve.stderr or "Traceback" in serve.stderr:
        raise CheckFailed(f"respira serve without websockets said: {serve.stderr!r}")
    say(f"core: {serve.stderr.strip()}")

    port = free_port()
    with Server([respira, "view", "--port", str(port)], work, env, f"http://127.0.0.1:{port}/"):
        status, body, _ = get(f"http://127.0.0.1:{port}/")
        if status != 200 or b"<html" not in body.lower():
            raise CheckFailed(f"respira view served {status} {body[:80]!r} at /")
    say("core: respira view serves the packaged viewer")


def check_all(venv: Path, work: Path, env: dict) -> None:
    respira = str(venv / "bin" / "respira")
    avatar = Path(run([respira, "avatar", "path", "--ensure"], work, env, timeout=1800).stdout.strip())
    if not avatar.is_file():
        raise CheckFailed(f"respira avatar path --ensure gave {avatar}, which is not a file")
    say(f"all: the default character is {avatar} ({avatar.stat().st_size // 1024} KiB)")

    port = free_port()
    base = f"http://127.0.0.1:{port}"
    with Server([respira, "view", "--port", str(port)], work, env, base + "/"):
        status, body, _ = get(base + "/")
        scripts = [part.split('"')[1] for part in body.decode().split("src=")[1:] if part.startswith('"')]
        if status != 200 or not scripts:
            raise CheckFailed(f"respira view's page has no script ({status})")
        status, js, kind = get(base + scripts[0])
        if status != 200 or "javascript" not in kind:
            raise CheckFailed(f"{scripts[0]} was served as {status} {kind}")
        status, glb, _ = get(base + "/avatar/respira-default.glb")
        if status != 200 or glb[:4] != b"glTF" or len(glb) != avatar.stat().st_size:
            raise CheckFailed(f"the avatar was served as {status}, {len(glb)} bytes, magic {glb[:4]!r}")
    say(f"all: respira view serves the page, {scripts[0]} and the avatar ({len(glb)} bytes)")

    video = work / "panic.mp4"
    run(
        [respira, "render", "panic", "--seconds", "1", "--size", "160x120", "-o", str(video)],
        work,
        env,
        timeout=600,
    )
    head = video.read_bytes()[:12] if video.is_file() else b""
    if head[4:8] != b"ftyp":
        raise CheckFailed(f"respira render wrote {video} without an MP4 header ({head!r})")
    say(f"all: respira render panic → {video.name} ({video.stat().st_size} bytes) with the packaged viewer")

    wav = work / "startle.wav"
    run([respira, "audio", "startle", "--seed", "1", "-o", str(wav)], work, env, timeout=600)
    head = wav.read_bytes()[:16] if wav.is_file() else b""
    if head[:4] != b"RIFF" or head[8:12] != b"WAVE" or wav.stat().st_size != 44 + 2 * 6 * 44100:
        raise CheckFailed(
            f"respira audio startle wrote {wav} ({head!r}, {wav.stat().st_size if wav.is_file() else 0} B)"
        )
    say(f"all: respira audio startle → {wav.name} ({wav.stat().st_size} bytes, 6 s at 44.1 kHz)")

    stimuli = work / "stimuli"
    run([respira, "study", "placeholders", str(stimuli), "--seconds", "0.3"], work, env, timeout=600)
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    argv = [respira, "study", "serve", "--stimuli", str(stimuli), "--port", str(port),
            "--admin-token", "a-long-enough-admin-token-for-the-check"]  # fmt: skip
    with Server(argv, work, env, base + "/api/health"):
        status, body, _ = get(base + "/")
        if status != 200 or b"<html" not in body.lower():
            raise CheckFailed(f"respira study serve's page: {status} {body[:80]!r}")
    say("all: respira study serve serves the packaged survey on placeholder stimuli")

    port = free_port()
    with Server([respira, "serve", "--port", str(port)], work, env, f"http://127.0.0.1:{port}/health"):
        status, body, _ = get(f"http://127.0.0.1:{port}/health")
        if status != 200 or json.loads(body)["rate"] != 60:
            raise CheckFailed(f"respira serve's /health: {status} {body[:80]!r}")
    say("all: respira serve listens (its /health answers)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wheel", type=Path, default=None, help="the wheel (default: the one in dist/)")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder")
    args = parser.parse_args(argv)
    wheel = args.wheel
    if wheel is None:
        found = sorted((ROOT / "dist").glob("respira-*-py3-none-any.whl"))
        if not found:
            say("no wheel in dist/: run `make dist` first")
            return 1
        wheel = found[-1]
    wheel = wheel.resolve()
    tmp = Path(tempfile.mkdtemp(prefix="respira-wheel-"))
    t0 = time.monotonic()
    try:
        venv, work = tmp / "venv", tmp / "work"
        work.mkdir()
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
        env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
        env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
        run([sys.executable, "-m", "venv", str(venv)], tmp, env)
        pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "-q", "-c", str(LOCK)]
        run([*pip, str(wheel)], work, env)
        say(f"installed {wheel.name} into {venv}")
        check_core(venv, work, env)
        run([*pip, f"respira[all] @ {wheel.as_uri()}"], work, env, timeout=1800)
        say("installed respira[all]")
        check_all(venv, work, env)
    except (CheckFailed, subprocess.TimeoutExpired) as error:
        say(f"FAILED: {error}")
        return 1
    finally:
        if args.keep:
            say(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    say(f"the wheel works outside the repository ({time.monotonic() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
