"""``respira study verify DIR``: measure what each video shows, from its pixels alone.

For every ``<state>_<condition>.mp4`` of the folder (the names ``respira study render``
writes), and with nothing but the decoded pixels:

1. **The chest.** Frames are decoded in grey at a working size (height ≤ 240 px) and blurred
   a little (so that a moving edge changes its pixels in proportion to its displacement); the
   search is limited to the rows below the face (the camera is aimed at the chest). When the
   folder has both videos of a state, the breathing pattern is the first principal component
   of their *difference* frames: the two conditions show the same face, head movements and
   idle motion at the same times (same seed), so the difference is the breathing alone, and
   its main component is the image change per unit of lung volume (the morph targets move the
   mesh linearly with their weights). Its weights are divided by each pixel's variance outside
   the component (a matched filter: where idle motion is strong, pixels count less). Without a
   usable pair (two identical videos, a missing one) another state's pair pattern is used
   (same camera, same body), else the video's own first component.
2. **The breathing signal** of each video is its frames' projection on that pattern (the
   pattern's sign is chosen so that the chest's silhouette grows with the signal: inspiration
   expands the chest), expressed in units of lung volume by the control video's range (it
   breathes 5–25 %), or by the video's own expected range without a control.
3. **Measures**: the breathing rate (from the times of the signal's peaks and troughs in the
   stretch of steady breathing: the mean interval between troughs and between peaks, or one
   trough–peak interval over the pattern's inspiration share when less than a breath is
   visible); the amplitude relative to the control (ratio of the signals' 1–99 % ranges); the
   still periods (the signal's speed below :data:`STILL_SPEED` volume/s for at least
   :data:`MIN_STILL` s: idle motion goes on during a suspension, but it is not in the breathing
   component); and the correlation of the signal with the expected volume curve.
4. **Checks** against the pattern (``respira.timeline.timeline`` of the state, condition and
   length): rate within ±:data:`RATE_TOLERANCE` breaths/min of the steady layer's (15 for
   every control video); every suspension of the pattern (a flat stretch of ≥ 0.8 s) seen as a
   still period; no still period where the pattern keeps breathing; the amplitude
   ratio within a factor :data:`AMPLITUDE_FACTOR` of the expected one; correlation with the
   expected curve ≥ :data:`MIN_SHAPE_R`; and the file: H.264, yuv420p, ``moov`` before ``mdat``
   (plays while loading), the study's length (shorter only with ``allow_short``).
"""

from __future__ import annotations

import json
import math
import re
import struct
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import ndimage, signal

from .. import timeline
from ..errors import UnknownNameError
from ..events import INSPIRATION_ONSET, INSPIRATION_PEAK
from ..library import CONDITIONS, DEFAULT_PRESETS, STATES, check_presets, state
from ..pattern import INFINITE
from .encode import ffmpeg_exe
from .errors import RenderError

NAME = re.compile(r"^(?P<state>[a-z]+)_(?P<condition>control|expressive)\.mp4$")
WORK_HEIGHT = 240  # pixels: frames are analysed at most this tall
BLUR = 1.2  # pixels (working size) of Gaussian blur
BAND = (0.30, 1.0)  # rows of the frame (fractions of its height) where the chest is measured
BORDER = 0.03  # share of the frame's width at each side that shows the background
EDGE_CONTRAST = 0.25  # of the body's contrast with the background: where a pixel counts as body
MIN_CONTRAST = 3.0  # grey levels: the smallest dead zone and edge ramp
MIN_DIFFERENCE = 0.05  # grey levels (RMS of the pair's difference): below, the two are the same
MIN_SHARE = 0.5  # of the pair difference's variance its first component must hold
TOP_PIXELS = 0.15  # share of the band's pixels (where the difference varies most) used
MIN_SUSPENSION = 0.8  # s: a flat stretch of the volume this long is a suspension to be seen
MIN_STILL = 0.5  # s: shortest still period reported
STILL_SPEED = 0.03  # volume/s: below this the chest counts as still (quiet breathing: 0.1/s)
RATE_TOLERANCE = 2.0  # breaths/min
AMPLITUDE_FACTOR = 1.5  # measured/expected amplitude ratio within [1/1.5, 1.5]
MIN_SHAPE_R = 0.8
ALLOWED_SPEED = 1.5 * STILL_SPEED  # volume/s: the pattern this slow may look still
MIN_COVER = 0.75  # of a suspension's stillness as the pattern itself shows it
SMOOTH = 4  # frames: moving average of the signal before extrema and speeds
SPEED_WINDOW = 0.4  # s: the straight-line fit that gives the chest's speed
EDGE_SLACK = 0.15  # s: a trough this much before the steady layer starts still belongs to it
PROMINENCE = 0.12  # of the steady stretch's range: smallest peak/trough counted


# ----- expectations (respira.timeline) -------------------------------------------------------
@dataclass
class Expected:
    """What the video of ``state``/``condition`` (``seconds`` long at ``fps``) must show.

    t, volume: the timeline at the video's frames. steady_start: when the layer that plays to
    the end starts (``None`` if the last layer is not steady breathing). rate: its breaths/min
    (inspiration onsets per minute). share: its inspiration's share of a cycle.
    suspensions: flat stretches ≥ 0.8 s.
    """

    state: str
    condition: str
    seconds: float
    fps: float
    t: np.ndarray
    volume: np.ndarray
    steady_start: float | None
    steady_layer: str | None
    rate: float | None
    share: float | None
    suspensions: list[tuple[float, float]]
    weights: np.ndarray | None = None  # the morph weights (breathChest, breathBelly) per frame
    presets: str = DEFAULT_PRESETS  # the preset set the stimulus comes from

    @property
    def range(self) -> float:
        return spread(self.volume)


