"""``respira study render``: the study's 28 stimuli and what goes with them.

Into the output folder (default ``out/stimuli``, where ``respira study serve`` looks):

- ``<state>_<condition>.mp4`` — the 14 states × control and expressive, with the paper's
  lengths, staging, faces and idle motion (the viewer's render mode);
- ``pairs/<state>.mp4`` — control and expressive side by side (labelled), to compare them;
- ``contact-sheet.png`` — per state, a frame of each condition at the moment their volumes
  differ most, the difference of the two frames (amplified: it shows only the breathing), and
  each video's main motion measured alone (what a participant sees: ``study verify``'s
  single-video measure);
- ``plots/<state>.png`` — the respiratory volume of each pair over time (``respira.plot``);
- ``manifest.json`` — the size, frame rate, seed, browser and, per video, its frame count and
  a digest of its raw frames (two renders of the same input have the same digests).

Longer videos are rendered first, in ``workers`` browsers at once.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import timeline
from ..errors import UnknownNameError
from ..library import DEFAULT_PRESETS, STATES, check_presets, state
from .encode import CRF, X264, check_space, estimate_bytes, partial_path, run_ffmpeg
from .errors import RenderError
from .render import (
    CONDITIONS,
    DEFAULT_FPS,
    DEFAULT_SIZE,
    Job,
    Rendered,
    RenderEvent,
    RenderSession,
    check_state,
)

DEFAULT_OUT = Path("out/stimuli")
TILE_WIDTH = 320  # pixels: a contact sheet tile
DIFF_GAIN = 6.0  # the contact sheet's difference tile: |expressive − control| × this


def font_path() -> Path:
    """DejaVu Sans, from matplotlib's own files (always there: a dependency)."""
    import matplotlib

    return Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"


def video_name(name: str, condition: str) -> str:
    return f"{name}_{condition}.mp4"


@dataclass
class StudyResult:
    folder: Path
    videos: list[Rendered]
    pairs: list[Path]
    contact_sheet: Path | None
    plots: list[Path]
    elapsed: float

    @property
    def frames(self) -> int:
        return sum(v.frames for v in self.videos)


def study_jobs(
    out: Path,
    *,
    size: tuple[int, int] = DEFAULT_SIZE,
    fps: float = DEFAULT_FPS,
    states: Sequence[str] | None = None,
    seconds: float | None = None,
    seed: int = 0,
    idle: bool = True,
    presets: str = DEFAULT_PRESETS,
) -> list[Job]:
    """The study's videos (of the preset set ``presets``) as jobs, longest first (so that
    parallel pages finish together)."""
    names = list(states) if states else list(STATES)
    for n in names:
        check_state(n)
    jobs = []
    for n in names:
        full = state(n, presets).duration
        length = full if seconds is None else min(seconds, full)
        for c in CONDITIONS:
            jobs.append(
                Job(
                    n,
                    c,
                    out / video_name(n, c),
                    size,
                    fps,
                    None if seconds is None else length,
                    seed,
                    idle,
                    presets,
                )
            )
    order = sorted(range(len(jobs)), key=lambda i: (-jobs[i].duration, i))
    return [jobs[i] for i in order]


