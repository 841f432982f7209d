"""A state baked into a looping clip: key times and the weights the engine gives at them.

    from respira.bake import bake_clip
    clip = bake_clip("panic")                 # the study's stimulus, whole breaths, the face
    clip.times, clip.weights["breathChest"]   # seconds (float32 values), weights in [0, 1]

**What is played.** The state's stimulus as its video plays it (respira.timeline's rules): the
expressive pattern from t = 0, and for the event-driven states (disgust, surprise, startle)
``set_pattern(event, "immediate")`` at exactly ``event_time``; a pattern file plays as it is.

**How long.** At least ``seconds`` (default: the study's video length; 10 s for neutral and
pattern files), then on to the first cycle end — of any layer — where the weights are the ones
of t = 0 (to 1e-9), so the last key equals the first and the loop is seamless:

- steady breathing: a whole number of breaths (panic's 6 s are 6 breaths);
- breath-to-breath irregularity: every linear or sine breath ends at its layer's low depth
  whatever its period and amplitude factors, so the clip holds the engine's own irregular
  breaths (``seed``) and the loop repeats that sequence; a longer ``seconds`` hides the repeat;
- holds and pauses are part of a cycle, so a clip never ends inside one;
- one-shot gestures and patterns that open with a special breath (pain's pause, relief's sigh,
  boredom's yawn, joy's laugh): the clip starts with it and runs on through whole steady breaths
  until the gesture's face has gone, so each loop plays the gesture again;
- event-driven states: the clip is the stimulus (neutral breathing, the event, the reaction,
  the new steady breathing) and loops back to its start; the event face, which the viewer holds,
  is given back over the clip's last breath (a smoothstep), the only place a clip differs from
  the viewer's display;
- a pattern that never comes back to its first weights at a cycle end within the search window
  (``max(60 s, 3 × seconds)`` after ``seconds``) cannot loop: :class:`BakeError`.

**Keys.** A uniform grid at ``fps`` (default 30), the exact time of every engine event
(inspiration onsets and peaks, cycle ends: the corners of linear cycles) and of the event, and
midpoints added where linear interpolation between neighbours misses the engine or the face by
more than :data:`TOLERANCE` — so a LINEAR clip is the engine's curve within that tolerance at any
time, not only at its keys. Times are rounded to float32 (what a glTF file stores) before the
engine is evaluated at them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..breather import IMMEDIATE, TARGETS, Breather
from ..events import CYCLE_END, INSPIRATION_ONSET, Event
from ..library import Affect
from ..pattern import Pattern
from ..timeline import DEFAULT_FPS, check_fps, check_seconds, resolve
from . import face as faces
from .errors import BakeError

#: Largest error of linear interpolation between keys against the engine and the face.
TOLERANCE = 1e-4
#: Most keys a clip may have (``seconds × fps`` and the refinement together).
MAX_KEYS = 200_000
_MIN_GAP = 1e-3  # s: no refinement below this spacing
_ROUNDS = 12
_PROBES = (0.25, 0.5, 0.75)  # where each interval is checked against its chord
_SAME = 1e-9  # a loop point's weights equal those of t = 0 within this


@dataclass
class Clip:
    """One state's loop.

    name: the animation's name (the state or the pattern's name). times: key times in seconds,
    float32 values, first 0, strictly increasing. weights: per morph-target name (``breathChest``,
    ``breathBelly`` and the ARKit face units the display moves) the value at each key, in [0, 1].
    breaths: inspiration onsets in [0, length). face: the presets shown (empty without a face).
    events: the engine's events before the clip's end. give_back: (begin, end) seconds over
    which an event face is given back before the loop starts over (None: the face is the viewer's
    all along). presets: the preset set of a state's clip (None for patterns outside the study).
    """

    name: str
    times: np.ndarray
    weights: dict[str, np.ndarray]
    breaths: int
    fps: float
    seed: int
    face: tuple[str, ...] = ()
    events: list[Event] = field(default_factory=list)
    give_back: tuple[float, float] | None = None
    presets: str | None = None

    @property
    def length(self) -> float:
        return float(self.times[-1])

    @property
    def targets(self) -> tuple[str, ...]:
        return tuple(self.weights)


class Stage:
    """A stimulus replayed by a fresh breather at increasing times (the event applied at exactly
    its time): the one place the engine is asked, by the bake and by its tests."""

    def __init__(self, subject: str | Affect | Pattern, *, seed: int = 0) -> None:
        self.name, self.pattern, self.stim = resolve(subject)
        self.seed = seed
        self.event = self.stim.event if self.stim else None
        self.event_time = self.stim.event_time if self.stim and self.event is not None else None

    def run(self, times: np.ndarray) -> tuple[np.ndarray, list[Event]]:
        """Weights (one row per time, columns ``TARGETS``) at ``times`` (non-decreasing), and the
        events up to the last time."""
        b = Breather(self.pattern, seed=self.seed)
        events = b.drain_events()
        out = np.empty((len(times), len(TARGETS)))
        pending = self.event_time is not None
        for i, t in enumerate(np.asarray(times, float).tolist()):
            if pending and self.event_time <= t:  # type: ignore[operator]
                b.update(max(0.0, self.event_time - b.time))  # type: ignore[operator]
                b.set_pattern(self.event, IMMEDIATE)  # type: ignore[arg-type]
                pending = False
            b.update(max(0.0, t - b.time))
            events.extend(b.drain_events())
            w = b.weights()
            out[i] = [w[k] for k in TARGETS]
        return out, events

    def events_until(self, horizon: float, step: float = 0.5) -> list[Event]:
        """Every engine event with time ≤ horizon (exact times: independent of ``step``)."""
        n = max(1, math.ceil(horizon / step))
        _, events = self.run(np.minimum(np.arange(n + 1) * step, horizon))
        return events


def _f32(t: np.ndarray) -> np.ndarray:
    return np.unique(np.asarray(t, np.float32)).astype(float)


def bake_clip(
    subject: str | Affect | Pattern,
    *,
    seconds: float | None = None,
    fps: float = DEFAULT_FPS,
    seed: int = 0,
    face: bool = True,
    presets: dict[str, dict[str, float]] | None = None,
    name: str | None = None,
) -> Clip:
    """The looping clip of a state (``"neutral"``, one of the 14) or a pattern (module doc).

    seconds: the least length (default: the study's video length, 10 s otherwise). fps: keys per
    second of the grid. seed: the breather's (irregularity). face: bake the facial display (needs
    ``presets``: spec/faces.json's, name → {ARKit unit: weight}). name: the clip's name.
    """
    stage = Stage(subject, seed=seed)
    stim = stage.stim
    least = seconds if seconds is not None else (stim.duration if stim else 10.0)
    least = check_seconds(least, "seconds")
    fps = check_fps(fps, "fps")
    if least * fps > MAX_KEYS:
        raise BakeError(f"seconds × fps: {least:g} × {fps:g} is over {MAX_KEYS} keys per clip")
    horizon = min(3600.0, least + max(60.0, 3 * least))
    events = stage.events_until(horizon)
    first, _ = stage.run(np.zeros(1))
    tracks = faces.tracks(stim, events) if face and presets else []
    if stage.event_time is not None and any(tr.kind == "event" for tr in tracks):
        least = max(least, stage.event_time + max(faces.ONSET.values()))
    end = _loop_end(stage, events, first[0], least, tracks, horizon)
    events = [e for e in events if e.time < end]
    tracks = [tr for tr in tracks if tr.start < end]
    give_back = _give_back(tracks, events, end)

    def values(t: np.ndarray) -> dict[str, np.ndarray]:
        w, _ = stage.run(t)
        out = {k: w[:, i] for i, k in enumerate(TARGETS)}
        units = faces.face_units(tracks, presets or {}, t, {i: g(t) for i, g in give_back.items()})
        out.update(units)
        return out

    corners = [e.time for e in events] + ([stage.event_time] if stage.event_time is not None else [])
    for tr in tracks:
        corners += [tr.start] + (
            [tr.start + tr.gesture.rise, tr.start + tr.gesture.hold] if tr.gesture else []
        )
    grid = np.arange(math.floor(end * fps) + 1) / fps
    times = _f32(np.concatenate([grid, np.clip(corners, 0.0, end), [0.0, end]]))
    times = times[times <= np.float32(end)]
    times, weights = _refine(times, values)
    for k, v in weights.items():  # the loop point: exactly the first key (it is, to 1e-9)
        if abs(v[-1] - v[0]) > 1e-6:
            raise BakeError(f"{stage.name}: {k} ends at {v[-1]:.6g}, not its first {v[0]:.6g}")
        v[-1] = v[0]
    breaths = sum(1 for e in events if e.type == INSPIRATION_ONSET)
    shown = tuple(dict.fromkeys(tr.preset for tr in tracks))
    back = next(iter(give_back.values())).span if give_back else None
    presets = stage.stim.presets if stage.stim else None
    return Clip(name or stage.name, times, weights, breaths, fps, seed, shown, events, back, presets)


def _loop_end(
    stage: Stage, events: list[Event], first: np.ndarray, least: float, tracks, horizon: float
) -> float:
    """The first cycle end ≥ ``least`` (and after every gesture face has gone) whose weights
    are those of t = 0."""
    need = max([least] + [tr.end for tr in tracks if tr.kind == "gesture" and tr.start < least])
    candidates = sorted({e.time for e in events if e.type == CYCLE_END and e.time >= need - 1e-9})
    if candidates:
        w, _ = stage.run(np.array(candidates))
        for t, row in zip(candidates, w, strict=True):
            later = [tr.end for tr in tracks if tr.kind == "gesture" and tr.start < t and tr.end > t]
            if np.max(np.abs(row - first)) <= _SAME and not later:
                return float(t)
    raise BakeError(
        f"{stage.name}: no cycle end between {need:g} s and {horizon:g} s comes back to the weights "
        "of t = 0, so the pattern cannot loop (try another --seconds)"
    )


def _give_back(tracks, events: list[Event], end: float) -> dict:
    """Per event track: a factor 1 → 0 over the clip's last breath (a smoothstep), so that the
    face the viewer holds after the event is neutral again where the loop starts over."""
    onsets = [e.time for e in events if e.type == INSPIRATION_ONSET]
    out = {}
    for i, tr in enumerate(tracks):
        if tr.kind != "event":
            continue
        full = tr.start + faces.ONSET.get(tr.preset, faces.DEFAULT_ONSET)
        begin = max([full] + [t for t in onsets if t < end - 1e-9])
        out[i] = _GiveBack(begin, end)
    return out


@dataclass(frozen=True)
class _GiveBack:
    """A factor 1 → 0 from ``begin`` to ``end`` (seconds), a smoothstep."""

    begin: float
    end: float

    @property
    def span(self) -> tuple[float, float]:
        return (self.begin, self.end)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return 1.0 - faces.smoothstep((np.asarray(t) - self.begin) / max(self.end - self.begin, 1e-3))


def _refine(times: np.ndarray, values) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Split intervals (at their midpoint) where the chord between two keys misses the curve by
    more than half the TOLERANCE at a quarter, the half or three quarters of the interval: the
    half alone misses an S-bend, whose chord crosses the curve there."""
    for _ in range(_ROUNDS):
        a, b = times[:-1], times[1:]
        probes = _f32(np.concatenate([a + (b - a) * f for f in _PROBES]))
        both = _f32(np.concatenate([times, probes]))
        v = values(both)
        key_v = {k: x[np.searchsorted(both, times)] for k, x in v.items()}
        at = np.searchsorted(both, probes)
        lo = np.clip(np.searchsorted(times, probes, side="right") - 1, 0, len(times) - 2)
        frac = (probes - times[lo]) / (times[lo + 1] - times[lo])
        miss = np.zeros(len(probes), bool)
        for k, x in key_v.items():
            chord = x[lo] + (x[lo + 1] - x[lo]) * frac
            miss |= np.abs(v[k][at] - chord) > TOLERANCE / 2
        bad = np.zeros(len(times) - 1, bool)
        bad[lo[miss]] = True
        bad &= (b - a) > _MIN_GAP
        if not bad.any():
            return times, key_v
        times = _f32(np.concatenate([times, (a[bad] + b[bad]) / 2]))
        if len(times) > MAX_KEYS:
            raise BakeError(f"more than {MAX_KEYS} keys are needed for a LINEAR clip")
    return times, values(times)
