"""A state's breathing while it speaks: ``respira curve STATE --speech FILE.json``.

    from respira.timeline.spoken import spoken_timeline, read_utterance
    tl = spoken_timeline("relaxation", read_utterance("hello.json"))   # spoken from t = 1 s
    tl.speaking                                                        # 1 during a word, else 0

The breather plays the state's pattern (its event at its event time, as :func:`timeline` does)
and is given ``speak(utterance)`` at exactly ``at`` seconds (default 1): the utterance's word
times count from there. Samples at t = i/fps as for the stimulus timeline, with one more column,
``speaking``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..breather import TARGETS, Breather
from ..errors import CommandError, show
from ..library import CONDITIONS, DEFAULT_PRESETS, Affect, neutral
from ..pattern import Pattern
from ..speech import Utterance, load_utterance
from .stimulus import (
    DEFAULT_FPS,
    DEFAULT_SECONDS,
    Timeline,
    _csv_number,
    check_fps,
    check_seconds,
    event_moment,
    resolve,
    sample,
)

SPEAK_AT = 1.0  # s: when the utterance is spoken
TAIL = 2.0  # s: sampled after the last word by default


def read_utterance(path: str | Path) -> Utterance:
    """An utterance from a JSON file (any form :func:`respira.load_utterance` reads); errors name
    the file (``hello.json: utterance.words[2].start: …``)."""
    text = Path(path).read_text(encoding="utf-8")
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as error:
        raise CommandError(
            f"{path}: line {error.lineno} column {error.colno}: not valid JSON ({error.msg})"
        ) from None
    try:
        return load_utterance(raw)
    except CommandError as error:
        raise CommandError(f"{path}: {error}") from None


@dataclass
class SpokenTimeline(Timeline):
    """A :class:`Timeline` with the utterance: ``speaking`` (1.0 during a word, else 0.0) per sample,
    ``speak_at`` (s) and the utterance."""

    speaking: np.ndarray = field(default_factory=lambda: np.zeros(0))
    speak_at: float = SPEAK_AT
    utterance: Utterance | None = None

    def to_csv(self) -> str:
        """CSV ``t,volume,breathChest,breathBelly,speaking``."""
        lines = [",".join(("t", "volume", *TARGETS, "speaking"))]
        for row, s in zip(self.rows(), self.speaking.tolist(), strict=True):
            lines.append(",".join(_csv_number(x) for x in row) + ("," + ("1" if s else "0")))
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict:
        doc = super().to_json()
        for row, s in zip(doc["samples"], self.speaking.tolist(), strict=True):
            row["speaking"] = int(s)
        doc["speak_at"] = self.speak_at
        doc["utterance"] = self.utterance.to_json() if self.utterance else None
        return doc


def spoken_timeline(
    subject: str | Affect | Pattern,
    utterance: Utterance,
    condition: str = "expressive",
    seconds: float | None = None,
    fps: float = DEFAULT_FPS,
    *,
    at: float = SPEAK_AT,
    seed: int = 0,
    balance: float = 0.5,
) -> SpokenTimeline:
    """Sample ``subject``'s breathing with ``utterance`` spoken from ``at`` seconds; ``seconds``
    defaults to the longer of the state's video (10 s outside the study) and the utterance's end
    plus 2 s."""
    if not isinstance(utterance, Utterance):
        raise CommandError(f"utterance: {show(utterance)} is not an Utterance")
    if condition not in CONDITIONS:
        raise CommandError(f"condition: {show(condition)} is not one of " + ", ".join(CONDITIONS))
    name, pattern, stim = resolve(subject)
    duration = stim.duration if stim else None
    if seconds is None:
        seconds = max(duration if duration is not None else DEFAULT_SECONDS, at + utterance.end + TAIL)
    seconds = check_seconds(seconds)
    fps = check_fps(fps)
    event_time = stim.event_time if stim else None
    event = stim.event if stim and condition == "expressive" else None
    if condition == "control":
        pattern = neutral()
    n = round(seconds * fps) + 1
    t = np.arange(n, dtype=float) / fps
    breather = Breather(pattern, seed=seed, balance=balance)
    moments = [(at, lambda b: b.speak(utterance)), *event_moment(event, event_time)]
    volume, weights, bal, events = sample(breather, t, moments)
    speaking = np.array([1.0 if ti >= at and utterance.speaking(ti - at) else 0.0 for ti in t.tolist()])
    return SpokenTimeline(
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
        stim.presets if stim else DEFAULT_PRESETS,
        speaking=speaking,
        speak_at=at,
        utterance=utterance,
    )