def render_study(
    out: str | os.PathLike = DEFAULT_OUT,
    *,
    size: tuple[int, int] = DEFAULT_SIZE,
    fps: float = DEFAULT_FPS,
    states: Sequence[str] | None = None,
    seconds: float | None = None,
    seed: int = 0,
    idle: bool = True,
    workers: int = 2,
    chromium: str | None = None,
    dist: str | None = None,
    gl: str | None = None,
    extras: bool = True,
    progress: Callable[[RenderEvent], None] | None = None,
    note: Callable[[str], None] | None = None,
    model: str | os.PathLike | None = None,
    presets: str = DEFAULT_PRESETS,
) -> StudyResult:
    """Render the study's stimuli into ``out`` (see the module's documentation). model: the
    character to stage instead of the default (a .glb/.vrm with breathing targets). presets:
    the preset set (:data:`respira.library.PRESET_SETS`); the manifest records it."""
    t0 = time.perf_counter()
    out = Path(out)
    try:
        check_presets(presets)
    except UnknownNameError as error:
        raise RenderError(str(error)) from None
    jobs = [
        j.checked()
        for j in study_jobs(
            out, size=size, fps=fps, states=states, seconds=seconds, seed=seed, idle=idle, presets=presets
        )
    ]
    w, h = jobs[0].size
    # the videos, the pairs (twice the width) and some room for the rest
    need = sum(estimate_bytes(w, h, j.duration) for j in jobs) * (2 if extras else 1)
    check_space(out, need)
    with RenderSession(chromium, dist, gl, model) as renderer:
        videos = renderer.render(jobs, workers=workers, progress=progress)
        browser = renderer.browser.version
        webgl = renderer.browser.renderer
        model_fact = None if renderer.model is None else model_facts(renderer.model)
    by_key = {(v.job.state, v.job.condition): v for v in videos}
    names = [n for n in STATES if (n, "control") in by_key]
    # the manifest first: the contact sheet measures each video alone on its chest region
    videos = [by_key[n, c] for n in names for c in CONDITIONS]
    write_manifest(
        out / "manifest.json",
        videos,
        size=jobs[0].size,
        fps=jobs[0].fps,
        seed=seed,
        idle=idle,
        presets=presets,
        browser=browser,
        webgl=webgl,
        model=model_fact,
    )
    pairs: list[Path] = []
    sheet = None
    plots: list[Path] = []
    if extras:
        if note:
            note("side-by-side videos, contact sheet, volume plots")
        for n in names:
            pairs.append(
                side_by_side(
                    by_key[n, "control"].path, by_key[n, "expressive"].path, out / "pairs" / f"{n}.mp4", n
                )
            )
        sheet = contact_sheet(out, names, out / "contact-sheet.png", presets)
        plots = volume_plots(names, out / "plots", seconds=seconds, presets=presets)
    return StudyResult(out, videos, pairs, sheet, plots, time.perf_counter() - t0)


def model_facts(path: Path) -> dict:
    """The staged character, for the manifest: its file name, size and SHA-256 (``None`` in the
    manifest: the default character)."""
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return {"file": path.name, "bytes": path.stat().st_size, "sha256": digest.hexdigest()}


def write_manifest(path: Path, videos: list[Rendered], **facts) -> Path:
    doc = {
        "description": "The stimuli of the perception study, rendered by `respira study render`.",
        **{k: (list(v) if isinstance(v, tuple) else v) for k, v in facts.items()},
        "videos": [
            {
                "file": v.path.name,
                "state": v.job.state,
                "condition": v.job.condition,
                "seconds": v.job.duration,
                "frames": v.frames,
                "frames_digest": v.frames_digest,
                "render_fps": round(v.fps, 1),
                "chest_region": None if v.chest_region is None else [round(x, 4) for x in v.chest_region],
            }
            for v in videos
        ],
    }
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return path


# ----- side by side -------------------------------------------------------------------------
def _text(text: str, x: str, y: str, size: int) -> str:
    font = str(font_path()).replace("\\", "/").replace(":", "\\:")
    return (
        f"drawtext=fontfile='{font}':text='{text}':x={x}:y={y}:fontsize={size}:fontcolor=white:"
        "box=1:boxcolor=black@0.45:boxborderw=6"
    )