def expected(
    name: str, condition: str, seconds: float, fps: float, presets: str = DEFAULT_PRESETS
) -> Expected:
    frames = max(1, round(seconds * fps))
    seconds = frames / fps
    span = (frames - 1) / fps if frames > 1 else 1 / fps
    tl = timeline.timeline(name, condition, seconds=span, fps=fps, presets=presets)
    t, volume = tl.t[:frames], tl.volume[:frames]
    fine = timeline.timeline(name, condition, seconds=seconds, fps=200.0, presets=presets)
    suspensions = runs(fine.t, np.abs(np.diff(fine.volume, append=fine.volume[-1])) < 1e-9, MIN_SUSPENSION)
    steady_start = steady_layer = rate = share = None
    changes = tl.changes()
    last = changes[-1] if changes else None
    layers = list(tl.pattern.layers) + (list(tl.event.layers) if tl.event else [])
    layer = next((x for x in layers if last and x.name == last.layer), None)
    if last is not None and layer is not None and layer.repeat == INFINITE and layer.cycle.kind != "hold":
        steady_start, steady_layer = last.time, last.layer
        longer = timeline.timeline(
            name, condition, seconds=min(timeline.MAX_SECONDS, seconds + 60.0), fps=fps, presets=presets
        )
        onsets = [
            e.time
            for e in longer.events
            if e.type == INSPIRATION_ONSET and e.layer == last.layer and e.time >= last.time - 1e-9
        ]
        peaks = [
            e.time
            for e in longer.events
            if e.type == INSPIRATION_PEAK and e.layer == last.layer and e.time >= last.time - 1e-9
        ]
        if len(onsets) >= 2:
            period = (onsets[-1] - onsets[0]) / (len(onsets) - 1)
            rate = 60.0 / period
            shares = [(p - o) / period for o, p in zip(onsets, peaks, strict=False) if 0 < p - o < period]
            share = float(np.mean(shares)) if shares else 0.5
    weights = np.stack([w[:frames] for w in tl.weights.values()], axis=1)
    return Expected(
        name,
        condition,
        seconds,
        fps,
        t,
        volume,
        steady_start,
        steady_layer,
        rate,
        share,
        suspensions,
        weights,
        presets,
    )


def runs(t: np.ndarray, mask: np.ndarray, min_length: float) -> list[tuple[float, float]]:
    """(start, end) times of the stretches where ``mask`` holds, at least ``min_length`` long."""
    out = []
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        start, end = float(t[a]), float(t[b - 1])
        if end - start >= min_length - 1e-9:
            out.append((round(start, 3), round(end, 3)))
    return out


def overlap(a: tuple[float, float], b: tuple[float, float]) -> float:
    return max(0.0, min(a[1], b[1]) - max(a[0], b[0]))


def spread(x: np.ndarray) -> float:
    """The 1–99 % range of ``x``."""
    lo, hi = np.percentile(x, [1, 99])
    return float(hi - lo)


# ----- the file -----------------------------------------------------------------------------
@dataclass
class VideoInfo:
    path: Path
    codec: str
    pix_fmt: str
    fps: float
    size: tuple[int, int]
    frames: int
    faststart: bool


def top_level_boxes(path: Path) -> list[str]:
    """The MP4's top-level box types, in file order."""
    boxes = []
    with open(path, "rb") as f:
        while True:
            head = f.read(8)
            if len(head) < 8:
                break
            size, kind = struct.unpack(">I4s", head)
            if size == 1:
                size = struct.unpack(">Q", f.read(8))[0]
                f.seek(size - 16, 1)
            elif size == 0:
                boxes.append(kind.decode("latin-1"))
                break
            else:
                f.seek(size - 8, 1)
            boxes.append(kind.decode("latin-1"))
    return boxes


def read_video(path: Path, height: int = WORK_HEIGHT) -> tuple[VideoInfo, np.ndarray]:
    """The video's facts and its frames in grey (float32, 0–255) at most ``height`` tall."""
    import imageio_ffmpeg

    try:
        gen = imageio_ffmpeg.read_frames(str(path), pix_fmt="gray")
        meta = next(gen)
        gen.close()
    except (OSError, RuntimeError, StopIteration) as error:
        raise RenderError(f"{path}: not a readable video ({str(error).strip().splitlines()[-1:]})") from None
    w0, h0 = meta["size"]
    h = min(height, h0 - h0 % 2)
    w = max(2, round(w0 * h / h0 / 2) * 2)
    proc = subprocess.run(
        [
            ffmpeg_exe(),
            "-hide_banner",
            "-loglevel",
            "error",
            "-i",
            str(path),
            "-vf",
            f"scale={w}:{h}:flags=area,format=gray",
            "-f",
            "rawvideo",
            "-",
        ],
        stdin=subprocess.DEVNULL,
        capture_output=True,
    )
    if proc.returncode != 0:
        why = proc.stderr.decode(errors="replace").strip()
        raise RenderError(f"{path}: ffmpeg could not decode it ({why})")
    data = np.frombuffer(proc.stdout, dtype=np.uint8)
    n = data.size // (w * h)
    frames = data[: n * w * h].reshape(n, h, w).astype(np.float32)
    info = VideoInfo(
        path,
        meta.get("codec", "?"),
        str(meta.get("pix_fmt", "?")),
        float(meta["fps"]),
        (int(w0), int(h0)),
        n,
        _faststart(path),
    )
    return info, frames


def _faststart(path: Path) -> bool:
    boxes = top_level_boxes(path)
    return "moov" in boxes and "mdat" in boxes and boxes.index("moov") < boxes.index("mdat")


# ----- the breathing pattern and signal ---------------------------------------------------
def band_rows(height: int) -> slice:
    r0, r1 = BAND
    return slice(int(r0 * height), int(math.ceil(r1 * height)))


Region = tuple[float, float, float, float]  # left, top, right, bottom: fractions of the frame


def region_slices(shape: tuple[int, int], region: Region | None) -> tuple[slice, slice]:
    """Rows and columns of a frame of ``shape`` (height, width) inside ``region``; without one,
    the band (:data:`BAND`, every column)."""
    h, w = shape
    if region is None:
        return band_rows(h), slice(0, w)
    x0, y0, x1, y1 = region
    rows = slice(int(y0 * h), max(int(y0 * h) + 1, int(math.ceil(y1 * h))))
    cols = slice(int(x0 * w), max(int(x0 * w) + 1, int(math.ceil(x1 * w))))
    return rows, cols


def folder_presets(folder: Path) -> str:
    """The preset set of a rendered folder: its ``manifest.json``'s ``presets`` (paper2010 when
    the manifest has none, or there is no manifest). A manifest that cannot be read, or names
    no known set, is an error that names it."""
    path = Path(folder) / "manifest.json"
    if not path.is_file():
        return DEFAULT_PRESETS
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise RenderError(f"{path}: not a readable manifest ({error})") from None
    found = doc.get("presets", DEFAULT_PRESETS) if isinstance(doc, dict) else None
    try:
        return check_presets(found)
    except UnknownNameError as error:
        raise RenderError(f"{path}: {error}") from None


def chest_regions(folder: Path) -> dict[str, Region]:
    """Per video file, the chest region the renderer recorded in the folder's
    ``manifest.json`` (``videos[].chest_region``: from the character's skeleton, see
    docs/rendering.md); empty without a manifest. A manifest that cannot be read is an error
    that names it (a region silently dropped would change what is measured)."""
    path = Path(folder) / "manifest.json"
    if not path.is_file():
        return {}
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise RenderError(f"{path}: not a readable manifest ({error})") from None
    videos = doc.get("videos") if isinstance(doc, dict) else None
    if not isinstance(videos, list):
        raise RenderError(f"{path}: no list of videos")
    found: dict[str, Region] = {}
    for i, v in enumerate(videos):
        if not isinstance(v, dict) or v.get("chest_region") is None:
            continue
        r = v["chest_region"]
        ok = (
            isinstance(r, list)
            and len(r) == 4
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in r)
        )
        if not ok or not (0 <= r[0] < r[2] <= 1 and 0 <= r[1] < r[3] <= 1):
            raise RenderError(
                f"{path}: videos[{i}].chest_region is not [left, top, right, bottom] in 0–1: {r!r}"
            )
        if isinstance(v.get("file"), str):
            found[v["file"]] = (float(r[0]), float(r[1]), float(r[2]), float(r[3]))
    return found


