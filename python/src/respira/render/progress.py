"""Progress of a render on stderr: a line rewritten in place on a terminal, a line per video
otherwise."""

from __future__ import annotations

import sys
import time

from . import render as R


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

    def __call__(self, event: R.RenderEvent) -> None:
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
            line = (
                f"wrote {event.result.path} ({event.result.frames} frames, {event.result.fps:.1f} frames/s)"
            )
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
