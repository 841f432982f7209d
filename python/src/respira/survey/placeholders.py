"""Placeholder stimuli: 28 short, valid H.264 MP4s named like the real ones.

For the tests, the benchmark and trying the survey before the renderer has made the real
videos. They are drawn by the ``ffmpeg`` that the ``imageio-ffmpeg`` wheel ships (a colour
gradient and the state's name; the two conditions of a state differ in colour, so their files
differ). ``respira study placeholders DIR [--seconds S] [--presets NAME]``: with a set's name
the folder gets a ``manifest.json`` naming it, and its videos a gradient of their own, so that
the folders of the two sets never share a file (the survey refuses that).
"""

from __future__ import annotations

import json
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from ..library import PRESET_SETS, STATES
from .config import CONDITIONS

FONT = Path("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")
PALETTES = {"control": ("0x3b6ea8", "0x9cc3e6"), "expressive": ("0x3d8f7a", "0xa8dcc9")}


def ffmpeg() -> str:
    import imageio_ffmpeg  # optional: only placeholders need it

    return imageio_ffmpeg.get_ffmpeg_exe()


def make_video(
    path: Path,
    state: str,
    condition: str,
    seconds: float,
    size: str = "480x360",
    fps: int = 12,
    seed: int = 7,
) -> None:
    c0, c1 = PALETTES[condition]
    graph = f"gradients=size={size}:rate={fps}:duration={seconds}:c0={c0}:c1={c1}:speed=0.02:seed={seed}"
    if FONT.is_file():
        graph += (
            f",drawtext=fontfile={FONT}:text='{state}':fontcolor=white:fontsize=34:"
            "x=(w-text_w)/2:y=(h-text_h)/2:shadowcolor=0x00000066:shadowx=2:shadowy=2"
        )
    subprocess.run(
        [
            ffmpeg(),
            "-hide_banner",
            "-loglevel",
            "error",
            "-y",
            "-f",
            "lavfi",
            "-i",
            graph,
            "-c:v",
            "libx264",
            "-preset",
            "veryfast",
            "-pix_fmt",
            "yuv420p",
            "-movflags",
            "+faststart",
            str(path),
        ],
        check=True,
        stdin=subprocess.DEVNULL,
    )


def make_stimuli(folder: Path, seconds: float = 0.5, presets: str | None = None) -> Path:
    """Write ``<state>_<condition>.mp4`` for the 14 states × 2 conditions into ``folder``; with
    ``presets`` (a set's name) also ``manifest.json`` naming it, the gradient drawn with a seed
    of the set's own."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    seed = 7 if presets is None else 7 + PRESET_SETS.index(presets)
    jobs = [(folder / f"{s}_{c}.mp4", s, c) for s in STATES for c in CONDITIONS]
    with ThreadPoolExecutor(max_workers=4) as pool:
        futures = [pool.submit(make_video, path, s, c, seconds, seed=seed) for path, s, c in jobs]
        for future in futures:
            future.result()
    if presets is not None:
        doc = {"description": "Placeholder stimuli (respira study placeholders).", "presets": presets}
        (folder / "manifest.json").write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    return folder
