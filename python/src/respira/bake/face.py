"""A stimulus' facial display over time, as the viewer stages it (viewer/src/staging.ts).

The rules are the viewer's, so that a baked clip shows the face the study's videos show:

- ``constant``: the preset at its weight all the time;
- ``event``: neutral until the event, then in over :data:`ONSET` s (a smoothstep) and held;
- ``gesture``: the gesture's own timing read off its first layer (:class:`GestureTiming`): in
  with the gesture's inspiration, held through its pause (and laughter's chuckles), out over
  its expiration plus :data:`RELEASE` s; the chuckles pulse the jaw;
- a gesture layer that starts after t = 0 (a pattern file's) brings its face (:data:`GESTURE_FACE`).

Presets are mixed by adding ``weight × unit weight`` per unit and clamping to [0, 1]. The
viewer's idle blinks and joint motion (idle sway, the startle's head pull, laughter's nods) are
staging, not faces: a clip leaves them out. What a loop adds (the event face given back over
the clip's last breath) lives in :mod:`.clip`, not here.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..events import INSPIRATION_ONSET, Event
from ..library import DEFAULT_PRESETS, Affect, gestures
from ..pattern import Layer

#: Seconds an event face takes to come in, by preset (staging.ts ``ONSET``); others 0.3.
ONSET = {"startle": 0.15, "surprise": 0.25, "disgust": 0.5}
DEFAULT_ONSET = 0.3
#: Seconds a gesture's face takes to go after its expiration (staging.ts ``RELEASE``); others 0.4.
RELEASE = {"sigh": 0.4, "yawn": 0.3, "laugh": 0.5, "startle": 1.2}
DEFAULT_RELEASE = 0.4
#: The face preset that shows with each gesture (viewer/src/presets.ts ``GESTURE_FACE``).
GESTURE_FACE = {"sigh": "sigh", "yawn": "yawn", "laugh": "laughter", "startle": "startle"}
JAW = "jawOpen"


def smoothstep(x: np.ndarray) -> np.ndarray:
    """3x² − 2x³ of x clamped to [0, 1]."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


class GestureTiming:
    """A gesture's face timing, read off its first layer (an absolute keyframe or spline cycle).

    rise: seconds to the inspiration peak; hold: end of the hold (seconds); fall: seconds of the
    fall after it; pulses: (start, end) seconds of laughter's chuckles (drops of ≤ 0.16 s).
    """

    def __init__(self, layer: Layer, release: float) -> None:
        c = layer.cycle
        self.layer = layer
        self.T = c.length if c.length is not None else 60.0 / layer.rate
        p1 = c.post_inspiratory_pause
        pulses: list[tuple[float, float]] = []
        for k in range(c.peak_index, len(c.taus) - 1):
            a, b = c.taus[k] * self.T + p1, c.taus[k + 1] * self.T + p1
            if c.shape[k + 1] < c.shape[k] and b - a <= 0.16 and k + 2 < len(c.taus):
                pulses.append((a, b))
        self.pulses = tuple(pulses)
        self.rise = self.T * c.peak
        self.hold = max(self.rise + p1, pulses[-1][1] if pulses else 0.0)
        self.fall = max(0.05, self.T + p1 + c.post_expiratory_pause - self.hold + release)

    @property
    def end(self) -> float:
        """Seconds after its start when the face has gone."""
        return self.hold + self.fall

    def envelope(self, x: np.ndarray) -> np.ndarray:
        """The face's strength x seconds after the gesture started, in [0, 1]."""
        x = np.asarray(x, float)
        rise = np.array([self.layer.cycle.value(v / self.T) for v in np.clip(x, 0.0, self.rise).tolist()])
        a = (x - self.hold) / self.fall
        fall = np.where(a >= 1.0, 0.0, 1.0 - smoothstep(a))
        return np.where(x <= 0.0, 0.0, np.where(x < self.rise, rise, np.where(x <= self.hold, 1.0, fall)))

    def pulse(self, x: np.ndarray) -> np.ndarray:
        """The chuckle pulse at x, in [0, 1] (0 outside the chuckles)."""
        x = np.asarray(x, float)
        out = np.zeros_like(x)
        for a, b in self.pulses:
            inside = (x >= a) & (x < b)
            out = np.where(inside, np.sin(math.pi * (x - a) / (b - a)), out)
        return out


