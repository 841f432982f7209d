"""Capturing frames from the viewer's render mode (``/?mode=render``).

The page exposes ``window.respiraRender`` (docs/render-mode.md): ``ready``, ``stage(options)``
→ ``{duration, eventTime, frames}``, ``seek(t)``, ``frame(options)``. The whole frame loop runs
in the page, in one ``page.evaluate``: for i = first … first+count−1 it seeks to t = i/fps and
asks for the frame as yuv420p bytes (``frame({read: "yuv420p"})``: converted in a shader, 1.5
bytes a pixel) and POSTs them to the render server's frame sink, keeping a few requests in
flight. No per-frame round trip through the DevTools protocol, no PNG or base64: the bytes go
over a local HTTP connection straight into ffmpeg's stdin. Time comes only from ``seek`` (never
the wall clock), so the same inputs give the same frames.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from .browser import page_errors, raise_page_error
from .errors import PageError, RenderError
from .server import FrameSink, RenderServer

READY_TIMEOUT_MS = 180_000  # the viewer loads the avatar (and compiles its shaders) first
IN_FLIGHT = 3  # frame POSTs the page keeps open at once
POLL = 0.25  # seconds between looks at the page while a capture runs
STALL_TIMEOUT = 120.0  # seconds without a new frame before a capture is given up

OPEN_JS = """
async () => {
  const R = window.respiraRender;
  if (!R || typeof R.stage !== "function") {
    throw new Error("window.respiraRender is missing: this page has no render mode");
  }
  await R.ready;
  return true;
}
"""

STAGE_JS = """
async (options) => {
  const info = await window.respiraRender.stage(options);
  const canvases = [...document.querySelectorAll("canvas")];
  if (!canvases.length) throw new Error("the render page has no canvas");
  const canvas = canvases.reduce((a, b) => (b.width * b.height > a.width * a.height ? b : a));
  return { duration: info.duration, eventTime: info.eventTime ?? null, frames: info.frames,
           width: canvas.width, height: canvas.height, chestRegion: info.chestRegion ?? null,
           presets: info.presets ?? null };
}
"""

LOOP_JS = """
({ job, url, first, count, fps, inFlight, bytes }) => {
  const R = window.respiraRender;
  const state = { done: false, error: null, drawn: 0 };
  (window.__respiraJobs = window.__respiraJobs || {})[job] = state;
  (async () => {
    let failure = null;
    const pending = [];
    for (let i = first; i < first + count && !failure; i++) {
      await R.seek(i / fps);
      const px = await R.frame({ read: "yuv420p" });
      if (!(px instanceof Uint8Array) || px.length !== bytes) {
        throw new Error(`frame ${i}: the page gave ${px && px.length} bytes, ` +
                        `not the ${bytes} of a yuv420p frame`);
      }
      state.drawn = i - first + 1;
      // a Blob body goes to the network service in one piece (a typed array is streamed
      // slowly); without a content type it is a "simple" request (no CORS preflight)
      const sent = fetch(url + (i - first), { method: "POST", body: new Blob([px]) })
        .then(async (r) => { if (!r.ok) throw new Error(`frame ${i}: ${await r.text()}`); })
        .catch((e) => { failure = failure || e; });
      pending.push(sent);
      if (pending.length >= inFlight) await pending.shift();
    }
    await Promise.all(pending);
    if (failure) throw failure;
  })().then(() => { state.done = true; },
            (e) => { state.error = String((e && e.message) || e); state.done = true; });
  return true;
}
"""

JOB_JS = """
(job) => { const s = (window.__respiraJobs || {})[job];
           if (!s) return null;
           return { done: s.done, error: s.error, drawn: s.drawn }; }
