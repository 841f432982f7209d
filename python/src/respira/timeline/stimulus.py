"""Stimulus timelines: a state's respiration sampled frame by frame, as its video shows it.

    from respira.timeline import timeline
    tl = timeline("surprise")                        # expressive condition, the video's 10 s
    tl.t, tl.volume, tl.weights["breathChest"]       # numpy arrays, one value per frame
    tl.events                                        # the breather's events, exact times

The **expressive** condition plays the state's pattern; for the event-driven states (disgust,
surprise, startle) the breather is advanced to exactly ``event_time`` and then given
``set_pattern(event, "immediate")``, so the result does not depend on the frame rate. The
**control** condition plays the neutral pattern for every state (spec/MODEL.md §11). Samples
are taken at t = i/fps, i = 0 … round(seconds·fps).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..breather import IMMEDIATE, TARGETS, Breather
from ..errors import CommandError, show
from ..events import LAYER_POPPED, LAYER_PUSHED, Event
from ..library import CONDITIONS, DEFAULT_PRESETS, Affect, affect, neutral, state
from ..pattern import Pattern

DEFAULT_SECONDS = 10.0  # a pattern that is not one of the study's stimuli (and neutral)
DEFAULT_FPS = 30.0  # a video's frame rate
PLOT_FPS = 200.0  # plots sample finer, so the 0.1 s chuckles of laughter keep their corners
MAX_SECONDS = 3600.0
MAX_FPS = 1000.0


def check_seconds(seconds: object, name: str = "seconds") -> float:
    """``seconds`` as a float in (0, 3600], else a :class:`CommandError` naming ``name``."""
    return _check_positive(seconds, name, MAX_SECONDS, "s")


def check_fps(fps: object, name: str = "fps") -> float:
    """``fps`` as a float in (0, 1000] frames per second, else a :class:`CommandError`."""
    return _check_positive(fps, name, MAX_FPS, "frames/s")


def _check_positive(value: object, name: str, hi: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise CommandError(f"{name}: {show(value)} is not a finite number")
    if not 0.0 < value <= hi:
        raise CommandError(f"{name}: {show(value)} is outside (0, {show(hi)}] {unit}")
    return float(value)


@dataclass(frozen=True)
class Change:
    """The playing (top) layer changed to ``layer`` at ``time`` (seconds)."""

    time: float
    layer: str


@dataclass
class Timeline:
    """A sampled stimulus.

    name: the state (or pattern) name. condition: ``expressive`` or ``control``.
    fps: samples per second. seconds: the length sampled. duration: the study's video length
    (``None`` for patterns outside the study). event_time: seconds of the eliciting event
    (``None`` when the state has none); it is kept in the control condition too, where only the
    face reacts to it.
    t: sample times (s); volume: respiratory volume ∈ [0, 1]; weights: one array per morph
    target (``breathChest``, ``breathBelly``), each in [0, 1]; balance: thoracic share ∈ [0, 1].
    events: every breather event with t ≤ seconds, in time order.
    pattern: the pattern played from t = 0; event: the pattern switched to at event_time (None
    in the control condition and for states without an event). presets: the preset set the
    state's stimulus comes from.
    """

    name: str
    condition: str
    fps: float
    seconds: float
    duration: float | None
    event_time: float | None
    t: np.ndarray
    volume: np.ndarray
    weights: dict[str, np.ndarray]
    balance: np.ndarray
    events: list[Event] = field(default_factory=list)
    pattern: Pattern | None = None
    event: Pattern | None = None
    presets: str = DEFAULT_PRESETS

    def __len__(self) -> int:
        return len(self.t)

    def changes(self) -> list[Change]:
        """When the playing layer changed, with the layer then playing (the first at t = 0).

        The stack is replayed from the event log (layer_pushed / layer_popped, which name every
        entry, the initial pattern's included); after each instant the top is the layer playing.
        """
        out: list[Change] = []
        stack: list[str] = []
        by_time: dict[float, list[Event]] = {}
        for e in self.events:
            by_time.setdefault(e.time, []).append(e)
        for time, group in by_time.items():
            for e in group:
                if e.type == LAYER_PUSHED:
                    stack.append(e.layer)
                elif e.type == LAYER_POPPED and e.layer in stack:
                    del stack[len(stack) - 1 - stack[::-1].index(e.layer)]
            if stack and (
                not out or out[-1].layer != stack[-1] or any(e.type == LAYER_PUSHED for e in group)
            ):
                out.append(Change(time, stack[-1]))
        return out

    def rows(self) -> list[tuple[float, float, float, float]]:
        """(t, volume, breathChest, breathBelly) per sample."""
        w = self.weights
        return list(
            zip(
                self.t.tolist(),
                self.volume.tolist(),
                w[TARGETS[0]].tolist(),
                w[TARGETS[1]].tolist(),
                strict=True,
            )
        )

    def to_csv(self) -> str:
        """CSV with the header ``t,volume,breathChest,breathBelly`` and one row per sample."""
        lines = [",".join(("t", "volume") + TARGETS)]
        lines.extend(",".join(_csv_number(x) for x in row) for row in self.rows())
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict:
        """A JSON-ready document: the stimulus, its samples and its events (full precision)."""
        return {
            "state": self.name,
            "condition": self.condition,
            "fps": self.fps,
            "seconds": self.seconds,
            "duration": self.duration,
            "event_time": self.event_time,
            "samples": [dict(zip(("t", "volume") + TARGETS, row, strict=True)) for row in self.rows()],
            "events": [e.to_json() for e in self.events],
        }


def _csv_number(x: float) -> str:
    r = round(x, 9)
    return "0" if r == 0 else repr(r)


def resolve(
    subject: str | Affect | Pattern, presets: str = DEFAULT_PRESETS
) -> tuple[str, Pattern, Affect | None]:
    """(name, pattern, the study's Affect or None) for a state name (of the preset set
    ``presets``), an Affect or a Pattern."""
    if isinstance(subject, Affect):
        return subject.name, subject.pattern, subject
    if isinstance(subject, Pattern):
        return subject.name, subject, None
    if isinstance(subject, str):
        pattern = affect(subject, presets)  # UnknownNameError listing neutral and the 14 states
        return subject, pattern, None if subject == "neutral" else state(subject, presets)
    raise CommandError(f"timeline: {show(subject)} is not a state name, an Affect or a Pattern")


def timeline(
    subject: str | Affect | Pattern,
    condition: str = "expressive",
    seconds: float | None = None,
    fps: float = DEFAULT_FPS,
    *,
    seed: int = 0,
    balance: float = 0.5,
    presets: str = DEFAULT_PRESETS,
) -> Timeline:
    """Sample a state's stimulus (or any pattern) at t = i/fps, i = 0 … round(seconds·fps).

    subject: a state name (``"neutral"`` or one of the 14; of the preset set ``presets``), an
    :class:`Affect`, or a Pattern.
    condition: ``expressive`` (the state's pattern, and its event at ``event_time``) or
    ``control`` (the neutral pattern). seconds: default the study's video length, 10 s for
    neutral and other patterns. seed, balance: passed to the :class:`Breather`.
    """
    if condition not in CONDITIONS:
        raise CommandError(f"condition: {show(condition)} is not one of " + ", ".join(CONDITIONS))
    name, pattern, stim = resolve(subject, presets)
    duration = stim.duration if stim else None
    if seconds is None:
        seconds = duration if duration is not None else DEFAULT_SECONDS
    seconds = check_seconds(seconds)
    fps = check_fps(fps)
    event_time = stim.event_time if stim else None
    event = stim.event if stim and condition == "expressive" else None
    if condition == "control":
        pattern = neutral()
    presets = stim.presets if stim else presets
    return _sample(
        name, condition, pattern, event, event_time, duration, seconds, fps, seed, balance, presets
    )


Moment = tuple[float, Callable[[Breather], None]]  # at this time, do this to the breather


def sample(breather: Breather, t: np.ndarray, moments: Sequence[Moment] = ()) -> tuple:
    """Advance ``breather`` through the times ``t`` (rising) and sample it at each: the breather
    is advanced to exactly each moment's time and the moment's action applied there (so nothing
    depends on the frame rate). Returns (volume, {target: weights}, balance, events)."""
    n = len(t)
    volume, chest, belly, bal = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    events: list[Event] = breather.drain_events()
    todo = sorted(moments, key=lambda m: m[0])
    for i, ti in enumerate(t.tolist()):
        while todo and todo[0][0] <= ti:
            when, action = todo.pop(0)
            breather.update(max(0.0, when - breather.time))
            action(breather)
        breather.update(max(0.0, ti - breather.time))
        events.extend(breather.drain_events())
        w = breather.weights()
        volume[i] = breather.volume()
        chest[i] = w[TARGETS[0]]
        belly[i] = w[TARGETS[1]]
        bal[i] = breather.balance()
    return volume, {TARGETS[0]: chest, TARGETS[1]: belly}, bal, events


def event_moment(event: Pattern | None, event_time: float | None) -> list[Moment]:
    """The eliciting event of a stimulus as a moment: ``set_pattern(event, "immediate")``."""
    if event is None or event_time is None:
        return []
    return [(event_time, lambda b: b.set_pattern(event, IMMEDIATE))]


def _sample(
    name: str,
    condition: str,
    pattern: Pattern,
    event: Pattern | None,
    event_time: float | None,
    duration: float | None,
    seconds: float,
    fps: float,
    seed: int,
    balance: float,
    presets: str = DEFAULT_PRESETS,
) -> Timeline:
    n = round(seconds * fps) + 1
    t = np.arange(n, dtype=float) / fps
    breather = Breather(pattern, seed=seed, balance=balance)
    volume, weights, bal, events = sample(breather, t, event_moment(event, event_time))
    return Timeline(
        name,
        condition,
        fps,
        seconds,
        duration,
        event_time,
        t,
        volume,
        weights,
        bal,
        events,
        pattern,
        event,
        presets,
    )