def prepare(frames: np.ndarray) -> np.ndarray:
    return ndimage.gaussian_filter(frames, sigma=(0, BLUR, BLUR), mode="nearest")


def band(frames: np.ndarray) -> np.ndarray:
    """The band's pixels, one row per frame (float64)."""
    return frames[:, band_rows(frames.shape[1]), :].reshape(len(frames), -1).astype(np.float64)


def background(frame: np.ndarray) -> np.ndarray:
    """Per row, the background's grey level: the median of the frame's outer columns."""
    h, w = frame.shape
    k = max(2, int(round(BORDER * w)))
    return np.median(np.concatenate([frame[:, :k], frame[:, -k:]], axis=1), axis=1)


def body_area(frames: np.ndarray) -> np.ndarray:
    """The body's soft area in the band, per frame (pixels): grows as the chest expands.

    A pixel's "body-ness" is its grey level's distance from the row's background beyond the
    codec's noise, ramped up over a quarter of the body's contrast; across an edge it follows
    the edge's profile, so the sum moves with the edges.
    """
    bg = background(frames[0])
    rows = band_rows(frames.shape[1])
    k = max(2, int(round(BORDER * frames.shape[2])))
    x = np.abs(frames[:, rows, :] - bg[rows][None, :, None])
    noise = float(np.concatenate([x[:, :, :k], x[:, :, -k:]], axis=2).std())
    dead = max(MIN_CONTRAST, 4.0 * noise)
    tau = max(MIN_CONTRAST, EDGE_CONTRAST * float(np.percentile(x[0], 95)))
    return np.clip((x[:, :, k:-k] - dead) / tau, 0.0, 1.0).sum(axis=(1, 2), dtype=np.float64)


def first_component(x: np.ndarray) -> tuple[np.ndarray, float]:
    """The unit vector (over columns) of ``x``'s first principal component and its share of
    the variance (rows are frames)."""
    x = x - x.mean(axis=0)
    gram = x @ x.T
    vals, vecs = np.linalg.eigh(gram)
    total = float(vals.sum())
    if total <= 0:
        return np.zeros(x.shape[1]), 0.0
    v = x.T @ vecs[:, -1]
    norm = float(np.linalg.norm(v))
    return (v / norm if norm > 0 else v), float(vals[-1] / total)


@dataclass
class ChestProjection:
    """How a state's breathing signal is read off its frames: pixels of the band (indices),
    their weights, where the pattern came from (``pair``: the two conditions' difference,
    ``single:<condition>``: one video's own main component) and that component's share."""

    pixels: np.ndarray
    weights: np.ndarray
    source: str
    share: float

    def signal(self, x: np.ndarray) -> np.ndarray:
        y = x[:, self.pixels]
        return (y - y.mean(axis=0)) @ self.weights


def _top(score: np.ndarray, share: float = TOP_PIXELS) -> np.ndarray:
    k = min(score.size, max(64, int(share * score.size)))
    return np.sort(np.argpartition(score, -k)[-k:])


def pair_pattern(x: dict[str, np.ndarray]) -> ChestProjection | None:
    """The first principal component of the two conditions' difference (the same face, head
    and idle motion at the same times cancel: what is left is the breathing), over the pixels
    where the difference varies most; None when the two videos do not differ (enough)."""
    if len(x) != 2:
        return None
    m = min(len(x["control"]), len(x["expressive"]))
    diff = x["expressive"][:m] - x["control"][:m]
    if float(np.sqrt(np.mean((diff - diff.mean(axis=0)) ** 2))) <= MIN_DIFFERENCE:
        return None
    pixels = _top(diff.var(axis=0))
    b, share = first_component(diff[:, pixels])
    return ChestProjection(pixels, b, "pair", share) if share >= MIN_SHARE else None


def find_pattern(x: dict[str, np.ndarray], base: ChestProjection | None = None) -> ChestProjection:
    """The breathing pattern of a state from its videos' band pixels (by condition).

    ``base``: the pair's pattern (:func:`pair_pattern`), or another state's (same camera, same
    avatar, same chest: the study's videos differ only in face and breathing); without one, the
    first component of the control (or of the one video), which idle motion may mislead. Then
    the weights are divided by each pixel's variance outside that component (a matched filter:
    pixels where idle motion is strong count less).
    """
    pattern = base
    if len(x) == 2:
        m = min(len(x["control"]), len(x["expressive"]))
        diff = x["expressive"][:m] - x["control"][:m]
        if float(np.sqrt(np.mean((diff - diff.mean(axis=0)) ** 2))) > MIN_DIFFERENCE:
            pixels = _top(diff.var(axis=0))
            b, share = first_component(diff[:, pixels])
            if share >= MIN_SHARE:
                pattern = ChestProjection(pixels, b, "pair", share)
    if pattern is None:
        source = "control" if "control" in x else next(iter(x))
        pixels = _top(x[source].var(axis=0))
        b, share = first_component(x[source][:, pixels])
        pattern = ChestProjection(pixels, b, f"single:{source}", share)
    pattern = ChestProjection(pattern.pixels, pattern.weights, pattern.source, pattern.share)
    # matched filter: the variance each pixel has besides the breathing, in every video
    rest = []
    for y in x.values():
        y = y[:, pattern.pixels] - y[:, pattern.pixels].mean(axis=0)
        rest.append(y - np.outer(y @ pattern.weights, pattern.weights))
    var = np.concatenate(rest).var(axis=0)
    positive = var[var > 1e-9]
    eps = float(np.median(positive)) * 0.1 if positive.size else 1.0
    w = pattern.weights / (var + eps)
    norm = float(np.linalg.norm(w))
    if norm > 0:
        pattern.weights = w / norm
    return pattern


def smooth(s: np.ndarray, frames: int = SMOOTH) -> np.ndarray:
    """Moving average over ``frames`` frames (4: cancels any 2- or 4-frame rhythm of the codec)."""
    if frames <= 1 or len(s) < frames:
        return np.asarray(s, dtype=np.float64).copy()
    return ndimage.uniform_filter1d(np.asarray(s, dtype=np.float64), frames, mode="nearest")


