"""The study's presets: spec/affects.json (patterns, gestures) and spec/study.json (stimuli),
and the preset sets built on them.

The two files are the ``paper2010`` set, the default. Another set is an overlay,
``spec/presets/<name>.json`` (spec/MODEL.md §11): per state, what it changes (the pattern, the
event, the stimulus) with its reason and sources, plus gestures it replaces or adds;
:func:`apply_presets` applies one to the two documents. All files are the single source of truth
shared with the TypeScript runtime; each set is loaded and validated once, on first use.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from functools import cache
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
    to (immediately, at ``event_time``), and its stimulus definition. ``still``: names of the
    pattern's or event's layers during which the staging pauses idle motion (none in paper2010).
    ``presets``: the preset set it belongs to; ``change``: why that set changes the state from
    paper2010 (``None`` where it does not)."""

    name: str
    paper: str
    pattern: Pattern
    event: Pattern | None
    duration: float
    event_time: float | None
    face: Face
    still: tuple[str, ...] = ()
    presets: str = DEFAULT_PRESETS
    change: str | None = None


SET_KEYS = {"$schema", "version", "name", "base", "description", "gestures", "changes"}
CHANGE_KEYS = {"reason", "sources", "pattern", "event", "stimulus", "shows"}
STIMULUS_KEYS = {"duration", "event_time", "face", "still"}


def check_presets(name: object) -> str:
    """``name`` if it is one of :data:`PRESET_SETS`, else an :class:`UnknownNameError`."""
    if not isinstance(name, str) or name not in PRESET_SETS:
        raise UnknownNameError(f"presets: {show(name)} is not one of " + ", ".join(PRESET_SETS))
    return name


def apply_presets(affects_doc: dict, study_doc: dict, set_doc: object) -> tuple[dict, dict]:
    """The documents of a preset set: copies of ``affects_doc`` and ``study_doc`` with the
    overlay ``set_doc`` applied (its gestures replace or add to the base's; per state, its
    ``pattern`` and ``event`` replace the state's, its ``stimulus`` fields replace the stimulus's).
    The overlay's shape is checked first; every problem is listed in one :class:`PatternError`
    (paths like ``changes.joy.stimulus.duration``)."""
    problems: list[str] = []
    if not isinstance(set_doc, dict):
        raise PatternError([f"presets: expected an object, got {show(set_doc)}"])
    problems += [f"presets.{key}: not a field of a preset set" for key in set_doc if key not in SET_KEYS]
    if not isinstance(set_doc.get("name"), str) or not set_doc.get("name"):
        problems.append(f"presets.name: {show(set_doc.get('name'))} is not a name")
    if set_doc.get("base") != DEFAULT_PRESETS:
        problems.append(f"presets.base: {show(set_doc.get('base'))} is not {DEFAULT_PRESETS}")
    extra = set_doc.get("gestures", {})
    if not isinstance(extra, dict):
        problems.append(f"presets.gestures: expected an object, got {show(extra)}")
        extra = {}
    for name, gesture in extra.items():
        if not isinstance(gesture, dict) or not isinstance(gesture.get("layers"), list):
            problems.append(
                f"presets.gestures.{name}: expected an object with a list of layers, got {show(gesture)}"
            )
    extra = {k: v for k, v in extra.items() if isinstance(v, dict) and isinstance(v.get("layers"), list)}
    changes = set_doc.get("changes")
    if not isinstance(changes, dict):
        problems.append(f"presets.changes: expected an object, got {show(changes)}")
        changes = {}
    affects_out = copy.deepcopy(affects_doc)
    study_out = copy.deepcopy(study_doc)
    affects_out["gestures"].update(copy.deepcopy(extra))
    for name, change in changes.items():
        path = f"changes.{name}"
        if name not in STATES:
            problems.append(f"{path}: {show(name)} is not one of " + ", ".join(STATES))
            continue
        if not isinstance(change, dict):
            problems.append(f"{path}: expected an object, got {show(change)}")
            continue
        problems += [f"{path}.{key}: not a field of a change" for key in change if key not in CHANGE_KEYS]
        if not isinstance(change.get("reason"), str) or not change.get("reason", "").strip():
            problems.append(f"{path}.reason: a change needs its reason (text)")
        sources = change.get("sources")
        if not isinstance(sources, list) or not sources or not all(isinstance(x, str) for x in sources):
            problems.append(f"{path}.sources: a change needs its sources (a list of source ids)")
        raw = affects_out["states"][name]
        for key in ("pattern", "event"):
            if key in change and not isinstance(change[key], dict):
                problems.append(f"{path}.{key}: expected a pattern object, got {show(change[key])}")
            elif key in change:
                raw[key] = copy.deepcopy(change[key])
        stimulus = change.get("stimulus", {})
        if not isinstance(stimulus, dict):
            problems.append(f"{path}.stimulus: expected an object, got {show(stimulus)}")
            continue
        for key, value in stimulus.items():
            if key not in STIMULUS_KEYS:
                problems.append(f"{path}.stimulus.{key}: not a field of a stimulus")
                continue
            wrong = _stimulus_problems(f"{path}.stimulus.{key}", key, value)
            problems += wrong
            if not wrong:
                study_out["states"][name][key] = copy.deepcopy(value)
    if problems:
        raise PatternError(problems)
    return affects_out, study_out


FACE_TIMINGS = ("constant", "event", "gesture")