def side_by_side(control: Path, expressive: Path, path: Path, name: str) -> Path:
    """``control | expressive`` in one H.264 video, each labelled, the state named on top."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = partial_path(path)
    size = max(14, _height(control) // 22)
    graph = (
        f"[0:v]{_text('control', '12', '12', size)}[a];"
        f"[1:v]{_text('expressive', '12', '12', size)}[b];"
        f"[a][b]hstack=inputs=2,{_text(name, '(w-text_w)/2', 'h-text_h-14', size)},"
        "setparams=range=tv:color_primaries=bt709:color_trc=bt709:colorspace=bt709[v]"
    )
    try:
        run_ffmpeg(
            [
                "-i",
                str(control),
                "-i",
                str(expressive),
                "-filter_complex",
                graph,
                "-map",
                "[v]",
                "-c:v",
                "libx264",
                "-preset",
                "veryfast",
                "-crf",
                str(CRF),
                *X264,
                "-pix_fmt",
                "yuv420p",
                "-colorspace",
                "bt709",
                "-color_primaries",
                "bt709",
                "-color_trc",
                "bt709",
                "-movflags",
                "+faststart",
                "-map_metadata",
                "-1",
                "-f",
                "mp4",
                str(tmp),
            ],
            f"{path}",
        )
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _height(video: Path) -> int:
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(video))
    meta = next(gen)
    gen.close()
    return int(meta["size"][1])


# ----- contact sheet ------------------------------------------------------------------------
def frame_at(video: Path, t: float) -> np.ndarray:
    """The RGB frame shown at ``t`` seconds (exact: decoded up to it)."""
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(
        str(video), pix_fmt="rgb24", output_params=["-ss", f"{t:.6f}", "-frames:v", "1"]
    )
    meta = next(gen)
    w, h = meta["size"]
    data = next(gen, None)
    gen.close()
    if data is None:
        raise RenderError(f"{video}: no frame at {t:.3f} s")
    return np.frombuffer(data, np.uint8).reshape(h, w, 3)


def most_different_time(name: str, fps: float, seconds: float, presets: str = DEFAULT_PRESETS) -> float:
    """The frame time where the expressive and control volumes differ most."""
    n = max(1, round(seconds * fps))
    span = max((n - 1) / fps, 1 / fps)
    e = timeline.timeline(name, "expressive", seconds=span, fps=fps, presets=presets)
    c = timeline.timeline(name, "control", seconds=span, fps=fps, presets=presets)
    m = min(n, len(e.volume), len(c.volume))
    i = int(np.argmax(np.abs(e.volume[:m] - c.volume[:m])))
    return i / fps


def alone_plot(
    folder: Path,
    name: str,
    size: tuple[int, int],
    regions: dict | None = None,
    presets: str = DEFAULT_PRESETS,
):
    """A tile (PIL image of ``size``): each video's main motion measured alone (the single-video
    measure of ``study verify``: its chest region's first principal component, nothing
    subtracted, fitted to the expected volume) over the expected volume, with the breathing's
    share of the motion and the main motion's rate — what a participant sees."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from PIL import Image

    from . import verify

    w, h = size
    fig = Figure(figsize=(w / 100, h / 100), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    notes = []
    regions = verify.chest_regions(folder) if regions is None else regions
    for cond, color in (("control", "C0"), ("expressive", "C1")):
        file = video_name(name, cond)
        info, frames = verify.read_video(folder / file)
        ex = verify.expected(name, cond, info.frames / info.fps, info.fps, presets)
        one = verify.single_video(verify.prepare(frames), info, ex, ex.weights, regions.get(file))
        n = min(len(one.main), len(ex.t))
        ax.plot(ex.t[:n], ex.volume[:n] * 100, color=color, lw=0.8, ls="--", alpha=0.7)
        ax.plot(ex.t[:n], one.main[:n] * 100, color=color, lw=1.4)
        rate = "—" if one.rate is None else f"{one.rate:.0f}/min"
        notes.append(f"{cond[:3]} {one.share:.0%}, {rate}")
    ax.set_title("alone, breathing share, rate: " + " | ".join(notes), fontsize=6.5, loc="left")
    ax.tick_params(labelsize=6)
    ax.set_ylabel("volume %", fontsize=6)
    ax.grid(alpha=0.3)
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    return Image.fromarray(rgba[..., :3].copy()).resize((w, h))


def contact_sheet(folder: Path, names: Sequence[str], path: Path, presets: str | None = None) -> Path:
    """Per state: control, expressive (at their most different moment), their difference, and
    each video's main motion measured alone (:func:`alone_plot`). presets: the folder's preset
    set (default: what its manifest.json says)."""
    from PIL import Image, ImageDraw, ImageFont

    from . import verify

    if presets is None:
        presets = verify.folder_presets(folder)
    font = ImageFont.truetype(str(font_path()), 15)
    small = ImageFont.truetype(str(font_path()), 12)
    tiles = []
    for n in names:
        ctl, exp = folder / video_name(n, "control"), folder / video_name(n, "expressive")
        meta_fps, seconds = _fps_seconds(exp)
        t = most_different_time(n, meta_fps, seconds, presets)
        a, b = frame_at(ctl, t), frame_at(exp, t)
        diff = np.abs(b.astype(np.float32) - a.astype(np.float32)).mean(axis=2) * DIFF_GAIN
        d = np.clip(diff, 0, 255).astype(np.uint8)
        tiles.append((n, t, [Image.fromarray(a), Image.fromarray(b), Image.fromarray(np.stack([d] * 3, -1))]))
    w0, h0 = tiles[0][2][0].size
    tw = min(TILE_WIDTH, w0)
    th = round(h0 * tw / w0)
    label_h, gap = 22, 6
    cols = 2  # two states side by side
    rows = math.ceil(len(tiles) / cols)
    block_w = 4 * tw + 3 * gap
    size = (cols * block_w + (cols + 1) * 16, 40 + rows * (th + label_h + gap) + 8)
    sheet = Image.new("RGB", size, (24, 26, 30))
    draw = ImageDraw.Draw(sheet)
    draw.text(
        (16, 10),
        f"Respira stimuli ({presets}): control | expressive | difference ×{DIFF_GAIN:g} (the breathing "
        "alone), at the moment the two volumes differ most | each video alone: its main motion "
        "(solid) over its volume (dashed)",
        font=font,
        fill=(235, 235, 235),
    )
    regions = verify.chest_regions(folder)  # once for the sheet, not once per state
    for k, (n, t, imgs) in enumerate(tiles):
        r, c = divmod(k, cols)
        x0 = 16 + c * (block_w + 16)
        y0 = 40 + r * (th + label_h + gap)
        draw.text((x0, y0 + 2), f"{n}  (t = {t:.2f} s)", font=font, fill=(255, 255, 255))
        imgs = [*imgs, alone_plot(folder, n, (tw, th), regions, presets)]
        for j, img in enumerate(imgs):
            x = x0 + j * (tw + gap)
            sheet.paste(img.resize((tw, th), Image.LANCZOS), (x, y0 + label_h))
            draw.text(
                (x + 4, y0 + label_h + 3),
                ("control", "expressive", "difference", "")[j],
                font=small,
                fill=(255, 255, 255),
            )
    tmp = path.with_name(path.name + ".partial")
    sheet.save(tmp, format="PNG")
    os.replace(tmp, path)
    return path


def _fps_seconds(video: Path) -> tuple[float, float]:
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(video))
    meta = next(gen)
    gen.close()
    n, _ = imageio_ffmpeg.count_frames_and_secs(str(video))
    return float(meta["fps"]), n / float(meta["fps"])


# ----- plots --------------------------------------------------------------------------------
def volume_plots(
    names: Sequence[str], folder: Path, seconds: float | None = None, presets: str = DEFAULT_PRESETS
) -> list[Path]:
    """``<state>.png``: the expressive volume over time with the control's (``respira.plot``)."""
    from ..plot import plot_timelines

    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for n in names:
        length = None if seconds is None else min(seconds, state(n, presets).duration)
        tl = timeline.timeline(n, "expressive", length, timeline.PLOT_FPS, presets=presets)
        out.append(plot_timelines([tl], folder / f"{n}.png", control=True))
    return out