def speed(s: np.ndarray, fps: float, window: float = SPEED_WINDOW) -> np.ndarray:
    """|ds/dt| by a straight-line fit over ``window`` seconds around each frame."""
    n = max(3, int(round(window * fps)) | 1)
    if len(s) < n:
        return np.abs(np.gradient(s)) * fps
    return np.abs(signal.savgol_filter(s, n, 1, deriv=1, delta=1.0 / fps, mode="interp"))


# ----- measures ----------------------------------------------------------------------------
@dataclass
class Rate:
    bpm: float | None
    method: str  # "cycles (n troughs, m peaks)", "half cycle", or why none
    troughs: list[float] = field(default_factory=list)
    peaks: list[float] = field(default_factory=list)


def extrema(t: np.ndarray, s: np.ndarray, prominence: float) -> tuple[list[float], list[float]]:
    """Times of the troughs and peaks of ``s`` (sub-frame, by a parabola through 3 samples)."""
    out = []
    for sig in (-s, s):
        idx, _ = signal.find_peaks(sig, prominence=prominence)
        times = []
        dt = t[1] - t[0] if len(t) > 1 else 1.0
        for i in idx:
            if 0 < i < len(s) - 1:
                a, b, c = sig[i - 1], sig[i], sig[i + 1]
                den = a - 2 * b + c
                off = 0.5 * (a - c) / den if den != 0 else 0.0
                times.append(float(t[i] + np.clip(off, -0.5, 0.5) * dt))
            else:
                times.append(float(t[i]))
        out.append(times)
    return out[0], out[1]


def measure_rate(t: np.ndarray, s: np.ndarray, start: float | None, share: float | None) -> Rate:
    """The breathing rate of ``s`` from ``start`` (a little before it) to the end."""
    if start is None:
        return Rate(None, "no steady breathing to the end")
    # extrema of the whole signal (their prominence needs the context), kept from the start on
    sel = t >= start
    if sel.sum() < 5:
        return Rate(None, "steady breathing too short")
    rng = float(s[sel].max() - s[sel].min())
    if rng <= 0:
        return Rate(None, "no motion")
    troughs, peaks = extrema(t, s, PROMINENCE * rng)
    troughs = [x for x in troughs if x >= start - EDGE_SLACK]
    peaks = [x for x in peaks if x >= start - EDGE_SLACK]
    diffs = list(np.diff(troughs)) + list(np.diff(peaks))
    if diffs:
        period = float(np.mean(diffs))
        return Rate(60.0 / period, f"cycles ({len(troughs)} troughs, {len(peaks)} peaks)", troughs, peaks)
    if troughs and peaks and share:
        a, b = troughs[0], peaks[0]
        half = abs(b - a)
        period = half / share if a < b else half / (1 - share)
        return Rate(60.0 / period, "half cycle", troughs, peaks)
    return Rate(None, "less than half a breath visible", troughs, peaks)


def still_periods(
    t: np.ndarray, s: np.ndarray, fps: float, min_length: float = MIN_STILL
) -> list[tuple[float, float]]:
    """Stretches where the signal (volume units) moves slower than :data:`STILL_SPEED`."""
    if len(s) < 3:
        return []
    return runs(t, speed(smooth(s), fps) < STILL_SPEED, min_length)


# ----- one video alone: what a participant sees ---------------------------------------------
NOISE_FACTOR = 3.0  # a pixel counts as moving when its temporal std exceeds this × the codec noise
MIN_MOVING = 0.15  # grey levels: ... and at least this much
MIN_BREATH_SHARE = 0.5  # of the chest region's motion (variance) the breathing must explain
SINGLE_RATE_CYCLES = 1.5  # breaths of the steady layer the video must show for its rate to be checked
RATE_RANGE = (4.0, 90.0)  # breaths/min searched by the periodogram
RATE_STEP = 0.02  # breaths/min: the periodogram's grid
OUTLINE = 0.3  # of the band's 99th-percentile gradient: where a pixel counts as an outline
OUTLINE_QUANTILE = 99  # the outlines' motion is reported where they move most (this percentile)
MAX_SUSPENDED_MOTION = 0.5  # a suspension's chest motion at most this share of the breathing's
SUSPENSION_MARGIN = 0.15  # s: the ends of a suspension left out (the volume turns there)


@dataclass
class Single:
    """One video's chest region measured alone (nothing subtracted): see :func:`single_video`.

    share: the breathing's share of the chest region's motion (variance explained by the
    pattern's morph weights). rate: the main motion's rate (breaths/min, the first principal
    component's periodogram over the steady stretch), ``None`` where the pattern has no steady
    rate; rate_checked: the stretch shows ≥ :data:`SINGLE_RATE_CYCLES` breaths of it.
    main: the first principal component of the whole video, least-squares fitted to the
    expected volume (volume units) — what moves most, as a participant sees it; main_r: its
    correlation with the expected volume. breath_px: the outlines' motion per 10 % of volume
    (video pixels); sway_px: the outlines' motion besides the breathing (1–99 % range, video
    pixels). suspended: per suspension (start, end, chest motion during it over the
    breathing's).
    """

    share: float
    rate: float | None
    rate_checked: bool
    rate_note: str
    main: np.ndarray
    main_r: float
    breath_px: float | None
    sway_px: float | None
    breath_range_px: float | None
    suspended: list[tuple[float, float, float]]
    moving: int

    def to_json(self) -> dict:
        return {
            "breathing_share": _r(self.share),
            "rate": _r(self.rate, 2),
            "rate_checked": self.rate_checked,
            "rate_note": self.rate_note,
            "main_r": _r(self.main_r),
            "breath_px_per_10pct": _r(self.breath_px),
            "breath_range_px": _r(self.breath_range_px),
            "sway_px": _r(self.sway_px),
            "suspensions": [{"start": a, "end": b, "motion": _r(m)} for a, b, m in self.suspended],
            "moving_pixels": self.moving,
        }


def codec_noise(x: np.ndarray) -> float:
    """The grey-level noise of a pixel from one frame to the next (median over the pixels of
    the second difference's std / √6: smooth motion hardly has one, noise does)."""
    if len(x) < 3:
        return 0.0
    d2 = x[2:] - 2 * x[1:-1] + x[:-2]
    return float(np.median(d2.std(axis=0))) / math.sqrt(6.0)