"""


def chest_region(value: object) -> tuple[float, float, float, float] | None:
    """The page's chest region, checked: four finite fractions, left < right, top < bottom."""
    if value is None:
        return None
    if not isinstance(value, list) or len(value) != 4:
        raise PageError(f"the viewer gave a chest region that is not four numbers: {value!r}")
    try:
        x0, y0, x1, y1 = (float(v) for v in value)
    except (TypeError, ValueError):
        raise PageError(f"the viewer gave a chest region that is not four numbers: {value!r}") from None
    if not (0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1):
        raise PageError(f"the viewer gave a chest region outside the picture: {value!r}")
    return (x0, y0, x1, y1)


def frame_bytes(width: int, height: int) -> int:
    """Bytes of one yuv420p frame."""
    return width * height * 3 // 2


@dataclass(frozen=True)
class Staged:
    """What the page staged: the stimulus's length (s), its event time, its frame count, the
    canvas's size, the chest region (left, top, right, bottom as fractions of the canvas,
    from the skeleton; ``None`` when the character has no neck or upper arms), and the preset
    set it staged (``None`` from a page that does not say)."""

    duration: float
    event_time: float | None
    frames: int
    width: int
    height: int
    chest_region: tuple[float, float, float, float] | None = None
    presets: str | None = None


class RenderPage:
    """One browser page showing the viewer's render mode, reused for many stimuli."""

    def __init__(self, browser, server: RenderServer, width: int, height: int):
        self.server = server
        self.page = browser.new_page(width, height)
        self.errors = page_errors(self.page)
        self.size = (width, height)
        url = f"{server.url}/?mode=render"
        try:
            response = self.page.goto(url, wait_until="load", timeout=READY_TIMEOUT_MS)
        except Exception as error:  # noqa: BLE001 - Playwright's errors become PageErrors
            raise_page_error(f"opening {url}", error, self.errors)
        if response is not None and not response.ok:
            raise PageError(f"opening {url}: HTTP {response.status}")
        self.page.set_default_timeout(READY_TIMEOUT_MS)
        try:
            self.page.wait_for_function("window.respiraRender !== undefined", timeout=15_000)
        except Exception:  # noqa: BLE001 - reported by OPEN_JS below, with the page's own error
            pass
        try:
            self.page.evaluate(OPEN_JS)
        except Exception as error:  # noqa: BLE001
            raise_page_error("the viewer's render mode did not become ready", error, self.errors)

    def resize(self, width: int, height: int) -> None:
        if (width, height) != self.size:
            self.page.set_viewport_size({"width": width, "height": height})
            self.size = (width, height)

    def stage(self, options: dict) -> Staged:
        self.resize(int(options["width"]), int(options["height"]))
        try:
            info = self.page.evaluate(STAGE_JS, options)
        except Exception as error:  # noqa: BLE001
            label = f"{options.get('state')} ({options.get('condition')})"
            raise_page_error(f"staging {label}", error, self.errors)
        event = None if info["eventTime"] is None else float(info["eventTime"])
        staged = Staged(
            float(info["duration"]),
            event,
            int(info["frames"]),
            int(info["width"]),
            int(info["height"]),
            chest_region(info.get("chestRegion")),
            info.get("presets") if isinstance(info.get("presets"), str) else None,
        )
        if (staged.width, staged.height) != (options["width"], options["height"]):
            raise PageError(
                f"the viewer's canvas is {staged.width}x{staged.height}, "
                f"not the {options['width']}x{options['height']} asked for"
            )
        if staged.frames < 1:
            raise PageError(f"the viewer staged {staged.frames} frames")
        return staged

    def start(
        self,
        staged: Staged,
        fps: float,
        consume: Callable[[int, bytes], None],
        first: int = 0,
        count: int | None = None,
    ) -> Capture:
        """Start rendering frames ``first … first+count−1`` (in the page, without waiting); each
        frame is handed to ``consume(i, yuv420p_bytes)`` in order, from a server thread."""
        if count is None:
            count = staged.frames - first
        if not 0 <= first < first + count <= staged.frames:
            raise RenderError(f"frames {first}…{first + count - 1} are outside the {staged.frames} staged")
        size = frame_bytes(staged.width, staged.height)
        sink = FrameSink(count, size, lambda i, data: consume(first + i, data))
        url = self.server.open_sink(sink)  # the sink counts from 0, the page from `first`
        try:
            self.page.evaluate(
                LOOP_JS,
                {
                    "job": sink.token,
                    "url": url,
                    "first": first,
                    "count": count,
                    "fps": fps,
                    "inFlight": IN_FLIGHT,
                    "bytes": size,
                },
            )
        except Exception as error:  # noqa: BLE001
            self.server.close_sink(sink)
            raise_page_error("starting the capture", error, self.errors)
        return Capture(self, sink, count)

    def capture(
        self,
        staged: Staged,
        fps: float,
        consume: Callable[[int, bytes], None],
        first: int = 0,
        count: int | None = None,
    ) -> int:
        """:meth:`start`, then wait until every frame has been consumed."""
        return self.start(staged, fps, consume, first, count).wait()

    def close(self) -> None:
        try:
            self.page.close()
        except Exception:  # noqa: BLE001
            pass


