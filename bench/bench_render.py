"""Rendering benchmark: frames per second of the whole pipeline (the viewer's render mode in
headless Chromium with CPU-rasterised WebGL → yuv420p frames → libx264 MP4), each row against a
baseline measured in the same run.

Rows, for 640×480 and for the default size (960×720), WebGL on llvmpipe (the default):

- **pipeline, real viewer**: ``RenderSession.render`` of 4 s of panic, control and expressive (the
  default avatar, idle motion, the study's staging), 1 browser and 2 at once (``study
  render`` uses 2); everything a ``respira study render`` does per frame: seek, deform, draw,
  FXAA, convert to yuv420p, read, send, encode.
- **drawing only, real viewer**: the same frames drawn, converted and read in the page
  (``seek`` + ``frame({read: "yuv420p"})``), nothing sent or encoded: what the viewer's scene
  costs in the CPU rasteriser — the bound on the pipeline.
- **pipeline on SwiftShader** (640×480, 2 browsers): Chromium's own rasteriser (``--gl swiftshader``).
- **pipeline, trivial page** (baseline): the stand-in page of the tests (one full-screen
  triangle), the same capture and encoding: what the pipeline itself costs per frame.

Target: faster than real time, ≥ 30 frames/s at 640×480 on 2 cores, so that the study's 28
videos (216 s, 6480 frames at 30 frames/s) render in under 4 minutes; the table gives the time
the study would take at each measured rate.

Usage: ``python bench/bench_render.py [--frames N]`` (needs Debian's chromium, Mesa's EGL and
the built viewer, ``npm run build -w viewer``). About 3 minutes.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "python" / "tests" / "render"))

from render_helpers import VIEWER_DIST, make_standin  # noqa: E402

from respira.render.capture import RenderPage  # noqa: E402
from respira.render.render import DEFAULT_SIZE, Job, RenderSession  # noqa: E402

STUDY_FRAMES = 6480  # 216 s at 30 frames/s
TARGET = 30.0
DRAW_JS = """
async ({ n, fps }) => {
  const R = window.respiraRender;
  const t0 = performance.now();
  for (let i = 0; i < n; i++) {
    await R.seek(i / fps);
    await R.frame({ read: "yuv420p" });
  }
  return (performance.now() - t0) / 1000;
}
"""


def pipeline(renderer: RenderSession, size, seconds: float, workers: int, out: Path) -> float:
    jobs = [
        Job("panic", c, out / f"{workers}-{size[0]}-{c}.mp4", size, seconds=seconds)
        for c in ("control", "expressive")
    ]
    warm = [Job("joy", c, out / f"warm-{c}.mp4", size, seconds=0.5) for c in ("control", "expressive")]
    renderer.render(warm[:workers], workers=workers)  # warm up: browsers started, shaders compiled
    t0 = time.perf_counter()
    results = renderer.render(jobs, workers=workers)
    return sum(r.frames for r in results) / (time.perf_counter() - t0)


def drawing(renderer: RenderSession, size, frames: int) -> float:
    page: RenderPage = renderer._page(0, size)
    staged = page.stage(Job("panic", "expressive", Path("x.mp4"), size).checked().stage_options())
    assert staged.frames >= frames
    page.page.evaluate(DRAW_JS, {"n": 10, "fps": 30})
    seconds = page.page.evaluate(DRAW_JS, {"n": frames, "fps": 30})
    return frames / seconds


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=120, help="frames per video measured (default 120)")
    args = parser.parse_args()
    if not (VIEWER_DIST / "index.html").is_file():
        print(f"bench_render: build the viewer first ({VIEWER_DIST}/index.html is missing)", file=sys.stderr)
        return 2
    seconds = args.frames / 30.0
    sizes = [(640, 480), DEFAULT_SIZE]
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-render-") as tmp:
        tmp = Path(tmp)
        standin = make_standin(tmp / "standin")
        with RenderSession(dist=standin) as r:
            base = {size: pipeline(r, size, seconds, 1, tmp) for size in sizes}
        with RenderSession() as r:
            for size in sizes:
                label = f"{size[0]}×{size[1]}"
                draw = drawing(r, size, args.frames)
                one = pipeline(r, size, seconds, 1, tmp)
                two = pipeline(r, size, seconds, 2, tmp)
                rows.append((f"pipeline, real viewer, 1 browser, {label}", one, base[size], size))
                rows.append((f"pipeline, real viewer, 2 browsers, {label}", two, base[size], size))
                rows.append(
                    (f"drawing only (no capture, no encoding), real viewer, {label}", draw, base[size], size)
                )
        with RenderSession(gl="swiftshader") as r:
            size = (640, 480)
            rows.append(
                (
                    "pipeline on SwiftShader, real viewer, 2 browsers, 640×480",
                    pipeline(r, size, seconds, 2, tmp),
                    base[size],
                    size,
                )
            )
    print(
        f"Rendering benchmark — {platform.machine()}, {os.cpu_count()} CPUs, "
        f"Python {platform.python_version()}, "
        f"{args.frames} frames per video\n"
    )
    print(
        "| measurement | frames/s | baseline: same pipeline, trivial page | ÷ baseline | × real time (30/s) "
        "| study (6480 frames) | target ≥ 30/s at 640×480 |"
    )
    print("|---|---:|---:|---:|---:|---:|:-:|")
    for name, fps, b, size in rows:
        met = (
            ("yes" if fps >= TARGET else "no") if size == (640, 480) and name.startswith("pipeline") else "—"
        )
        print(
            f"| {name} | {fps:.1f} | {b:.1f} | {fps / b:.2f} | {fps / TARGET:.2f} | "
            f"{STUDY_FRAMES / fps / 60:.1f} min | {met} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