def periodogram_rate(
    t: np.ndarray, s: np.ndarray, lo: float = RATE_RANGE[0], hi: float = RATE_RANGE[1]
) -> tuple[float | None, np.ndarray, np.ndarray]:
    """The rate (breaths/min) of the sinusoid that best fits ``s`` besides a straight line
    (least squares at every rate of a fine grid: a periodogram that is right with few cycles),
    with the grid and each rate's explained share of the detrended signal."""
    rates = np.arange(lo, hi + RATE_STEP / 2, RATE_STEP)
    if len(s) < 8 or np.std(s) == 0:
        return None, rates, np.zeros_like(rates)
    tc = t - t.mean()
    base = np.stack([np.ones_like(tc), tc], axis=1)
    q, _ = np.linalg.qr(base)
    r = s - q @ (q.T @ s)
    total = float(r @ r)
    if total <= 0:
        return None, rates, np.zeros_like(rates)
    w = 2 * np.pi * rates[:, None] / 60.0 * tc[None, :]
    c, si = np.cos(w), np.sin(w)
    # project out the line from the sinusoids too, then solve the 2×2 normal equations per rate
    c = c - (c @ q) @ q.T
    si = si - (si @ q) @ q.T
    a11, a22, a12 = (c * c).sum(1), (si * si).sum(1), (c * si).sum(1)
    b1, b2 = c @ r, si @ r
    det = a11 * a22 - a12 * a12
    ok = det > 1e-12 * np.maximum(a11 * a22, 1e-30)
    power = np.zeros_like(rates)
    power[ok] = (a22[ok] * b1[ok] ** 2 - 2 * a12[ok] * b1[ok] * b2[ok] + a11[ok] * b2[ok] ** 2) / det[ok]
    power /= total
    return float(rates[int(np.argmax(power))]), rates, power


def motion_speed(x: np.ndarray, fps: float) -> np.ndarray:
    """The chest region's speed per frame: RMS over the pixels of d(grey)/dt (grey levels/s,
    by a straight-line fit over :data:`SPEED_WINDOW` s)."""
    n = max(3, int(round(SPEED_WINDOW * fps)) | 1)
    if len(x) < n:
        return np.zeros(len(x))
    d = signal.savgol_filter(x, n, 1, deriv=1, delta=1.0 / fps, axis=0, mode="interp")
    return np.sqrt(np.mean(d * d, axis=1))


def single_video(
    frames: np.ndarray,
    info: VideoInfo,
    ex: Expected,
    weights: np.ndarray | None = None,
    region: Region | None = None,
) -> Single:
    """Measure one video's chest region from its own pixels, with nothing subtracted.

    frames: the video's prepared frames (:func:`prepare`); ex: what it should show;
    weights: the pattern's morph weights per frame (columns), default the volume; region: the
    chest region (:func:`chest_regions`: between the shoulders, from the base of the neck
    down), default the band.

    1. The **moving pixels** of the region: temporal std above :data:`NOISE_FACTOR` × the codec
       noise (:func:`codec_noise`) and :data:`MIN_MOVING` grey levels.
    2. **The breathing's share** of their motion: the variance the morph weights explain by
       least squares (the targets move the mesh linearly with their weights, and a blurred edge
       that moves by less than its ramp changes its pixels linearly), over the total variance.
       Everything else in the band — idle sway, arms, face, head — is the rest.
    3. **The main motion**: the first principal component of the moving pixels over the whole
       video, fitted to the expected volume for plotting; over the steady stretch (from the
       steady layer's start) its first component's rate by a fine periodogram
       (:func:`periodogram_rate`), checked where that stretch shows ≥ :data:`SINGLE_RATE_CYCLES`
       breaths.
    4. **Outlines**: where the mean frame's gradient is ≥ :data:`OUTLINE` of its 99th
       percentile in the band (the silhouette and the inner outlines, the arms against the
       torso), each pixel's motion is its grey change over its gradient (normal flow): the
       breathing's per 10 % of volume (the regression slope) and the rest's 1–99 % range, each
       at the :data:`OUTLINE_QUANTILE` th percentile of the outline pixels, in video pixels.
    5. **Suspensions**: the band's RMS speed (:func:`motion_speed`) during each suspension
       (less :data:`SUSPENSION_MARGIN` at each end) over its median while the pattern breathes
       (faster than :data:`ALLOWED_SPEED`).
    """
    n = min(len(frames), len(ex.t))
    t, v = ex.t[:n], ex.volume[:n]
    rows, cols = region_slices(frames.shape[1:], region)
    x = frames[:n, rows, cols].reshape(n, -1).astype(np.float64)
    w = (v[:, None] if weights is None else np.asarray(weights, dtype=np.float64)[:n]).copy()
    x -= x.mean(axis=0)
    noise = codec_noise(x)
    std = x.std(axis=0)
    moving = std > max(MIN_MOVING, NOISE_FACTOR * noise)
    xm = x[:, moving]
    # 2. the breathing's share
    w = w - w.mean(axis=0)
    keep = w.std(axis=0) > 1e-9
    share = 0.0
    if xm.size and keep.any():
        q, _ = np.linalg.qr(w[:, keep])
        fit = q.T @ xm
        total = float((xm * xm).sum())
        share = float((fit * fit).sum()) / total if total > 0 else 0.0
    # 3. the main motion
    main = np.zeros(n)
    main_r = 0.0
    rate, rate_checked, note = None, False, "no steady breathing to the end"
    if xm.shape[1] >= 1 and n >= 3:
        pc, _ = first_component(xm)
        s = xm @ pc
        vc = v - v.mean()
        if np.std(s) > 0 and np.std(vc) > 0:
            main_r = float(np.corrcoef(s, vc)[0, 1])
            k = float(s @ vc) / float(s @ s)
            main = s * k + v.mean()
            main_r = abs(main_r)
        if ex.rate is not None and ex.steady_start is not None:
            sel = t >= ex.steady_start - EDGE_SLACK
            span = float(t[sel][-1] - t[sel][0]) if sel.sum() > 1 else 0.0
            cycles = span * ex.rate / 60.0
            if sel.sum() >= 8:
                ys = xm[sel] - xm[sel].mean(axis=0)
                pc2, _ = first_component(ys)
                rate, _, _ = periodogram_rate(t[sel], ys @ pc2)
                rate_checked = cycles >= SINGLE_RATE_CYCLES
                note = f"{cycles:.1f} breaths of the steady layer"
            else:
                note = "steady breathing too short"
    # 4. outlines
    breath_px = sway_px = range_px = None
    scale = info.size[1] / frames.shape[1] if frames.shape[1] else 1.0
    mean = frames[:n, rows, cols].mean(axis=0)
    gy, gx = np.gradient(mean.astype(np.float64))
    g = np.hypot(gx, gy).ravel()
    vc = v - v.mean()
    if g.size and np.percentile(g, 99) > 0 and float(vc @ vc) > 0:
        edge = g >= OUTLINE * float(np.percentile(g, 99))
        if edge.any():
            xe = x[:, edge]
            slope = (vc @ xe) / float(vc @ vc)  # grey per unit volume
            rest = xe - np.outer(vc, slope)
            lo, hi = np.percentile(rest, [1, 99], axis=0)
            breath_px = float(np.percentile(np.abs(slope) / g[edge], OUTLINE_QUANTILE)) * 0.1 * scale
            sway_px = float(np.percentile((hi - lo) / g[edge], OUTLINE_QUANTILE)) * scale
            range_px = breath_px * 10 * spread(v)
    # 5. suspensions
    suspended = []
    if ex.suspensions and xm.size:
        sp = motion_speed(xm, info.fps)
        breathing = speed(smooth(v), info.fps) >= ALLOWED_SPEED
        ref = float(np.median(sp[breathing])) if breathing.any() else 0.0
        for a, b in ex.suspensions:
            inside = (t >= a + SUSPENSION_MARGIN) & (t <= b - SUSPENSION_MARGIN)
            ratio = float(sp[inside].mean()) / ref if inside.any() and ref > 0 else math.nan
            suspended.append((a, b, ratio))
    return Single(
        share,
        rate,
        rate_checked,
        note,
        main,
        main_r,
        breath_px,
        sway_px,
        range_px,
        suspended,
        int(moving.sum()),
    )