class Capture:
    """A capture running in a page. :meth:`poll` (without blocking long) or :meth:`wait` until
    all its frames have been consumed; several captures in several pages may run at once."""

    def __init__(self, page: RenderPage, sink: FrameSink, count: int):
        self.page = page
        self.sink = sink
        self.count = count
        self.finished = False
        self._last: tuple[int, int] = (-1, -1)
        self._last_change = time.monotonic()

    def poll(self, timeout: float = 0.0, stall_timeout: float = STALL_TIMEOUT) -> bool:
        """True once every frame has arrived; raises the capture's error, if any."""
        if self.finished:
            return True
        sink, page = self.sink, self.page
        try:
            complete = sink.done.wait(timeout)
            if sink.error is not None:
                raise _unwrap(sink.error)
            try:
                job = page.page.evaluate(JOB_JS, sink.token)
            except Exception as error:  # noqa: BLE001
                raise_page_error("capturing frames", error, page.errors)
            if job is None:
                raise PageError("capturing frames: the page lost its capture (was it reloaded?)")
            if job["error"]:
                if sink.error is not None:
                    raise _unwrap(sink.error)
                raise PageError(
                    f"capturing frames: {job['error']}" + (f" ({page.errors[0]})" if page.errors else "")
                )
            complete = complete or sink.done.is_set()  # the last frame may have come meanwhile
            if complete and job["done"]:
                self.finished = True
                page.server.close_sink(sink)
                return True
            if job["done"] and not complete:
                raise PageError(f"capturing frames: {sink.next} of {self.count} frames arrived")
            progress = (sink.next, int(job["drawn"]))
            now = time.monotonic()
            if progress != self._last:
                self._last, self._last_change = progress, now
            elif now - self._last_change > stall_timeout:
                raise PageError(
                    f"capturing frames: no progress for {stall_timeout:.0f} s "
                    f"(at frame {sink.next} of {self.count})"
                )
            return False
        except BaseException:
            sink.fail(RenderError("capture abandoned"))
            page.server.close_sink(sink)
            raise

    def wait(self, stall_timeout: float = STALL_TIMEOUT) -> int:
        while not self.poll(POLL, stall_timeout):
            pass
        return self.count


def _unwrap(error: BaseException) -> BaseException:
    return error if isinstance(error, RenderError) else RenderError(f"capturing frames: {error}")


class Progress:
    """Frames per second and an ETA for a progress line (thread-safe counter)."""

    def __init__(self, total: int, report: Callable[[int, int, float], None] | None, every: float = 0.25):
        self.total = total
        self.done = 0
        self.report = report
        self.every = every
        self.t0 = time.perf_counter()
        self._last = 0.0
        self._lock = threading.Lock()

    def step(self, n: int = 1) -> None:
        with self._lock:
            self.done += n
            now = time.perf_counter()
            if self.report and (now - self._last >= self.every or self.done >= self.total):
                self._last = now
                self.report(self.done, self.total, now - self.t0)
