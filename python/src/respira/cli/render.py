"""The renderer's commands (``respira render``, ``respira study render|verify``).

    respira render STATE [--condition control|expressive] [-o FILE.mp4] [--size WxH] [--fps N]
                         [--seconds S] [--seed N] [--no-idle] [--chromium PATH] [--gl NAME]
    respira study render [--out DIR] [--size WxH] [--fps N] [--workers N] [--states a,b,…]
                         [--seconds S] [--seed N] [--no-idle] [--no-extras] [--chromium PATH]
                         [--gl llvmpipe|swiftshader]
    respira study verify DIR [--allow-short] [--states a,b,…] [--plots DIR] [--json]

:func:`main` takes the arguments after ``respira`` (``["render", "panic", …]`` or
``["study", "render", …]``) and returns the exit code: 0 done (for verify: every video shows
what its pattern says), 1 verify found a video that does not, 2 bad input or a failure (the
message on stderr as ``respira: …``, never a traceback), 130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from ..errors import RespiraError
from . import render as R
from .browser import GL
from .errors import RenderError

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
DEFAULT_SIZE = "x".join(map(str, R.DEFAULT_SIZE))


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # exit code 2 with "respira: …", like every other error
        raise RenderError(f"{self.prog}: {message}")


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--size", default=DEFAULT_SIZE,
                   help=f"WIDTHxHEIGHT in pixels, even (default {DEFAULT_SIZE})")
    p.add_argument("--fps", type=float, default=R.DEFAULT_FPS, help="frames per second (default 30)")
    p.add_argument("--seconds", type=float, default=None,
                   help="render only the first S seconds (default: the study's whole length)")
    p.add_argument("--seed", type=int, default=0, help="seed of the idle motion (default 0)")
    p.add_argument("--no-idle", dest="idle", action="store_false",
                   help="no idle motion (not as in the study)")
    p.add_argument("--chromium", default=None,
                   help="the Chromium executable (default: $RESPIRA_CHROMIUM, /usr/bin/chromium, …)")
    p.add_argument("--gl", default=None, choices=tuple(GL),
                   help="the CPU rasteriser of WebGL (default: $RESPIRA_GL, else llvmpipe)")


def parser() -> argparse.ArgumentParser:
    top = _Parser(prog="respira", add_help=True)
    sub = top.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("render", help="render one stimulus to an H.264 MP4")
    r.add_argument("state", help="one of the 14 states of the study")
    r.add_argument("--condition", default="expressive", help="control or expressive (default expressive)")
    r.add_argument("-o", "--output", type=Path, default=None,
                   help="the .mp4 to write (default out/stimuli/<state>_<condition>.mp4)")
    _common(r)
    study = sub.add_parser("study", help="the study's stimuli")
    ss = study.add_subparsers(dest="action", required=True, parser_class=_Parser)
    sr = ss.add_parser("render", help="render all 28 stimuli, side-by-side pairs, contact sheet, plots")
    sr.add_argument("--out", type=Path, default=Path("out/stimuli"), help="folder (default out/stimuli)")
    sr.add_argument("--workers", type=int, default=2,
                    help="browsers rendering at once (default 2; each about 0.6 GB)")
    sr.add_argument("--states", default=None, help="only these states (comma-separated)")
    sr.add_argument("--no-extras", dest="extras", action="store_false",
                    help="only the 28 videos (no pairs, contact sheet or plots)")
    _common(sr)
    sv = ss.add_parser("verify", help="measure every video from its pixels and check it against its pattern")
    sv.add_argument("folder", type=Path, help="the folder of <state>_<condition>.mp4 videos")
    sv.add_argument("--allow-short", action="store_true",
                    help="accept videos shorter than the study's length")
    sv.add_argument("--states", default=None, help="only these states (comma-separated)")
    sv.add_argument("--plots", type=Path, default=None, help="write the measured signals as PNGs here")
    sv.add_argument("--json", action="store_true", help="print the results as JSON")
    return top


class ProgressLine:
    """Progress on stderr: a line rewritten in place on a terminal, a line per video otherwise."""

    def __init__(self, stream=None, total_frames: int | None = None):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.total = total_frames
        self.done_frames = 0
        self.current: dict[str, tuple[int, int]] = {}
        self.t0 = time.perf_counter()
        self.videos = 0

    def __call__(self, event: R.Event) -> None:
        key = event.job.label
        if event.kind == "start":
            self.current[key] = (0, event.total)
            if not self.tty:
                self._print(f"rendering {event.job.path.name} ({event.total} frames)")
        elif event.kind == "frames":
            self.current[key] = (event.done, event.total)
        elif event.kind == "done":
            self.current.pop(key, None)
            self.done_frames += event.result.frames
            self.videos += 1
            line = (f"wrote {event.result.path} ({event.result.frames} frames, "
                    f"{event.result.fps:.1f} frames/s)")
            if self.tty:
                self.stream.write("\r\x1b[K")
            self._print(line)
        if self.tty:
            self._status()

    def _status(self) -> None:
        running = sum(d for d, _ in self.current.values())
        done = self.done_frames + running
        elapsed = time.perf_counter() - self.t0
        rate = done / elapsed if elapsed > 0 else 0.0
        parts = [f"{k} {d}/{t}" for k, (d, t) in self.current.items()]
        total = f"/{self.total}" if self.total else ""
        eta = ""
        if self.total and rate > 0:
            eta = f", {max(0.0, (self.total - done) / rate):.0f} s left"
        self.stream.write(f"\r\x1b[K{done}{total} frames, {rate:.1f} frames/s{eta}  " + "  ".join(parts))
        self.stream.flush()

    def _print(self, line: str) -> None:
        self.stream.write(line + "\n")
        self.stream.flush()

    def note(self, line: str) -> None:
        if self.tty:
            self.stream.write("\r\x1b[K")
        self._print(line)

    def finish(self) -> None:
        if self.tty:
            self.stream.write("\r\x1b[K")
            self.stream.flush()


def _states(text: str | None) -> list[str] | None:
    if not text:
        return None
    names = [x.strip() for x in text.split(",") if x.strip()]
    for n in names:
        R.check_state(n)
    return names


def _render(args) -> int:
    job = R.Job(args.state, args.condition,
                args.output or Path("out/stimuli") / f"{args.state}_{args.condition}.mp4",
                R.parse_size(args.size), args.fps, args.seconds, args.seed, args.idle)
    job = job.checked()
    progress = ProgressLine(total_frames=job.frames)
    try:
        R.render_one(job, chromium=args.chromium, gl=args.gl, progress=progress)
    finally:
        progress.finish()
    return EXIT_OK


def _study_render(args) -> int:
    from .study import render_study, study_jobs

    size = R.parse_size(args.size)
    states = _states(args.states)
    if args.workers < 1 or args.workers > 8:
        raise RenderError(f"workers: {args.workers} is outside 1…8")
    jobs = [j.checked() for j in study_jobs(args.out, size=size, fps=args.fps, states=states,
                                            seconds=args.seconds, seed=args.seed, idle=args.idle)]
    progress = ProgressLine(total_frames=sum(j.frames for j in jobs))
    try:
        result = render_study(args.out, size=size, fps=args.fps, states=states, seconds=args.seconds,
                              seed=args.seed, idle=args.idle, workers=args.workers, chromium=args.chromium,
                              gl=args.gl,
                              extras=args.extras, progress=progress, note=progress.note)
    finally:
        progress.finish()
    seconds = sum(v.job.duration for v in result.videos)
    print(f"respira: {len(result.videos)} videos ({seconds:g} s of video, {result.frames} frames at "
          f"{size[0]}x{size[1]}) in {result.elapsed:.1f} s → {result.folder}"
          + ("; pairs/, contact-sheet.png, plots/" if args.extras else ""), file=sys.stderr)
    return EXIT_OK


def _study_verify(args) -> int:
    from . import verify

    states = _states(args.states)
    results = verify.verify_folder(args.folder, allow_short=args.allow_short, states=states,
                                   progress=lambda name: print(f"measuring {name}…", file=sys.stderr))
    if args.plots:
        verify.plot_results(results, args.plots)
    print(verify.to_json(results) if args.json else verify.table(results))
    return EXIT_OK if all(r.ok for r in results) else EXIT_FAILED


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser().parse_args(argv)
        if args.command == "render":
            return _render(args)
        if args.action == "render":
            return _study_render(args)
        return _study_verify(args)
    except KeyboardInterrupt:
        print("respira: interrupted (unfinished videos were removed)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except RespiraError as error:
        print(f"respira: {error}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as error:
        where = f" {error.filename}" if getattr(error, "filename", None) else ""
        print(f"respira:{where} {error.strerror or error}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
