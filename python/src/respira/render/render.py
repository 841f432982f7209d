"""Rendering stimuli: the viewer's render mode → raw frames → H.264 MP4.

    from respira.render.render import Job, RenderSession
    with RenderSession() as r:
        r.render([Job("panic", "expressive", Path("out/panic_expressive.mp4"))])

A :class:`RenderSession` owns one render server (the viewer's build, the avatar and the frame sink
on 127.0.0.1) and headless Chromiums; it renders a list of :class:`Job` s in one or more
browsers at once (``workers``). Each video is encoded while it renders and appears under its
final name only when it is complete (:mod:`.encode`). Everything is checked before the
browser starts: the state, the condition, the size, the frame rate, the output path and the
free disk space.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import time
import zlib
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..errors import UnknownNameError
from ..library import CONDITIONS, DEFAULT_PRESETS, STATES, check_presets, state
from .browser import Browser, check_gl
from .capture import Capture, Progress, RenderPage, Staged
from .encode import Encoder, check_space, estimate_bytes, prepare_output
from .errors import PageError, RenderError
from .server import RenderServer

DEFAULT_SIZE = (960, 720)
DEFAULT_FPS = 30
MIN_SIDE = 16
MAX_SIDE = 3840
MAX_PIXELS = 3840 * 2160
MAX_FPS = 120


# ----- checked inputs --------------------------------------------------------------------
def frame_count(seconds: float, fps: float) -> int:
    """Frames of ``seconds`` at ``fps``, rounded half up as the page's ``Math.round`` does
    (Python's ``round`` would give 62 for 5 s at 12.5 frames/s, the page 63)."""
    return math.floor(seconds * fps + 0.5)


def parse_size(text: str | Sequence[int]) -> tuple[int, int]:
    """``"WxH"`` (or a pair) as even integers in [16, 3840] with at most 3840·2160 pixels."""
    if isinstance(text, str):
        m = re.fullmatch(r"\s*(\d{1,6})\s*[xX×]\s*(\d{1,6})\s*", text)
        if not m:
            raise RenderError(f"size: {text!r} is not WIDTHxHEIGHT (e.g. 640x480)")
        w, h = int(m.group(1)), int(m.group(2))
    else:
        try:
            w, h = (int(x) for x in text)
        except (TypeError, ValueError):
            raise RenderError(f"size: {text!r} is not a (width, height) pair") from None
    label = f"{w}x{h}"
    for name, v in (("width", w), ("height", h)):
        if not MIN_SIDE <= v <= MAX_SIDE:
            raise RenderError(f"size: {label}: the {name} {v} is outside {MIN_SIDE}…{MAX_SIDE} pixels")
        if v % 2:
            raise RenderError(f"size: {label}: the {name} {v} is odd (H.264 in yuv420p needs even sides)")
    if w * h > MAX_PIXELS:
        raise RenderError(f"size: {label}: more than {MAX_PIXELS} pixels (3840x2160)")
    return w, h


def idle_seed(name: str, seed: int) -> int:
    """The idle motion's seed in the page for state ``name``: CRC-32 of ``"<name>:<seed>"``.

    Control and expressive of a state get the same one, so they differ only in the breathing
    (what ``verify`` measures from their difference); different states get different ones, so
    no two stimuli are the same video (panic's control and fear's show the same face and the
    same neutral breathing for the same 6 s) and the participant does not see the same idle
    movements 28 times.
    """
    return zlib.crc32(f"{name}:{seed}".encode())


def check_fps(fps: object) -> float:
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not math.isfinite(fps):
        raise RenderError(f"fps: {fps!r} is not a number")
    if not 1 <= fps <= MAX_FPS:
        raise RenderError(f"fps: {fps:g} is outside 1…{MAX_FPS} frames per second")
    return float(fps)


def check_state(name: str) -> str:
    if name not in STATES:
        raise UnknownNameError(
            f"state: {name!r} is not one of the 14 states of the study: " + ", ".join(STATES)
        )
    return name


def check_condition(condition: str) -> str:
    if condition not in CONDITIONS:
        raise RenderError(f"condition: {condition!r} is not control or expressive")
    return condition


@dataclass(frozen=True)
class Job:
    """One video: ``state`` in ``condition`` to ``path`` at ``size`` and ``fps``.

    seconds: render only the first ``seconds`` of the stimulus (default: all of it, the
    study's length). seed: the seed of the idle motion; each state's two videos share theirs
    (:func:`idle_seed`), other states' differ. idle: idle motion on. presets: the preset set
    whose pattern and stimulus the page stages (:data:`respira.library.PRESET_SETS`).
    """

    state: str
    condition: str
    path: Path
    size: tuple[int, int] = DEFAULT_SIZE
    fps: float = DEFAULT_FPS
    seconds: float | None = None
    seed: int = 0
    idle: bool = True
    presets: str = DEFAULT_PRESETS

    def checked(self) -> Job:
        check_state(self.state)
        check_condition(self.condition)
        try:
            check_presets(self.presets)
        except UnknownNameError as error:
            raise RenderError(str(error)) from None
        size = parse_size(self.size)
        fps = check_fps(self.fps)
        duration = state(self.state, self.presets).duration
        seconds = self.seconds
        if seconds is not None:
            if (
                isinstance(seconds, bool)
                or not isinstance(seconds, (int, float))
                or not math.isfinite(seconds)
            ):
                raise RenderError(f"seconds: {seconds!r} is not a number")
            if not 0 < seconds <= duration:
                raise RenderError(
                    f"seconds: {seconds:g} is outside (0, {duration:g}], the length of the {self.state} video"
                )
            if frame_count(seconds, fps) < 1:
                raise RenderError(f"seconds: {seconds:g} s at {fps:g} frames/s is not a single frame")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**32:
            raise RenderError(f"seed: {self.seed!r} is not an integer in 0…2^32−1")
        return replace(
            self,
            path=prepare_output(self.path),
            size=size,
            fps=fps,
            seconds=None if seconds is None else float(seconds),
        )

    @property
    def label(self) -> str:
        return f"{self.state} {self.condition}"

    @property
    def duration(self) -> float:
        """Seconds of video this job makes."""
        return self.seconds if self.seconds is not None else state(self.state, self.presets).duration

    @property
    def frames(self) -> int:
        return frame_count(self.duration, self.fps)

    def stage_options(self) -> dict:
        w, h = self.size
        return {
            "state": self.state,
            "condition": self.condition,
            "width": w,
            "height": h,
            "fps": self.fps,
            "seed": idle_seed(self.state, self.seed),
            "idle": self.idle,
            **({} if self.presets == DEFAULT_PRESETS else {"presets": self.presets}),
        }


@dataclass
class Rendered:
    """A finished video: its job, frame count, seconds of render time, a BLAKE2 digest of its
    raw frames (equal digests: identical frames), and the chest region the page gave
    (:attr:`Staged.chest_region <respira.render.capture.Staged>`)."""

    job: Job
    path: Path
    frames: int
    elapsed: float
    frames_digest: str
    chest_region: tuple[float, float, float, float] | None = None

    @property
    def fps(self) -> float:
        return self.frames / self.elapsed if self.elapsed > 0 else math.inf


@dataclass
class RenderEvent:
    """A progress report: ``kind`` is ``start``, ``frames`` or ``done``."""

    kind: str
    job: Job
    done: int = 0
    total: int = 0
    elapsed: float = 0.0
    result: Rendered | None = None


ProgressFn = Callable[[RenderEvent], None]


def check_disk(jobs: Sequence[Job]) -> None:
    """Free space for every job's video (grouped by folder), before anything starts."""
    need: dict[Path, int] = {}
    for job in jobs:
        w, h = job.size
        folder = job.path.resolve().parent
        need[folder] = need.get(folder, 0) + estimate_bytes(w, h, job.duration)
    for folder, n in need.items():
        check_space(folder, n)


@dataclass
class _Running:
    job: Job
    page: RenderPage
    encoder: Encoder
    capture: Capture
    progress: Progress
    digest: hashlib.blake2b = field(default_factory=lambda: hashlib.blake2b(digest_size=16))
    chest_region: tuple[float, float, float, float] | None = None
    t0: float = field(default_factory=time.perf_counter)


class RenderSession:
    """The server and the browsers of a render session (use as a context manager).

    Each worker (:meth:`render`'s ``workers``) renders in a page of its own browser: a browser's
    WebGL runs in its one GPU process, whose command stream is a single thread, so two pages
    of one browser wait for each other while two browsers overlap (measured at 640×480 on 2
    cores: 26 frames/s with two pages of one browser, 39 with two browsers). The first browser
    starts with the renderer (a missing or wrong browser fails at once), the others when first
    needed.
    """

    def __init__(
        self,
        chromium: str | os.PathLike | None = None,
        dist: str | os.PathLike | None = None,
        gl: str | None = None,
        model: str | os.PathLike | None = None,
    ):
        self._chromium = chromium
        self._gl = check_gl(gl)
        self.model = None if model is None else check_model(model)
        self.server = RenderServer(dist, self.model)  # ViewerNotFound before the browser starts
        try:
            self.browsers: list[Browser] = [Browser.launch(chromium, self._gl)]
        except BaseException:
            self.server.close()
            raise
        self._pages: list[RenderPage] = []

    @property
    def browser(self) -> Browser:
        """The first browser (its version and WebGL renderer are those of all)."""
        return self.browsers[0]

    def close(self) -> None:
        for page in self._pages:
            page.close()
        for browser in self.browsers:
            browser.close()
        self.server.close()

    def __enter__(self) -> RenderSession:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _page(self, index: int, size: tuple[int, int]) -> RenderPage:
        """Worker ``index``'s page, in browser ``index`` (launched when first needed)."""
        while len(self._pages) <= index:
            k = len(self._pages)
            if k >= len(self.browsers):
                self.browsers.append(Browser.launch(self._chromium, self._gl))
            self._pages.append(RenderPage(self.browsers[k], self.server, *size))
        return self._pages[index]

    def render(
        self,
        jobs: Sequence[Job],
        *,
        workers: int = 1,
        progress: ProgressFn | None = None,
        encoder_threads: int = 0,
    ) -> list[Rendered]:
        """Render ``jobs`` in ``workers`` browsers at once; results in the order of ``jobs``.

        The first failure stops everything: the videos under way are discarded (their
        ``.partial`` files removed), those already finished are kept.
        """
        jobs = [job.checked() for job in jobs]
        check_disk(jobs)
        workers = max(1, min(int(workers), len(jobs)))
        queue = deque(enumerate(jobs))
        results: dict[int, Rendered] = {}
        running: dict[int, tuple[int, _Running]] = {}  # worker → (job index, run)
        try:
            while queue or running:
                for w in range(workers):
                    if w not in running and queue:
                        i, job = queue.popleft()
                        running[w] = (i, self._start(w, job, progress, encoder_threads))
                for w, (i, run) in list(running.items()):
                    if run.capture.poll():
                        results[i] = self._finish(run, progress)
                        del running[w]
                if running:
                    next(iter(running.values()))[1].capture.sink.done.wait(0.05)
        except BaseException:
            for _, run in running.values():
                run.encoder.abort()
                run.capture.sink.fail(RenderError("the render was abandoned"))
                self.server.close_sink(run.capture.sink)
            # their frame loops may still be running in the pages: a later render starts afresh
            for page in self._pages:
                page.close()
            self._pages.clear()
            raise
        return [results[i] for i in range(len(jobs))]

    def _start(self, worker: int, job: Job, progress: ProgressFn | None, threads: int) -> _Running:
        page = self._page(worker, job.size)
        staged = page.stage(job.stage_options())
        _check_staged(job, staged)
        count = job.frames
        if progress:
            progress(RenderEvent("start", job, 0, count))
        report = None
        if progress:

            def report(done: int, total: int, elapsed: float) -> None:
                progress(RenderEvent("frames", job, done, total, elapsed))

        prog = Progress(count, report)
        encoder = Encoder(job.path, *job.size, job.fps, pix_fmt="yuv420p", threads=threads).start()
        digest = hashlib.blake2b(digest_size=16)

        def consume(i: int, data: bytes) -> None:
            digest.update(data)
            encoder.write(data)
            prog.step()

        try:
            capture = page.start(staged, job.fps, consume, 0, count)
        except BaseException:
            encoder.abort()
            raise
        return _Running(job, page, encoder, capture, prog, digest, staged.chest_region)

    def _finish(self, run: _Running, progress: ProgressFn | None) -> Rendered:
        path = run.encoder.finish()
        result = Rendered(
            run.job,
            path,
            run.capture.count,
            time.perf_counter() - run.t0,
            run.digest.hexdigest(),
            run.chest_region,
        )
        if progress:
            progress(RenderEvent("done", run.job, result.frames, result.frames, result.elapsed, result))
        return result


def _check_staged(job: Job, staged: Staged) -> None:
    """The viewer must stage the study's stimulus of the job's preset set: the set, the
    stimulus's length, event time and frame count."""
    stim = state(job.state, job.presets)
    source = "spec/study.json" if job.presets == DEFAULT_PRESETS else f"the {job.presets} presets"
    if (staged.presets or DEFAULT_PRESETS) != job.presets:
        raise PageError(f"the viewer staged {job.label} of the {staged.presets} presets, not {job.presets}")
    if abs(staged.duration - stim.duration) > 1e-6:
        raise PageError(
            f"the viewer staged {job.label} as {staged.duration:g} s, but {source} says {stim.duration:g} s"
        )
    want_event = stim.event_time
    if (want_event is None) != (staged.event_time is None) or (
        want_event is not None and abs(staged.event_time - want_event) > 1e-6
    ):
        raise PageError(
            f"the viewer staged {job.label} with its event at {staged.event_time}, "
            f"but {source} says {want_event}"
        )
    expected = frame_count(stim.duration, job.fps)
    if staged.frames != expected:
        raise PageError(
            f"the viewer staged {staged.frames} frames for {job.label}, expected "
            f"{expected} ({stim.duration:g} s at {job.fps:g} frames/s)"
        )


def check_model(path: str | os.PathLike) -> Path:
    """A character to stage instead of the default: one binary glTF file (``.glb`` or ``.vrm``)
    with breathing targets (``respira avatar add-breathing`` adds them; the page refuses a model
    without). A ``.gltf`` with separate buffers and images cannot be served as one file."""
    p = Path(path)
    if p.suffix.lower() not in (".glb", ".vrm"):
        raise RenderError(
            f"--model {p}: not a .glb or .vrm file (a .gltf with separate files: pack it into one .glb)"
        )
    try:
        with p.open("rb") as f:
            magic = f.read(4)
    except OSError as error:
        raise RenderError(f"--model {p}: cannot be read ({error.strerror or error})") from None
    if magic != b"glTF":
        raise RenderError(f"--model {p}: not a binary glTF file (it does not start with 'glTF')")
    return p.resolve()


def render_one(
    job: Job,
    *,
    chromium: str | os.PathLike | None = None,
    dist: str | os.PathLike | None = None,
    gl: str | None = None,
    progress: ProgressFn | None = None,
    model: str | os.PathLike | None = None,
) -> Rendered:
    """Check ``job``, start a renderer, render it, stop. model: stage this character
    (:func:`check_model`) instead of the default one."""
    job = job.checked()
    check_disk([job])
    with RenderSession(chromium, dist, gl, model) as r:
        return r.render([job], progress=progress)[0]