def gesture_timing(name: str, presets: str = DEFAULT_PRESETS) -> GestureTiming | None:
    """The face timing of the library's gesture ``name`` in a preset set (None if it is not one)."""
    layers = gestures(presets).get(name)
    return GestureTiming(layers[0], RELEASE.get(name, DEFAULT_RELEASE)) if layers else None


@dataclass(frozen=True)
class Track:
    """One facial display on the timeline: ``preset`` at ``weight`` from ``start`` (seconds).
    kind: ``constant``, ``event`` or ``gesture`` (then ``gesture`` holds its timing)."""

    preset: str
    weight: float
    start: float
    kind: str
    gesture: GestureTiming | None = None

    @property
    def end(self) -> float:
        """When the face has gone (``inf`` for faces that stay)."""
        return self.start + self.gesture.end if self.gesture else math.inf

    def strength(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, float)
        if self.kind == "constant":
            s = np.ones_like(t)
        elif self.kind == "event":
            s = smoothstep((t - self.start) / ONSET.get(self.preset, DEFAULT_ONSET))
            s = np.where(t <= self.start, 0.0, s)
        else:
            s = self.gesture.envelope(t - self.start) if self.gesture else np.zeros_like(t)
        return s * self.weight


def tracks(stim: Affect | None, events: Iterable[Event]) -> list[Track]:
    """The facial displays of a stimulus (``None``: a pattern outside the study, no face of its
    own) and of the gesture layers its breather started after t = 0 (``events``)."""
    out: list[Track] = []
    presets = stim.presets if stim is not None else DEFAULT_PRESETS
    if stim is not None:
        face = stim.face
        top = stim.pattern.layers[0].name
        if face.timing == "gesture" and top in gestures(presets):
            out.append(Track(face.preset, face.weight, 0.0, "gesture", gesture_timing(top, presets)))
        elif face.timing == "event":
            if stim.event_time is not None:
                out.append(Track(face.preset, face.weight, stim.event_time, "event"))
        elif face.preset != "neutral":
            out.append(Track(face.preset, face.weight, 0.0, "constant"))
    for e in events:
        if e.type != INSPIRATION_ONSET or e.layer not in GESTURE_FACE or not e.time > 0:
            continue
        preset = GESTURE_FACE[e.layer]
        if any(o.preset == preset and abs(o.start - e.time) < 1e-6 for o in out):
            continue  # the state's own face at its event (the startle)
        out.append(Track(preset, 1.0, e.time, "gesture", gesture_timing(e.layer, presets)))
    return out


def face_units(
    tracks_: list[Track],
    presets: dict[str, dict[str, float]],
    t: np.ndarray,
    scale: dict[int, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """ARKit unit weights at times ``t``: every track's preset × its strength, summed and
    clamped to [0, 1]. ``scale``: an extra factor per track index (a loop's give-back)."""
    t = np.asarray(t, float)
    units: dict[str, np.ndarray] = {}
    for i, tr in enumerate(tracks_):
        s = tr.strength(t)
        if scale and i in scale:
            s = s * scale[i]
        jaw = 1.0
        if tr.gesture is not None and tr.gesture.pulses:
            jaw = 0.55 + 0.45 * tr.gesture.pulse(t - tr.start)
        for unit, w in presets.get(tr.preset, {}).items():
            add = w * s * (jaw if unit == JAW else 1.0)
            units[unit] = units[unit] + add if unit in units else add
    return {u: np.clip(v, 0.0, 1.0) for u, v in units.items()}