def single_checks(one: Single, ex: Expected) -> list[Check]:
    """The checks of a video measured alone: the breathing's share of the chest region's
    motion ≥ :data:`MIN_BREATH_SHARE`; the main motion's rate within ±:data:`RATE_TOLERANCE`
    of the steady layer's where the video shows ≥ :data:`SINGLE_RATE_CYCLES` breaths of it;
    each suspension's motion ≤ :data:`MAX_SUSPENDED_MOTION` of the breathing's."""
    checks = [
        Check(
            "alone: share",
            one.share >= MIN_BREATH_SHARE,
            f"the breathing is {one.share:.0%} of the chest region's motion (≥ {MIN_BREATH_SHARE:.0%})",
        )
    ]
    if ex.rate is None:
        checks.append(Check("alone: rate", True, "no steady breathing at the end: not checked"))
    elif not one.rate_checked or one.rate is None:
        checks.append(
            Check(
                "alone: rate",
                True,
                f"not checked ({one.rate_note}, < {SINGLE_RATE_CYCLES:g})"
                + ("" if one.rate is None else f": {one.rate:.1f} breaths/min"),
            )
        )
    else:
        d = one.rate - ex.rate
        checks.append(
            Check(
                "alone: rate",
                abs(d) <= RATE_TOLERANCE,
                f"main motion {one.rate:.1f} breaths/min, expected {ex.rate:.1f} ± {RATE_TOLERANCE:g}",
            )
        )
    for a, b, m in one.suspended:
        checks.append(
            Check(
                "alone: suspension",
                math.isfinite(m) and m <= MAX_SUSPENDED_MOTION,
                f"{a:.2f}–{b:.2f} s: the chest region moves {m:.0%} as fast as while breathing "
                f"(≤ {MAX_SUSPENDED_MOTION:.0%})",
            )
        )
    return checks


# ----- the verdicts -------------------------------------------------------------------------
@dataclass
class Check:
    name: str
    ok: bool
    detail: str


@dataclass
class Result:
    """One video's measures, its expectations and the checks."""

    path: Path
    state: str
    condition: str
    info: VideoInfo
    seconds: float
    pattern_source: str
    signal: np.ndarray
    rate: Rate
    expected_rate: float | None
    amplitude: float | None
    expected_amplitude: float | None
    still: list[tuple[float, float]]
    suspensions: list[tuple[float, float]]
    shape_r: float
    checks: list[Check]
    expect: Expected
    work_shape: tuple[int, int] | None = None  # the analysed frames' size
    raw_pattern: ChestProjection | None = None  # the pair's own pattern (before the matched filter)
    single: Single | None = None  # the video measured alone (nothing subtracted)
    single_region: Region | None = None  # where (the manifest's chest region; None: the band)

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    def to_json(self) -> dict:
        return {
            "file": self.path.name,
            "state": self.state,
            "condition": self.condition,
            "presets": self.expect.presets,
            "ok": self.ok,
            "seconds": self.seconds,
            "fps": self.info.fps,
            "size": list(self.info.size),
            "pattern": self.pattern_source,
            "rate": _r(self.rate.bpm),
            "rate_method": self.rate.method,
            "expected_rate": _r(self.expected_rate),
            "amplitude": _r(self.amplitude),
            "expected_amplitude": _r(self.expected_amplitude),
            "still": [list(x) for x in self.still],
            "suspensions": [list(x) for x in self.suspensions],
            "shape_r": _r(self.shape_r),
            "single": None if self.single is None else self.single.to_json(),
            "single_region": None if self.single_region is None else list(self.single_region),
            "checks": [{"check": c.name, "ok": c.ok, "detail": c.detail} for c in self.checks],
        }


def _r(x: float | None, digits: int = 3) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), digits)


def find_videos(folder: Path) -> dict[str, dict[str, Path]]:
    """``{state: {condition: path}}`` of the folder's ``<state>_<condition>.mp4`` files."""
    folder = Path(folder)
    if not folder.is_dir():
        raise RenderError(f"{folder}: not a folder")
    found: dict[str, dict[str, Path]] = {}
    for p in sorted(folder.iterdir()):
        m = NAME.match(p.name)
        if m and m["state"] in STATES:
            found.setdefault(m["state"], {})[m["condition"]] = p
    return {s: found[s] for s in STATES if s in found}


