"""Helpers of the renderer's tests: the stand-in page, synthetic stimuli, the real viewer."""

from __future__ import annotations

import json
import shutil
import subprocess
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

import numpy as np

from respira.library import STATES
from respira.render.encode import Encoder
from respira.timeline import stimulus as curve

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
STANDIN = HERE / "fixtures" / "standin" / "index.html"
VIEWER_DIST = REPO / "viewer" / "dist"


def make_standin(folder: Path, fps: float = 240.0) -> Path:
    """The stand-in page and ``curves.json`` (every state's two timelines) in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(STANDIN, folder / "index.html")
    curves = {}
    for name in STATES:
        for cond in ("control", "expressive"):
            tl = curve.timeline(name, cond, fps=fps)
            curves[f"{name}/{cond}"] = {
                "fps": fps,
                "duration": tl.duration,
                "eventTime": tl.event_time,
                "volume": np.round(tl.volume, 6).tolist(),
                "chest": np.round(tl.weights["breathChest"], 6).tolist(),
                "belly": np.round(tl.weights["breathBelly"], 6).tolist(),
            }
    (folder / "curves.json").write_text(json.dumps(curves), encoding="utf-8")
    return folder


@lru_cache(maxsize=4)
def _grid(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    return (x - w / 2) / (h / 2), (h / 2 - y) / (h / 2)


def draw_figure(
    h: int, w: int, chest: float, belly: float, sway: float, blink: float, shift: float = 0.0
) -> np.ndarray:
    """One RGBA frame of a synthetic figure: a torso whose width follows the breathing weights,
    a head and arms that sway (idle motion), on a flat background. Anti-aliased edges.
    shift: the whole figure moved right by this many pixels (a body's sway)."""
    u, v = _grid(h, w)
    u = u - shift / (h / 2)

    def inside(cx, cy, rx, ry):
        d = (np.hypot((u - cx) / rx, (v - cy) / ry) - 1.0) * min(rx, ry) * (h / 2)
        return np.clip(0.5 - d, 0.0, 1.0)

    img = np.empty((h, w, 3), np.float32)
    img[:] = (72, 76, 85)
    skin = np.array([205, 160, 135], np.float32)
    body = np.maximum(
        inside(0.0, -0.15, 0.42 + 0.03 * chest, 0.55 + 0.012 * chest),
        inside(0.0, -0.85, 0.38 + 0.025 * belly, 0.45),
    )
    shade = (0.8 + 0.2 * np.clip(1 - u, 0, 1))[..., None]
    img = img * (1 - body[..., None]) + skin * shade * body[..., None]
    for side in (-1, 1):
        arm = inside(side * 0.69 + 0.01 * sway, -0.45, 0.09, 0.6)
        img = img * (1 - arm[..., None]) + skin * 0.85 * arm[..., None]
    head = inside(0.01 * sway, 0.72, 0.24, 0.3)
    img = img * (1 - head[..., None]) + skin * head[..., None]
    for side in (-1, 1):
        eye = inside(side * 0.09 + 0.01 * sway, 0.78, 0.035, 0.03 * (1 - blink) + 0.003)
        img = img * (1 - eye[..., None]) + 25 * eye[..., None]
    out = np.empty((h, w, 4), np.uint8)
    out[..., :3] = np.clip(img + 0.5, 0, 255).astype(np.uint8)
    out[..., 3] = 255
    return out


def synthetic_video(
    path: Path,
    name: str,
    condition: str,
    *,
    size=(320, 240),
    fps: float = 30.0,
    seconds: float | None = None,
    as_condition: str | None = None,
    presets: str = "paper2010",
) -> Path:
    """A synthetic stimulus of ``name`` (of the preset set ``presets``) whose torso breathes as
    ``as_condition`` (default: ``condition``) says, written to ``path`` by the renderer's encoder."""
    w, h = size
    tl = curve.timeline(name, as_condition or condition, seconds=seconds, fps=fps, presets=presets)
    n = round(tl.seconds * fps)
    with Encoder(path, w, h, fps) as enc:
        for i in range(n):
            t = i / fps
            # idle motion as subtle as the viewer's (±0.1 px of head and arms: the breathing
            # stays the main motion of the video alone)
            sway = 0.06 * (np.sin(2 * np.pi * 0.23 * t) + 0.5 * np.sin(2 * np.pi * 0.61 * t + 1.0))
            phase = t % 3.1
            blink = np.sin(np.pi * phase / 0.15) if phase < 0.15 else 0.0
            enc.write(
                draw_figure(
                    h, w, tl.weights["breathChest"][i], tl.weights["breathBelly"][i], sway, blink
                ).tobytes()
            )
    return path


def swaying_video(
    path: Path,
    name: str,
    condition: str,
    *,
    seconds: float,
    sway_px: float,
    sway_bpm: float = 12.0,
    gain: float = 1.0,
    limbs_px: float = 0.0,
    size=(320, 240),
    fps: float = 30.0,
) -> Path:
    """A synthetic stimulus whose whole figure sways sideways by ±``sway_px`` pixels at
    ``sway_bpm`` cycles a minute, and whose torso breathes as the pattern says with its sides
    moving ``gain`` × :func:`side_px_per_10` pixels per 10 % of the chest's weight. limbs_px:
    the head and the arms alone move sideways by ± this many pixels too, at 1.6 × the sway's
    rate (a nod, a gesture: motion beside the chest)."""
    w, h = size
    tl = curve.timeline(name, condition, seconds=seconds, fps=fps)
    n = round(tl.seconds * fps)
    with Encoder(path, w, h, fps) as enc:
        for i in range(n):
            t = i / fps
            shift = sway_px * np.sin(2 * np.pi * sway_bpm / 60 * t + 0.4)
            chest = gain * tl.weights["breathChest"][i]
            belly = gain * tl.weights["breathBelly"][i]
            limbs = limbs_px / (0.01 * h / 2) * np.sin(2 * np.pi * 1.6 * sway_bpm / 60 * t + 1.1)
            enc.write(draw_figure(h, w, chest, belly, limbs, 0.0, shift).tobytes())
    return path


def side_px_per_10(h: int) -> float:
    """Pixels the torso's sides move per 10 % of the chest's weight (draw_figure: the torso's
    half-width grows by 0.03 of half the frame's height per unit weight)."""
    return 0.1 * 0.03 * h / 2


@contextmanager
def tmpfs(folder: Path, size: str) -> Iterator[Path | str]:
    """A tmpfs of ``size`` (e.g. ``"2m"``) mounted in a new folder of ``folder``, unmounted after;
    yields the folder, or the reason it could not be mounted (a string: needs root)."""
    mount = folder / f"disk-{uuid.uuid4().hex[:6]}"
    mount.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mount)], capture_output=True
    )
    if done.returncode != 0:
        yield f"cannot mount a {size} tmpfs ({done.stderr.decode().strip()}); needs root"
        return
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=False)