def _number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _stimulus_problems(path: str, key: str, value: object) -> list[str]:
    """What is wrong with one stimulus field of an overlay (study.schema.json's rules)."""
    if key == "duration" and not (_number(value) and 0 < value <= 3600):
        return [f"{path}: {show(value)} is not a length in (0, 3600] s"]
    if key == "event_time" and not (_number(value) and value >= 0):
        return [f"{path}: {show(value)} is not a time ≥ 0 s"]
    if key == "still" and not (isinstance(value, list) and all(isinstance(x, str) and x for x in value)):
        return [f"{path}: expected a list of layer names, got {show(value)}"]
    if key == "face":
        if not isinstance(value, dict):
            return [f"{path}: expected an object (preset, weight, timing), got {show(value)}"]
        out = [f"{path}.{k}: not a field of a face" for k in value if k not in ("preset", "weight", "timing")]
        preset, weight, timing = value.get("preset"), value.get("weight"), value.get("timing")
        if not (isinstance(preset, str) and preset):
            out.append(f"{path}.preset: {show(preset)} is not a preset name")
        if not (_number(weight) and 0 <= weight <= 1):
            out.append(f"{path}.weight: {show(weight)} is not a weight in [0, 1]")
        if timing not in FACE_TIMINGS:
            out.append(f"{path}.timing: {show(timing)} is not one of " + ", ".join(FACE_TIMINGS))
        return out
    return []


def _check_still(name: str, still: object, pattern: Pattern, event: Pattern | None) -> list[str]:
    path = f"study.states.{name}.still"
    if not isinstance(still, list) or not all(isinstance(x, str) for x in still):
        return [f"{path}: expected a list of layer names, got {show(still)}"]
    layers = {layer.name for p in (pattern, event) if p is not None for layer in p.layers}
    return [f"{path}: {show(x)} names no layer of the pattern or event" for x in still if x not in layers]


def read_presets(presets: str = DEFAULT_PRESETS, root: Path | None = None) -> tuple[dict, dict, dict | None]:
    """(affects document, study document, the set's overlay or None) of a preset set, as read
    from ``root`` (default :func:`spec_dir`), the overlay applied."""
    check_presets(presets)
    root = spec_dir() if root is None else root
    doc = json.loads((root / "affects.json").read_text(encoding="utf-8"))
    study = json.loads((root / "study.json").read_text(encoding="utf-8"))
    if presets == DEFAULT_PRESETS:
        return doc, study, None
    overlay = json.loads((root / "presets" / f"{presets}.json").read_text(encoding="utf-8"))
    if not isinstance(overlay, dict):
        raise PatternError([f"presets: expected an object, got {show(overlay)}"])
    if overlay.get("name") != presets:
        raise PatternError([f"presets.name: {show(overlay.get('name'))} is not {presets}, the file's name"])
    doc, study = apply_presets(doc, study, overlay)
    return doc, study, overlay


@cache
def _library(
    presets: str = DEFAULT_PRESETS,
) -> tuple[dict[str, tuple[Layer, ...]], Pattern, dict[str, Affect]]:
    doc, study, overlay = read_presets(presets)
    changes = overlay["changes"] if overlay else {}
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
        elif event is not None and not stim["event_time"] < stim["duration"]:
            problems.append(
                f"study.states.{name}.event_time: {show(stim['event_time'])} is not before the video's "
                f"end ({show(stim['duration'])} s)"
            )
        face = Face(**stim["face"])
        still = stim.get("still", [])
        problems.extend(_check_still(name, still, pattern, event))
        affects[name] = Affect(
            name,
            raw["paper"],
            pattern,
            event,
            float(stim["duration"]),
            stim.get("event_time"),
            face,
            tuple(still) if isinstance(still, list) else (),
            presets,
            changes[name]["reason"] if name in changes else None,
        )
    if problems:
        raise PatternError(problems)
    assert neutral is not None
    return gestures, neutral, affects


def gestures(presets: str = DEFAULT_PRESETS) -> dict[str, tuple[Layer, ...]]:
    """The named gestures (non-respiratory movements) of a preset set: sigh, yawn, laugh, startle."""
    return dict(_library(check_presets(presets))[0])


def neutral() -> Pattern:
    """Quiet breathing, the control condition: 15 breaths/min, 5–25 % of maximum volume."""
    return _library()[1]


def affects(presets: str = DEFAULT_PRESETS) -> dict[str, Affect]:
    """The 14 states of the study in a preset set, in the paper's order."""
    return dict(_library(check_presets(presets))[2])


def state(name: str, presets: str = DEFAULT_PRESETS) -> Affect:
    """One state of the study by name (in a preset set); unknown names list the valid ones."""
    table = _library(check_presets(presets))[2]
    if not isinstance(name, str) or name not in table:
        raise UnknownNameError(f"state: {show(name)} is not one of " + ", ".join(table))
    return table[name]


def affect(name: str, presets: str = DEFAULT_PRESETS) -> Pattern:
    """The expressive pattern of a state in a preset set (``"neutral"`` gives the control
    pattern, the same in every set)."""
    table = _library(check_presets(presets))[2]
    if name == "neutral":
        return neutral()
    if not isinstance(name, str) or name not in table:
        raise UnknownNameError(f"state: {show(name)} is not one of neutral, " + ", ".join(table))
    return table[name].pattern