def verify_state(
    name: str,
    paths: dict[str, Path],
    *,
    allow_short: bool = False,
    borrow=None,
    regions: dict[str, Region] | None = None,
    presets: str = DEFAULT_PRESETS,
) -> list[Result]:
    """Measure and check the videos (one or both conditions) of one state.

    borrow: ``borrow(shape)`` gives another state's pair pattern for frames of that shape (or
    None), used when this state has no pair of its own. regions: per file name, the chest
    region each video is measured alone on (:func:`chest_regions`). presets: the preset set
    the videos show.
    """
    infos, prepared = {}, {}
    for cond in CONDITIONS:
        if cond in paths:
            infos[cond], frames = read_video(paths[cond])
            if len(frames) >= 3:
                prepared[cond] = prepare(frames)
    if not infos:
        return []
    shapes = {f.shape[1:] for f in prepared.values()}
    if len(shapes) > 1:  # two sizes: they cannot share a pattern; keep the control's
        prepared = {c: f for c, f in prepared.items() if c == "control"}
    x = {c: band(f) for c, f in prepared.items()}
    shape = next(iter(prepared.values())).shape[1:] if prepared else None
    own = pair_pattern(x)
    base = own
    if own is None and borrow and shape:
        other = borrow(shape)
        if other is not None:
            base = ChestProjection(other.pixels, other.weights, "borrowed", other.share)
    pattern = find_pattern(x, base) if x else None
    signals = {c: pattern.signal(y) for c, y in x.items()} if pattern else {}
    if signals:  # orientation: inspiration grows the body's silhouette
        areas = {c: body_area(f) for c, f in prepared.items()}
        if len(signals) == 2 and pattern.source == "pair":  # compared on the pair's difference,
            m = min(len(signals["control"]), len(signals["expressive"]))  # where idle cancels
            a = areas["expressive"][:m] - areas["control"][:m]
            b = signals["expressive"][:m] - signals["control"][:m]
        else:
            a = np.concatenate([v - v.mean() for v in areas.values()])
            b = np.concatenate([v - v.mean() for v in signals.values()])
        if np.std(a) > 0 and np.std(b) > 0 and np.corrcoef(a, b)[0, 1] < 0:
            signals = {c: -v for c, v in signals.items()}
    expects = {c: expected(name, c, infos[c].frames / infos[c].fps, infos[c].fps, presets) for c in infos}
    # calibration to volume units: by the control (5–25 %) when there is one
    scale = None
    if "control" in signals and spread(signals["control"]) > 0:
        scale = expects["control"].range / spread(signals["control"])
    results = []
    for cond in CONDITIONS:
        if cond not in infos:
            continue
        info, ex = infos[cond], expects[cond]
        sig = signals.get(cond)
        if sig is not None and spread(sig) > 0:
            k = scale if scale is not None else ex.range / spread(sig)
            vol = (sig - np.percentile(sig, 1)) * k + float(np.percentile(ex.volume, 1))
        else:
            vol = np.zeros(len(ex.t))
        results.append(
            _judge(
                name,
                cond,
                paths[cond],
                info,
                ex,
                vol,
                sig,
                signals.get("control"),
                expects.get("control"),
                pattern,
                allow_short,
            )
        )
    for r in results:
        r.work_shape, r.raw_pattern = shape, own
        if r.condition in prepared:
            ex = expects[r.condition]
            region = (regions or {}).get(r.path.name)
            r.single = single_video(prepared[r.condition], r.info, ex, ex.weights, region)
            r.single_region = region
            r.checks.extend(single_checks(r.single, ex))
    return results


def _judge(
    name: str,
    cond: str,
    path: Path,
    info: VideoInfo,
    ex: Expected,
    vol: np.ndarray,
    raw_signal: np.ndarray | None,
    control_signal: np.ndarray | None,
    control_ex: Expected | None,
    pattern: ChestProjection | None,
    allow_short: bool,
) -> Result:
    checks: list[Check] = []
    stim = state(name, ex.presets)
    n = min(len(vol), len(ex.t))
    t, vol, want = ex.t[:n], vol[:n], ex.volume[:n]
    seconds = info.frames / info.fps if info.fps else 0.0
    # the file
    playable = info.codec == "h264" and info.pix_fmt.startswith("yuv420p") and info.faststart
    checks.append(
        Check(
            "file",
            playable,
            f"{info.codec}, {info.pix_fmt.split('(')[0]}, "
            + ("moov first" if info.faststart else "moov after mdat (no faststart)"),
        )
    )
    full = abs(seconds - stim.duration) <= 0.5 / info.fps
    longer = seconds > stim.duration + 0.5 / info.fps
    checks.append(
        Check(
            "length",
            not longer and (full or allow_short),
            f"{seconds:.2f} s of {stim.duration:g} s" + ("" if full else " (a part)"),
        )
    )
    if raw_signal is None or pattern is None or np.std(raw_signal) == 0:
        checks.append(Check("breathing", False, "no motion found in the chest region"))
        return Result(
            path,
            name,
            cond,
            info,
            seconds,
            pattern.source if pattern else "-",
            vol,
            Rate(None, "no signal"),
            ex.rate,
            None,
            None,
            [],
            ex.suspensions,
            0.0,
            checks,
            ex,
        )
    # shape
    r = float(np.corrcoef(vol, want)[0, 1]) if np.std(want) > 0 and np.std(vol) > 0 else 0.0
    checks.append(Check("shape", r >= MIN_SHAPE_R, f"r = {r:.2f} with the expected volume (≥ {MIN_SHAPE_R})"))
    # rate
    rate = measure_rate(t, smooth(vol), ex.steady_start, ex.share)
    ideal = measure_rate(t, smooth(want), ex.steady_start, ex.share)
    if ex.rate is None:
        checks.append(Check("rate", True, "no steady breathing at the end: not checked"))
    elif rate.bpm is None:
        measurable = ideal.bpm is not None
        checks.append(
            Check(
                "rate",
                not measurable,
                f"not measured: {rate.method}" + (" (the pattern shows it)" if measurable else ""),
            )
        )
    else:
        d = rate.bpm - ex.rate
        checks.append(
            Check(
                "rate",
                abs(d) <= RATE_TOLERANCE,
                f"{rate.bpm:.1f} breaths/min ({rate.method}), expected {ex.rate:.1f} ± {RATE_TOLERANCE:g}",
            )
        )
    # still periods
    still = still_periods(t, vol, info.fps)
    ideal_still = still_periods(t, want, info.fps)  # what this instrument sees on the pattern itself
    for sus in ex.suspensions:
        covered = sum(overlap(sus, x) for x in still)
        visible = sum(overlap(sus, x) for x in ideal_still)
        checks.append(
            Check(
                "suspension",
                covered >= MIN_COVER * visible,
                f"{sus[0]:.2f}–{sus[1]:.2f} s: still for {covered:.2f} s "
                f"(the pattern itself: {visible:.2f} s)",
            )
        )
    # where the pattern itself is (nearly) still, as this instrument sees it, stillness is allowed
    allowed = runs(t, speed(smooth(want), info.fps) < ALLOWED_SPEED, 0.1)
    for x in still:
        inside = sum(overlap(x, y) for y in allowed)
        if inside < 0.5 * (x[1] - x[0]):
            checks.append(
                Check("stillness", False, f"still {x[0]:.2f}–{x[1]:.2f} s where the pattern breathes")
            )
    # amplitude relative to the control
    amp = want_amp = None
    if control_signal is not None and control_ex is not None and spread(control_signal) > 0:
        amp = spread(raw_signal) / spread(control_signal)
        want_amp = ex.range / control_ex.range
        if cond == "expressive":
            q = amp / want_amp if want_amp > 0 else math.inf
            checks.append(
                Check(
                    "amplitude",
                    1 / AMPLITUDE_FACTOR <= q <= AMPLITUDE_FACTOR,
                    f"{amp:.2f}× the control, expected {want_amp:.2f}× (within ×{AMPLITUDE_FACTOR:g})",
                )
            )
    return Result(
        path,
        name,
        cond,
        info,
        seconds,
        pattern.source,
        vol,
        rate,
        ex.rate,
        amp,
        want_amp,
        still,
        ex.suspensions,
        r,
        checks,
        ex,
    )


