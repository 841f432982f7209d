"""The study's presets: spec/affects.json (patterns, gestures) and spec/study.json (stimuli).

Both files are the single source of truth shared with the TypeScript runtime; they are loaded
and validated once, on first use.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from .errors import PatternError, UnknownNameError, show
from .pattern import Layer, Pattern, load_layer, load_pattern

STATES = (
    "excitement",
    "relaxation",
    "focus",
    "pain",
    "relief",
    "boredom",
    "anger",
    "fear",
    "panic",
    "disgust",
    "surprise",
    "startle",
    "sadness",
    "joy",
)

#: The study's two conditions (spec/MODEL.md §11): ``control`` plays the neutral pattern,
#: ``expressive`` the state's own. Video files are named ``<state>_<condition>.mp4``.
CONDITIONS = ("control", "expressive")

#: The preset sets: ``paper2010`` (the paper's patterns and stimuli, spec/affects.json and
#: spec/study.json; the default) and ``respira2026`` (spec/presets/respira2026.json: the changes
#: the evidence and the paper's discussion suggest, each with its reason and sources).
PRESET_SETS = ("paper2010", "respira2026")
DEFAULT_PRESETS = "paper2010"


def spec_dir() -> Path:
    """The ``spec/`` folder: the copy an installed package carries (``respira/_spec``), or, inside
    the repository only (``python/src/respira/``), the repository's own."""
    here = Path(__file__).resolve().parent
    candidates = [here / "_spec"]
    if (here.parents[1] / "pyproject.toml").is_file() and here.parents[1].name == "python":
        candidates.append(here.parents[2] / "spec")
    for candidate in candidates:
        if (candidate / "affects.json").is_file():
            return candidate
    raise FileNotFoundError("respira: spec/affects.json not found beside the package")


@dataclass(frozen=True)
class Face:
    """The facial display of a stimulus: an expression preset, its weight in [0, 1], and when
    it shows (``constant``; from the ``event``; with the ``gesture``'s layers)."""

    preset: str
    weight: float
    timing: str


@dataclass(frozen=True)
class Affect:
    """One state of the study: its expressive pattern, the pattern its eliciting event switches
    to (immediately, at ``event_time``), and its stimulus definition."""

    name: str
    paper: str
    pattern: Pattern
    event: Pattern | None
    duration: float
    event_time: float | None
    face: Face


@lru_cache(maxsize=1)
def _library() -> tuple[dict[str, tuple[Layer, ...]], Pattern, dict[str, Affect]]:
    root = spec_dir()
    doc = json.loads((root / "affects.json").read_text(encoding="utf-8"))
    study = json.loads((root / "study.json").read_text(encoding="utf-8"))
    problems: list[str] = []
    gestures: dict[str, tuple[Layer, ...]] = {}
    broken: set[str] = set()  # gestures with problems: patterns using them are not built
    for name, gesture in doc["gestures"].items():
        before = len(problems)
        layers: list[Layer] = []
        for i, raw in enumerate(gesture["layers"]):
            path = f"gestures.{name}.layers[{i}]"
            try:
                layers.extend(load_layer(raw, gestures, path))
            except PatternError as error:
                problems.extend(error.problems)
        if not gesture["layers"]:
            problems.append(f"gestures.{name}.layers: a gesture needs at least one layer")
        if any(layer.repeat == float("inf") for layer in layers):
            problems.append(f'gestures.{name}: a gesture must end (no layer may repeat "infinite")')
        gestures[name] = tuple(layers)
        if len(problems) > before:
            broken.add(name)
    try:
        neutral = load_pattern(doc["neutral"], gestures, "neutral")
    except PatternError as error:
        problems.extend(error.problems)
        neutral = None
    affects: dict[str, Affect] = {}
    for name in STATES:
        raw = doc["states"][name]
        stim = study["states"][name]
        uses = [
            layer.get("gesture")
            for key in ("pattern", "event")
            if key in raw
            for layer in raw[key].get("layers", [])
            if isinstance(layer, dict)
        ]
        if broken.intersection(uses):
            continue
        try:
            pattern = load_pattern(raw["pattern"], gestures, f"states.{name}.pattern")
            event = load_pattern(raw["event"], gestures, f"states.{name}.event") if "event" in raw else None
        except PatternError as error:
            problems.extend(error.problems)
            continue
        if (event is None) != ("event_time" not in stim):
            problems.append(f"study.states.{name}: an event needs an event_time, and only then")
        face = Face(**stim["face"])
        affects[name] = Affect(
            name, raw["paper"], pattern, event, float(stim["duration"]), stim.get("event_time"), face
        )
    if problems:
        raise PatternError(problems)
    assert neutral is not None
    return gestures, neutral, affects


def gestures() -> dict[str, tuple[Layer, ...]]:
    """The named gestures (non-respiratory movements): sigh, yawn, laugh, startle."""
    return dict(_library()[0])


def neutral() -> Pattern:
    """Quiet breathing, the control condition: 15 breaths/min, 5–25 % of maximum volume."""
    return _library()[1]


def affects() -> dict[str, Affect]:
    """The 14 states of the study, in the paper's order."""
    return dict(_library()[2])


def state(name: str) -> Affect:
    """One state of the study by name; unknown names list the valid ones."""
    table = _library()[2]
    if not isinstance(name, str) or name not in table:
        raise UnknownNameError(f"state: {show(name)} is not one of " + ", ".join(table))
    return table[name]


def affect(name: str) -> Pattern:
    """The expressive pattern of a state (``"neutral"`` gives the control pattern)."""
    if name == "neutral":
        return neutral()
    table = _library()[2]
    if not isinstance(name, str) or name not in table:
        raise UnknownNameError(f"state: {show(name)} is not one of neutral, " + ", ".join(table))
    return table[name].pattern