def verify_folder(
    folder: str | Path,
    *,
    allow_short: bool = False,
    states: list[str] | None = None,
    progress=None,
    presets: str | None = None,
) -> list[Result]:
    """Verify every ``<state>_<condition>.mp4`` in ``folder``; :class:`RenderError` if none.

    presets: the preset set the videos show; default the manifest's (:func:`folder_presets`);
    a set that is not the manifest's is an error. States whose two videos do not differ (or
    that lack one) are measured last, with the breathing pattern of another state's pair (of
    the same frame size) when there is one.
    """
    recorded = folder_presets(Path(folder))
    if presets is not None:
        try:
            check_presets(presets)
        except UnknownNameError as error:
            raise RenderError(str(error)) from None
        if (Path(folder) / "manifest.json").is_file() and presets != recorded:
            raise RenderError(
                f"{folder}: its manifest.json says the videos show the {recorded} presets, not {presets}"
            )
    presets = presets or recorded
    videos = find_videos(Path(folder))
    regions = chest_regions(Path(folder))
    if states:
        videos = {s: v for s, v in videos.items() if s in states}
    if not videos:
        raise RenderError(f"{folder}: no <state>_<condition>.mp4 videos to verify")
    patterns: dict[tuple[int, int], ChestProjection] = {}
    results: dict[str, list[Result]] = {}
    later = []
    for name, paths in videos.items():
        if progress:
            progress(name)
        rs = verify_state(name, paths, allow_short=allow_short, regions=regions, presets=presets)
        if rs and rs[0].pattern_source == "pair":
            for r in rs:
                patterns.setdefault(r.work_shape, r.raw_pattern)
            results[name] = rs
        else:
            later.append(name)
    for name in later:
        results[name] = verify_state(
            name,
            videos[name],
            allow_short=allow_short,
            borrow=patterns.get,
            regions=regions,
            presets=presets,
        )
    return [r for name in videos for r in results[name]]


# ----- reports ------------------------------------------------------------------------------
def _periods(xs: list[tuple[float, float]]) -> str:
    return ", ".join(f"{a:.1f}–{b:.1f}" for a, b in xs) or "—"


def _single_cells(one: Single | None) -> tuple[str, str, str, str, str]:
    if one is None:
        return ("—",) * 5
    rate = "—" if one.rate is None else f"{one.rate:.1f}" + ("" if one.rate_checked else "*")
    px = "—" if one.breath_px is None else f"{one.breath_px:.2f}"
    sway = "—" if one.sway_px is None else f"{one.sway_px:.2f}"
    sus = ", ".join(f"{m:.0%}" for _, _, m in one.suspended) or "—"
    return rate, f"{one.share:.0%}", px, sway, sus


def table(results: list[Result]) -> str:
    head = (
        "video",
        "length",
        "rate/bpm (want)",
        "amp×ctrl (want)",
        "still s (suspensions)",
        "shape r",
        "alone: rate",
        "share",
        "px/10%",
        "sway px",
        "susp. motion",
        "result",
    )
    rows = []
    for r in results:
        rate = "—" if r.rate.bpm is None else f"{r.rate.bpm:.1f}"
        want = "—" if r.expected_rate is None else f"{r.expected_rate:.0f}"
        amp = "—" if r.amplitude is None else f"{r.amplitude:.2f}"
        wamp = "—" if r.expected_amplitude is None else f"{r.expected_amplitude:.2f}"
        failed = [c for c in r.checks if not c.ok]
        verdict = "ok" if not failed else "FAIL: " + "; ".join(f"{c.name}: {c.detail}" for c in failed)
        rows.append(
            (
                r.path.name,
                f"{r.seconds:.1f} s",
                f"{rate} ({want})",
                f"{amp} ({wamp})",
                f"{_periods(r.still)} ({_periods(r.suspensions)})",
                f"{r.shape_r:.2f}",
                *_single_cells(r.single),
                verdict,
            )
        )
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(head[:-1])]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head[:-1], widths, strict=True)) + "  " + head[-1]]
    for row in rows:
        lines.append("  ".join(c.ljust(w) for c, w in zip(row[:-1], widths, strict=True)) + "  " + row[-1])
    n_ok = sum(r.ok for r in results)
    lines.append(
        "alone: each video by itself, nothing subtracted — the main motion's rate (* not checked: "
        "too few breaths), the breathing's share of the chest region's motion, the outlines' "
        "motion per 10 % of volume and besides the breathing (video pixels), the chest's motion "
        "in each suspension relative to its breathing"
    )
    lines.append(f"{n_ok} of {len(results)} videos show what their pattern says")
    return "\n".join(lines)


def to_json(results: list[Result]) -> str:
    return json.dumps({"ok": all(r.ok for r in results), "videos": [r.to_json() for r in results]}, indent=2)


def plot_results(results: list[Result], folder: str | Path) -> list[Path]:
    """One PNG per state: the measured breathing signal (volume units) over the expected volume,
    still periods shaded, the expected suspensions hatched."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    by_state: dict[str, list[Result]] = {}
    for r in results:
        by_state.setdefault(r.state, []).append(r)
    written = []
    for name, rs in by_state.items():
        fig = Figure(figsize=(11, 2.6 * len(rs)), dpi=100, layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(len(rs), 1, squeeze=False)[:, 0]
        for ax, r in zip(axes, rs, strict=True):
            n = min(len(r.signal), len(r.expect.t))
            ax.plot(
                r.expect.t[:n],
                r.expect.volume[:n] * 100,
                color="0.55",
                lw=1.4,
                ls="--",
                label="expected volume",
            )
            ax.plot(
                r.expect.t[:n],
                r.signal[:n] * 100,
                color="C0" if r.condition == "control" else "C1",
                lw=1.8,
                label="measured from the pixels",
            )
            for a, b in r.still:
                ax.axvspan(a, b, color="C2", alpha=0.18, lw=0)
            for a, b in r.suspensions:
                ax.axvspan(a, b, fill=False, hatch="//", edgecolor="C3", lw=0)
            for tt in r.rate.troughs:
                ax.axvline(tt, color="0.7", lw=0.6, ls=":")
            rate = "—" if r.rate.bpm is None else f"{r.rate.bpm:.1f}"
            status = "ok" if r.ok else "FAIL"
            ax.set_title(
                f"{r.path.name}: rate {rate} breaths/min, shape r {r.shape_r:.2f} — {status}",
                loc="left",
                fontsize=10,
            )
            ax.set_ylabel("volume (%)")
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8, frameon=False)
        axes[-1].set_xlabel("time (s)")
        path = folder / f"{name}.png"
        fig.savefig(path, format="png")
        written.append(path)
    return written
